"""One rule per setting: the command line and Python change a scenario the same way.

``lwa4 show NAME --dt … --json`` prints the scenario the CLI would run; Python's
``lwa4.scenario(NAME).replace(dt=…)``, ``lwa4.run(NAME, dt=…)`` and the attribute setters
go through the same ``lwa4_sim::Overrides``. A longer step raises the record interval to
one step unless the same call sets it too (``lwa4.run("free_motion", dt=0.02)`` used to
fail with "record_interval must be at least one step" while the CLI ran it).

The ``lwa4`` binary is built by cargo here (a no-op when ``cargo test`` has just built
it); without cargo the test fails rather than skips.
"""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import pytest

import lwa4


def show(lwa4_bin: Path, name: str, *flags: str) -> dict:
    out = subprocess.run([str(lwa4_bin), "show", name, *flags, "--json"], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout)


# (CLI flags, the same as Python keywords)
CASES = [
    (["--dt", "0.02"], {"dt": 0.02}),
    (["--dt", "0.0001"], {"dt": 1e-4}),
    (["--dt", "0.01"], {"dt": 0.01}),
    (["--duration", "3"], {"duration": 3.0}),
    (["--model", "full"], {"model": "full"}),
    (["--integrator", "bs23"], {"integrator": "bs23"}),
    (["--plant", "rapier"], {"plant": "rapier"}),
    (
        ["--dt", "0.05", "--duration", "2", "--model", "full", "--integrator", "rk4"],
        {"integrator": "rk4", "model": "full", "duration": 2.0, "dt": 0.05},
    ),
]


@pytest.mark.parametrize("name", ["free_motion", "obstacle_moving"])
@pytest.mark.parametrize("flags,kw", CASES)
def test_the_cli_and_python_make_the_same_scenario(lwa4_bin, name, flags, kw):
    ours = show(lwa4_bin, name, *flags)
    via_replace = lwa4.scenario(name).replace(**kw)
    assert json.loads(via_replace.to_json()) == ours
    assert via_replace.to_dict() == ours
    # The attribute setters, one at a time, follow the same rule.
    s = lwa4.scenario(name)
    for key, value in kw.items():
        setattr(s, key, value)
    assert s.to_dict() == ours


def test_a_longer_step_raises_the_record_interval_on_every_path(lwa4_bin):
    ours = show(lwa4_bin, "free_motion", "--dt", "0.02")
    assert (ours["sim"]["dt"], ours["sim"]["record_interval"]) == (0.02, 0.02)
    s = lwa4.scenario("free_motion").replace(dt=0.02)
    assert (s.dt, s.record_interval) == (0.02, 0.02)
    # The bug: this raised "record_interval must be at least one step".
    r = lwa4.run("free_motion", dt=0.02, duration=0.2)
    assert r.metrics["steps"] == 10
    assert len(r.t) == 11
    # Set in the same call, the record interval is taken as given and checked.
    with pytest.raises(lwa4.ScenarioError, match="at least one step"):
        lwa4.scenario("free_motion").replace(dt=0.02, record_interval=0.01)
    assert lwa4.scenario("free_motion").replace(dt=0.02, record_interval=0.04).record_interval == 0.04


def test_the_override_names_are_the_simulators(lwa4_bin):
    # The CLI's override flags are a subset of Python's keywords, with the same names.
    assert {"dt", "duration", "model", "integrator"} <= set(lwa4.Scenario.OVERRIDES)
    # And an enum flag takes exactly the names a scenario file uses.
    out = subprocess.run([str(lwa4_bin), "show", "free_motion", "--integrator", "euler"], capture_output=True, text=True)
    assert out.returncode == 2
    assert "[possible values: rk3, rk4, bs23]" in out.stderr
    with pytest.raises(lwa4.ParameterError, match="rk3"):
        lwa4.scenario("free_motion").replace(integrator="euler")
