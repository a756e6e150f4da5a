"""lwa4.Scenario, lwa4.run, lwa4.run_many and lwa4.Run from Python.

Every named scenario runs (short) with finite series and the metrics keys of the issue;
run_many equals sequential runs bit for bit and releases the GIL; the writers produce
readable files; scenarios round-trip through JSON, TOML, dicts and files; edits change
results; every error path raises a documented exception (and a garbage sweep finds no
panic). MCAP content is checked in ``test_mcap.py`` (its ``python`` recording).
"""

from __future__ import annotations

import copy
import inspect
import json
import math
from pathlib import Path

import numpy as np
import pytest

import lwa4
from gil_window import ticks_during
from lwa4 import objectives as ob
from no_panic import no_panic

# Deliberate repetition of lwa4_sim::BUILTIN: the expected list, spelled out in the
# thesis's order, is what test_scenarios_lists_the_builtins checks lwa4.scenarios() against.
BUILTIN = [
    "free_motion",
    "joint_motion_min",
    "singularity",
    "impact_max",
    "impact_min",
    "obstacle_one",
    "obstacle_two",
    "obstacle_moving",
]
METRIC_KEYS = {
    "max_abs_error_m",
    "rms_error_m",
    "max_joint_speed",
    "max_abs_torque",
    "manipulability_min",
    "manipulability_mean",
    "impact_index_mean",
    "subtask_error_max",
    "min_clearance_m",
    "limit_violations",
    "wall_time_s",
}
SERIES = ["t", "q", "qd", "tau", "x", "x_d", "e", "e_n", "manipulability", "impact_index", "objective", "clearance", "frames", "obstacles"]


# Deliberate repetition of lwa4_sim::STACK_SCENARIOS (docs/design.md §12), listed after
# the thesis's eight as `lwa4 list` does.
STACKS = ["pose", "priorities", "priorities_weighted", "panda_pose", "linear_axis"]


def test_scenarios_lists_the_builtins():
    assert lwa4.scenarios() == BUILTIN + STACKS
    with pytest.raises(lwa4.ScenarioError, match="unknown scenario 'nope'.*free_motion"):
        lwa4.scenario("nope")


@pytest.mark.parametrize("name", BUILTIN)
def test_every_scenario_runs(name):
    run = lwa4.run(name, duration=0.3)
    n = len(run)
    assert n == 31 and run.t[-1] == pytest.approx(0.3)
    assert run.q.shape == run.qd.shape == run.tau.shape == run.e_n.shape == (n, 7)
    assert run.x.shape == run.x_d.shape == run.e.shape == (n, 3)
    assert run.frames.shape == (n, 8, 7)
    for key in SERIES:
        a = getattr(run, key)
        assert a.dtype == np.float64 and not a.flags.writeable
        if key != "objective":
            assert np.all(np.isfinite(a)), key
    np.testing.assert_allclose(run.e, run.x_d - run.x, atol=1e-15)
    m = run.metrics
    assert METRIC_KEYS <= set(m), METRIC_KEYS - set(m)
    assert set(m["max_abs_error_m"]) == {"x", "y", "z", "norm"}
    assert len(m["max_abs_torque"]["per_joint"]) == 7
    assert m["scenario"] == name and m["sim_time_s"] == pytest.approx(0.3)
    obstacles = lwa4.scenario(name).to_dict()["controller"].get("objective") or {}
    if obstacles.get("type") == "obstacles":
        k = len(obstacles["spheres"])
        assert run.clearance.shape == (n, 4 * k) and len(run.clearance_labels) == 4 * k
        assert run.obstacles.shape == (n, k, 3)
        assert m["min_clearance_m"] == pytest.approx(run.clearance.min(), abs=5e-3)
    else:
        assert run.clearance.shape == (n, 0) and m["min_clearance_m"] is None
    assert run.scenario.name == name and run.scenario.duration == 0.3
    assert name in repr(run) and isinstance(run.metrics_table(), str)


def test_run_many_equals_sequential_runs():
    items = ["free_motion", lwa4.scenario("singularity"), lwa4.scenario("obstacle_two").to_dict(), "impact_min"]
    many = lwa4.run_many(items, duration=0.5)
    seq = [lwa4.run(i, duration=0.5) for i in items]
    assert [r.scenario.name for r in many] == ["free_motion", "singularity", "obstacle_two", "impact_min"]
    for a, b in zip(many, seq):
        for key in SERIES:
            np.testing.assert_array_equal(getattr(a, key), getattr(b, key), err_msg=key)
        ma, mb = dict(a.metrics), dict(b.metrics)
        for volatile in ("wall_time_s", "real_time_factor"):
            ma.pop(volatile), mb.pop(volatile)
        assert ma == mb
    assert lwa4.run_many([]) == []


def test_run_many_releases_the_gil():
    """While run_many runs in a worker thread, the main thread keeps running Python (as
    test_threads does for the batch calls)."""
    start, end, inside = ticks_during(lambda: lwa4.run_many(["joint_motion_min"] * 4, duration=4.0), pause=0.0005)
    assert end - start > 0.01
    assert len(inside) >= 5, f"{len(inside)} ticks inside a {end - start:.3f} s call"


def test_run_many_error_names_the_item():
    bad = lwa4.scenario("free_motion").replace(q0=np.zeros(7))  # straight arm: exact J⁺ undefined
    with pytest.raises(lwa4.SingularError, match=r"^item 1: controller failed at t = 0\.0000 s"):
        lwa4.run_many(["free_motion", bad], duration=0.1)
    with pytest.raises(lwa4.ScenarioError, match="unknown scenario"):
        lwa4.run_many(["free_motion", "nope"])
    with pytest.raises(lwa4.InputError):
        lwa4.run_many(5)


# --------------------------------------------------------------------- writers


def test_plot_and_save(tmp_path):
    run = lwa4.run("obstacle_one", duration=1.0)
    paths = run.plot(tmp_path / "plots")
    assert len(paths) >= 6
    for p in paths:
        assert isinstance(p, Path) and p.suffix == ".png" and p.exists()
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    saved = run.save(tmp_path / "out")
    assert json.loads(saved["metrics"].read_text())["scenario"] == "obstacle_one"
    assert lwa4.Scenario.load(saved["scenario"]) == run.scenario
    assert saved["mcap"].stat().st_size > 1000 and len(saved["plots"]) == len(paths)
    lean = run.save(tmp_path / "lean", mcap=False, plots=False)
    assert lean["mcap"] is None and lean["plots"] == []
    counts = run.save_mcap(tmp_path / "r.mcap")
    assert counts["signals"] == counts["tf"] == len(run) and counts["path"] == 1
    with pytest.raises(OSError):
        run.save_mcap(tmp_path / "missing" / "dir" / "r.mcap")
    (tmp_path / "file").write_text("x")
    with pytest.raises(OSError):
        run.plot(tmp_path / "file")


# ------------------------------------------------------------------- scenarios


@pytest.mark.parametrize("name", BUILTIN)
def test_scenario_round_trips(name, tmp_path):
    s = lwa4.scenario(name)
    assert lwa4.Scenario.from_json(s.to_json()) == s
    assert lwa4.Scenario.from_toml(s.to_toml()) == s
    assert lwa4.Scenario.from_dict(s.to_dict()) == s
    assert lwa4.Scenario.from_dict(json.loads(s.to_json())) == s
    for suffix in (".json", ".toml"):
        path = tmp_path / f"{name}{suffix}"
        s.save(path)
        assert lwa4.Scenario.load(path) == s
        assert lwa4.scenario(str(path)) == s
    assert copy.deepcopy(s) == s and s.copy() == s and s.copy() is not s


def test_scenario_attributes():
    s = lwa4.scenario("impact_max")
    assert (s.name, s.dt, s.duration, s.record_interval) == ("impact_max", 1e-3, 20.0, 0.01)
    assert (s.integrator, s.model, s.pinv, s.control_period, s.mass_scale) == ("rk3", "gravity", "exact", None, 1.0)
    assert (s.kp, s.kv, s.kn) == (100.0, 100.0, 100.0)
    assert s.objective == ob.ImpactForce(30, [1, 0, 0], maximize=True)
    assert s.q0 is None and s.qd0 is None
    s.pinv = "damped"
    assert (s.pinv, s.pinv_threshold, s.pinv_damping) == ("damped", 0.04, 0.04)
    s.pinv_threshold = 0.05
    s.pinv_damping = 0.02
    assert s.to_dict()["controller"]["pinv"] == {"type": "damped", "threshold": 0.05, "max_damping": 0.02}
    s.kn = [50, 60, 70, 80, 90, 100, 110]
    np.testing.assert_array_equal(s.kn, [50, 60, 70, 80, 90, 100, 110])
    s.control_period = 0.002
    s.integrator = "rk4"
    s.model = "full"
    s.objective = {"type": "singularity", "k": 10}
    assert s.objective == ob.Singularity(10)
    s.objective = None
    assert s.objective is None and s.to_dict()["controller"]["objective"] is None
    s.q0 = lwa4.LWA4_Q0
    np.testing.assert_array_equal(s.q0, lwa4.LWA4_Q0)
    d = lwa4.scenario("free_motion").replace(pinv_threshold=0.1, pinv_damping=0.02, pinv="damped")
    assert (d.pinv, d.pinv_threshold, d.pinv_damping) == ("damped", 0.1, 0.02)  # pinv applied first
    r = s.replace(duration=0.1, name="x")
    assert (r.duration, r.name, s.duration, s.name) == (0.1, "x", 20.0, "impact_max")
    assert set(lwa4.Scenario.OVERRIDES) >= {"dt", "duration", "model", "integrator", "pinv", "record_interval"}
    assert lwa4.Scenario("mine") == lwa4.scenario("free_motion").replace(name="mine", description="")
    assert s.build_robot().dof == 7


def test_editing_a_field_changes_the_result():
    base = lwa4.scenario("free_motion")
    base.duration = 1.0
    r0 = lwa4.run(base)
    edits = {
        "objective": ob.Singularity(50),
        "kp": 50.0,
        "model": "full",
        "dt": 2e-3,
        "mass_scale": 1.2,
        "integrator": "rk4",
        "control_period": 2e-3,
        "pinv": "damped",
        "qd0": np.full(7, 0.01),
    }
    for key, value in edits.items():
        s = base.copy()
        setattr(s, key, value)
        r = lwa4.run(s)
        if key == "pinv":  # σ_min stays above the damping threshold: exactly the exact policy
            np.testing.assert_array_equal(r.q, r0.q)
            continue
        assert np.max(np.abs(r.q - r0.q)) > 1e-12, key
        # The same edit as an override gives the same run.
        np.testing.assert_array_equal(lwa4.run(base, **{key: value}).q, r.q)


def test_thesis_claims_in_brief():
    """Two of the thesis's comparisons (tested in full on the Rust side): singularity
    avoidance keeps the manipulability above free motion's, impact maximisation lowers
    uᵀJJᵀu."""
    free, sing, imax = lwa4.run_many(["free_motion", "singularity", "impact_max"], duration=6.0)
    assert sing.metrics["manipulability_min"] > free.metrics["manipulability_min"]
    assert imax.metrics["impact_index_mean"] < free.metrics["impact_index_mean"]
    assert free.metrics["max_abs_error_m"]["norm"] < 1e-3


# --------------------------------------------------------------------- errors


@pytest.mark.parametrize(
    "overrides,cls,match",
    [
        ({"foo": 1}, lwa4.ScenarioError, "unknown override 'foo'; known: name, description, dt"),
        ({"dt": -1e-3}, lwa4.ScenarioError, "sim.dt"),
        ({"dt": math.nan}, lwa4.ScenarioError, "sim.dt"),
        ({"duration": 0}, lwa4.ScenarioError, "sim.duration"),
        ({"record_interval": 1e-4}, lwa4.ScenarioError, "record_interval"),
        ({"control_period": 1.5e-3}, lwa4.ScenarioError, "control.period"),
        ({"integrator": "euler"}, lwa4.ParameterError, "integrator: unknown name 'euler'; expected one of 'rk3', 'rk4', 'bs23'"),
        ({"model": "fast"}, lwa4.ParameterError, "model: unknown name 'fast'; expected one of 'gravity', 'full'"),
        ({"pinv": "magic"}, lwa4.ParameterError, "pinv='magic': unknown variant `magic`"),
        ({"model": "magic"}, lwa4.ParameterError, "model"),
        ({"pinv": "inverse"}, lwa4.ParameterError, "pinv"),
        ({"pinv_threshold": 0.1}, lwa4.ParameterError, "exact"),
        ({"kp": -5}, lwa4.ParameterError, "kp"),
        ({"kn": [1, 2]}, lwa4.DimensionError, "kn: expected length 7"),
        ({"q0": [0.0] * 6}, lwa4.ScenarioError, "q0: needs 7 values"),
        ({"q0": [math.nan] * 7}, lwa4.ScenarioError, "q0"),
        ({"mass_scale": 0}, lwa4.ScenarioError, "mass_scale"),
        ({"objective": ob.JointMotion(), "name": ""}, lwa4.ScenarioError, "name"),
        ({"name": 5}, lwa4.InputError, "name: expected a str"),
        ({"stage_timers": 1}, lwa4.InputError, "stage_timers: expected a bool"),
        ({"objective": "singularity"}, lwa4.InputError, "objective"),
        ({"compatibility_direction": [0, 0, 0]}, lwa4.ParameterError, "non-zero"),
    ],
)
def test_bad_overrides(overrides, cls, match):
    with pytest.raises(cls, match=match):
        lwa4.run("free_motion", **{"duration": 0.05, **overrides})


def test_failed_setter_changes_nothing():
    s = lwa4.scenario("singularity")
    before = s.to_dict()
    for key, value in [("dt", -1.0), ("model", "x"), ("pinv", "x"), ("kp", -1), ("integrator", "x"), ("duration", math.inf)]:
        with pytest.raises(ValueError):
            setattr(s, key, value)
    assert s.to_dict() == before


def test_bad_scenario_data(tmp_path):
    with pytest.raises(lwa4.ScenarioError, match="bogus"):
        lwa4.Scenario.from_dict({"name": "x", "bogus": 1})
    with pytest.raises(lwa4.ScenarioError, match="JSON"):
        lwa4.Scenario.from_json("{")
    with pytest.raises(lwa4.ScenarioError, match="TOML"):
        lwa4.Scenario.from_toml("name = ")
    with pytest.raises(lwa4.NonFiniteError):
        lwa4.Scenario.from_dict({"name": "x", "q0": [math.nan] * 7})
    with pytest.raises(lwa4.InputError, match="dict keys"):
        lwa4.Scenario.from_dict({1: 2})
    with pytest.raises(lwa4.InputError):
        lwa4.Scenario.from_dict({"name": object()})
    with pytest.raises(OSError, match="missing.json"):
        lwa4.Scenario.load(tmp_path / "missing.json")
    with pytest.raises(OSError):
        lwa4.run(str(tmp_path / "missing.json"))
    with pytest.raises(lwa4.ScenarioError, match="invalid scenario: name"):
        lwa4.Scenario("../escape")
    s = lwa4.scenario("free_motion").to_dict()
    s["robot"] = {"type": "urdf", "path": str(tmp_path / "none.urdf")}
    with pytest.raises(OSError):
        lwa4.run(s, duration=0.01)
    with pytest.raises(lwa4.InputError, match="scenario: expected"):
        lwa4.run(3.5)


def test_divergence_is_a_simulation_error():
    with pytest.raises(lwa4.SimulationError, match="diverged"):
        lwa4.run("free_motion", dt=0.05, record_interval=0.05, kp=1e6, kv=1e3, duration=2.0)


# -------------------------------------------------------------- garbage sweep

GARBAGE = [None, "x", 1.5, -3, True, [], [1, 2, 3], np.full(7, np.nan), np.zeros((7, 7)), object(), {"a": 1}, float("inf")]


def test_no_panic_on_garbage(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # junk names such as "x" become files here
    s = lwa4.scenario("free_motion")
    for key in lwa4.Scenario.OVERRIDES:
        for junk in GARBAGE:
            for target in ("setattr", "override"):
                if target == "setattr":
                    no_panic(f"{target} {key}={junk!r}", setattr, s.copy(), key, junk)
                else:
                    # A lambda: for key "duration" the call itself raises TypeError (twice given).
                    no_panic(f"{target} {key}={junk!r}", lambda: lwa4.run(s, duration=0.02, **{key: junk}))
    run = lwa4.run("free_motion", duration=0.05)
    calls = [
        (lwa4.run, 1),
        (lwa4.run_many, 1),
        (lwa4.scenario, 1),
        (lwa4.Scenario, 1),
        (lwa4.Scenario.from_dict, 1),
        (lwa4.Scenario.from_json, 1),
        (lwa4.Scenario.from_toml, 1),
        (lwa4.Scenario.load, 1),
        (s.save, 1),
        (s.replace, 0),
        (run.save_mcap, 1),
        (run.plot, 1),
        (run.save, 1),
        (run.to_bytes, 0),
        (lwa4.Run.from_bytes, 1),
    ]
    for fn, nargs in calls:
        for junk in GARBAGE:
            no_panic(f"{fn}({junk!r})", fn, *([junk] * nargs))
    public = {n for n, _ in inspect.getmembers(lwa4.Run) if not n.startswith("_") and callable(getattr(run, n))}
    assert public == {"from_bytes", "metrics_table", "plot", "save", "save_mcap", "to_bytes"}


# -------------------------------------------------------------- deprecated spellings

_OLD = {"name": "old", "sim": {"duration": 0.02}, "plant": {"disturbance": {"kind": "constant", "torque": [0.5] + [0.0] * 6}}}
_OLD_TOML = 'name = "old"\n[sim]\nduration = 0.02\n[plant.disturbance]\nkind = "constant"\ntorque = [0.5, 0, 0, 0, 0, 0, 0]\n'
_NOTE = r'plant.disturbance: the key "kind" is deprecated .* write "type"'


def _check_new_spelling(s):
    d = s.to_dict()["plant"]["disturbance"]
    assert d == {"type": "constant", "torque": [0.5] + [0.0] * 6}
    assert "kind" not in s.to_json() and "kind" not in s.to_toml()


def test_the_old_disturbance_tag_warns_on_every_path(tmp_path):
    """``"kind"`` (the old tag key of a disturbance) is read for one release: a
    ``DeprecationWarning`` from every way a scenario is read, and the new ``"type"`` when
    written."""
    (tmp_path / "old.json").write_text(json.dumps(_OLD))
    (tmp_path / "old.toml").write_text(_OLD_TOML)
    readers = [
        lambda: lwa4.Scenario.from_dict(_OLD),
        lambda: lwa4.Scenario.from_json(json.dumps(_OLD)),
        lambda: lwa4.Scenario.from_toml(_OLD_TOML),
        lambda: lwa4.Scenario.load(tmp_path / "old.json"),
        lambda: lwa4.Scenario.load(tmp_path / "old.toml"),
        lambda: lwa4.scenario(str(tmp_path / "old.json")),
        lambda: lwa4.scenario(tmp_path / "old.toml"),
    ]
    for read in readers:
        with pytest.warns(DeprecationWarning, match=_NOTE):
            s = read()
        _check_new_spelling(s)
    with pytest.warns(DeprecationWarning, match=_NOTE):
        run = lwa4.run(_OLD)
    _check_new_spelling(run.scenario)
    s.save(tmp_path / "new.json")
    assert '"type": "constant"' in (tmp_path / "new.json").read_text()


def test_the_new_spelling_does_not_warn(recwarn):
    new = {**_OLD, "plant": {"disturbance": {"type": "constant", "torque": [0.5] + [0.0] * 6}}}
    lwa4.Scenario.from_dict(new)
    lwa4.Scenario.from_toml(_OLD_TOML.replace("kind", "type"))
    assert not [w for w in recwarn if issubclass(w.category, DeprecationWarning)]


def test_every_scenario_field_is_strict():
    for bad in [
        {"controller": {"pinv": {"type": "exact", "bogus": 1}}},
        {"controller": {"trajectory": {"type": "reference", "bogus": 1}}},
        {"controller": {"objective": {"type": "obstacles", "spheres": [], "law": {"type": "thesis", "bogus": 1}}}},
        {"controller": {"trajectory": {"type": "path", "segments": [{"type": "hold", "duration": 1, "bogus": 1}]}}},
        {"sim": {"tolerance": {"bogus": 1}}},
        {"robot": {"type": "lwa4", "bogus": 1}},
    ]:
        with pytest.raises(lwa4.ScenarioError, match="unknown field `bogus`"):
            lwa4.Scenario.from_dict({"name": "x", **bad})
