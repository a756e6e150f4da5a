"""The rapier plant from Python: ``plant="rapier"`` (issue 13; docs/plants.md).

The Rust tests (crates/lwa4-sim/tests/rapier_plant.rs) check the plant itself against ours
(body poses, accelerations, convergence of the closed loop at first order); these check
that Python reaches it through the one override vocabulary and gets a run like any other
(test_overrides.py checks that ``--plant rapier`` and ``plant="rapier"`` make the same
scenario).
"""

from __future__ import annotations

import numpy as np
import pytest

import lwa4


def test_plant_rapier_runs_and_stays_close_to_ours():
    kw = {"duration": 1.0, "model": "full", "integrator": "rk4", "control_period": 1e-3}
    ours = lwa4.run("joint_motion_min", **kw)
    rapier = lwa4.run("joint_motion_min", plant="rapier", **kw)
    assert rapier.scenario.plant == "rapier" and ours.scenario.plant == "lwa4"
    assert rapier.q.shape == ours.q.shape
    dq = float(np.max(np.abs(rapier.q - ours.q)))
    # First-order semi-implicit Euler against RK4 at 1 ms: small, but not round-off.
    assert 1e-9 < dq < 1e-4, dq
    assert rapier.metrics["max_abs_error_m"]["norm"] < 1e-3
    assert rapier.metrics["steps"] == 1000


def test_plant_is_a_setting_like_every_other():
    s = lwa4.scenario("free_motion")
    assert s.plant == "lwa4" and "plant" in lwa4.Scenario.OVERRIDES
    s.plant = "rapier"
    assert s.plant == "rapier"
    assert s.to_dict()["plant"]["engine"] == "rapier"
    assert "engine" not in lwa4.scenario("free_motion").to_dict()["plant"]
    assert s.replace(plant="lwa4").plant == "lwa4"
    with pytest.raises(lwa4.ParameterError, match="plant: unknown name 'bullet'; expected one of 'lwa4', 'rapier'"):
        s.replace(plant="bullet")
    with pytest.raises(lwa4.InputError):
        s.replace(plant=3)
    with pytest.raises(lwa4.ScenarioError, match="bs23"):
        lwa4.run("free_motion", plant="rapier", integrator="bs23", duration=0.01)

