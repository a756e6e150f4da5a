"""lwa4.tasks, lwa4.Controller(tasks=...) and task-stack scenarios from Python (issue 11)."""

import pickle

import numpy as np
import pytest

import lwa4
from lwa4 import tasks

Q0 = np.asarray(lwa4.LWA4_Q0)
Z = np.zeros(7)


def test_tasks_are_their_scenario_data():
    p = tasks.Position("link_4", axes="z", kp=25)
    d = p.to_dict()
    assert d == {"type": "position", "frame": "link_4", "axes": "z", "reference": None, "kp": 25.0, "kv": 100.0}
    assert p.kind == "position" and p.frame == "link_4"
    assert tasks.Task.from_dict(d) == p and type(tasks.Task.from_dict(d)) is tasks.Position
    o = tasks.Orientation(reference=[0.1, 0.2, 0.3])
    assert o.to_dict()["reference"] == {"type": "constant", "rpy": [0.1, 0.2, 0.3]}
    pose = tasks.Pose("link_7", offset=[0, 0, 0.1], kp_rot=50)
    assert pose.to_dict()["frame"] == {"link": "link_7", "offset": [0.0, 0.0, 0.1], "rpy": None}
    assert pose.to_dict()["orientation"] == {"type": "initial"}
    assert tasks.Posture(np.zeros(7)).to_dict()["reference"] == {"type": "constant", "q": [0.0] * 7}
    lv = tasks.Level([tasks.Pose(), tasks.Posture()], pinv="damped", weight=2)
    assert lv.pinv == "damped" and lv.weight == 2.0 and len(lv.tasks) == 2
    assert lv.to_dict()["pinv"]["type"] == "damped"
    with pytest.raises(AttributeError):
        p.kind = "pose"  # type: ignore[misc]
    # Short forms: a str is the reference's type, a dict the scenario data itself.
    assert tasks.Position(reference="reference").to_dict()["reference"] == {"type": "reference"}
    assert tasks.Orientation(reference={"type": "initial"}) == tasks.Orientation()
    assert tasks.Level(tasks.Pose()).to_dict() == tasks.Pose().to_dict()  # the short form of a level


@pytest.mark.parametrize(
    "obj",
    [
        tasks.Position("link_4", axes="xz", reference={"type": "constant", "point": [0.1, 0.0, 0.6]}),
        tasks.Orientation("link_6", reference={"type": "keyframes", "times": [0, 1], "rpy": [[0, 0, 0], [0, 0, 1]]}),
        tasks.Orientation(reference={"type": "samples", "times": [0, 0.5, 1], "rpy": [[0, 0, 0], [0, 0.1, 0.5], [0, 0, 1]]}),
        tasks.Pose(kv=[1, 2, 3]),
        tasks.Posture(kp=[1.0] * 7),
        tasks.Level([tasks.Pose(), tasks.Posture()], pinv="damped", threshold=0.05),
    ],
)
def test_tasks_pickle_through_their_json_form(obj):
    back = pickle.loads(pickle.dumps(obj))
    assert back == obj and type(back) is type(obj) and back.to_dict() == obj.to_dict()


def test_a_one_level_tool_stack_is_the_thesis_controller():
    r = lwa4.Robot.lwa4()
    obj = lwa4.objectives.Singularity(k=50)
    thesis = lwa4.Controller(r, lwa4.ReferenceTrajectory(r), objective=obj)
    stack = lwa4.Controller(r, tasks=[tasks.Position()], objective=obj)
    rng = np.random.default_rng(3)
    for _ in range(5):
        q = Q0 + 0.2 * rng.standard_normal(7)
        qd = 0.3 * rng.standard_normal(7)
        t = float(rng.uniform(0, 20))
        a, b = thesis.torque(t, q, qd), stack.torque(t, q, qd)
        assert np.max(np.abs(a - b)) < 1e-10 * (1 + np.max(np.abs(a)))
    assert stack.tasks is not None
    assert [lv.to_dict() for lv in stack.tasks] == [
        {"type": "position", "frame": "tool", "axes": "xyz", "reference": None, "kp": 100.0, "kv": 100.0}
    ]
    assert stack.mode == "strict" and thesis.tasks is None
    assert "tasks=1 levels" in repr(stack)
    # The one-task getters have no meaning on a stack: each level has its own (stack.tasks).
    for name in ["kp", "kv", "pinv", "threshold", "max_damping"]:
        with pytest.raises(AttributeError, match=f"Controller.{name}: a task-stack controller has no single {name}"):
            getattr(stack, name)
        getattr(thesis, name)


def test_stack_diagnostics_per_level():
    r = lwa4.Robot.lwa4()
    c = lwa4.Controller(r, tasks=[tasks.Pose(), [tasks.Position("link_4", axes="z")]],
                        objective=lwa4.objectives.Singularity(k=50), model="full")
    # At q0 the arm lies in the x-z plane: the one self-motion left by the 6-D pose swings
    # the elbow sideways, so the elbow height has no direction left (rank 0) and the
    # subtask keeps that one dimension.
    tau, diag = c.step(0.5, Q0, Z)
    assert tau.shape == (7,) and np.all(np.isfinite(tau))
    levels = diag["levels"]
    assert [lv["dim"] for lv in levels] == [6, 1] and [lv["rank"] for lv in levels] == [6, 0]
    assert diag["null_dim"] == 1 and levels[1]["sigma_min"] < 1e-9
    # Out of that plane the swing moves the elbow up too: rank 1, nothing left below.
    q = Q0 + np.array([0.0, 0.1, 0.3, 0.0, 0.2, 0.1, 0.0])
    tau, diag = c.step(0.5, q, 0.1 * np.ones(7))
    levels = diag["levels"]
    assert [lv["rank"] for lv in levels] == [6, 1] and diag["null_dim"] == 0
    for lv in levels:  # both feasible: achieved J_k q̈ = commanded a_k
        assert np.allclose(lv["achieved"], lv["commanded"], rtol=0, atol=1e-8 * (1 + np.max(np.abs(lv["commanded"]))))
    batch = c.torque_batch([0.5, 0.5], np.vstack([q, q]), 0.1 * np.ones((2, 7)))
    assert np.array_equal(batch[0], tau) and np.array_equal(batch[1], tau)
    w = lwa4.Controller(r, tasks=[tasks.Pose(), tasks.Posture()], mode="weighted")
    assert w.mode == "weighted" and np.all(np.isfinite(w.torque(0.5, q, Z)))


def test_a_stack_on_another_robot_needs_its_q0():
    panda = lwa4.scenario("panda_pose")
    assert panda.to_dict()["robot"] == {"type": "panda"}
    with pytest.raises(lwa4.DimensionError, match="q0"):
        lwa4.Controller(lwa4.Robot.from_dh([[0.0, 0.4, np.pi / 2], [0.0, 0.3, 0.0]]), tasks=[tasks.Posture()])
    two = lwa4.Controller(lwa4.Robot.from_dh([[0.0, 0.4, np.pi / 2], [0.0, 0.3, 0.0]]), tasks=[tasks.Posture()], q0=[0.1, 0.2])
    tau, diag = two.step(0.0, [0.1, 0.2], [0.0, 0.0])
    assert diag["levels"][0]["rank"] == 2 and np.allclose(diag["levels"][0]["e"], 0.0)


def test_stack_scenarios_run_from_python():
    names = lwa4.scenarios()
    assert names[:8] == ["free_motion", "joint_motion_min", "singularity", "impact_max", "impact_min",
                         "obstacle_one", "obstacle_two", "obstacle_moving"]
    assert set(names[8:]) == {"pose", "priorities", "priorities_weighted", "panda_pose", "linear_axis"}
    run = lwa4.run("priorities", duration=0.2)
    assert [lv["label"] for lv in run.levels] == ["1: position tool", "2: position link_4 (z)"]
    assert run.levels[0]["e"].shape == (21, 3) and run.levels[1]["e"].shape == (21, 1)
    assert run.levels[1]["parts"][0]["unit"] == "m"
    assert run.task_frames == []
    m = run.metrics["levels"]
    assert m[0]["rank_min"] == 3 and m[1]["rank_max"] == 1
    pose = lwa4.run("pose", duration=0.1)
    assert pose.task_frames[0]["reference"].shape == (11, 7)
    assert pose.levels[0]["e"].shape == (11, 6)
    # A stack scenario as a dict, with the Python tasks' data.
    d = {"name": "py_stack", "controller": {"tasks": [tasks.Pose().to_dict(), tasks.Level([tasks.Posture()]).to_dict()],
                                            "objective": {"type": "joint_limits"}}, "sim": {"duration": 0.05}}
    run = lwa4.run(d)
    assert len(run.levels) == 2 and run.metrics["levels"][1]["dim"] == 7
    sc = lwa4.Scenario.from_dict(d)
    assert pickle.loads(pickle.dumps(sc)).to_dict() == sc.to_dict()


def test_a_strict_stack_enforces_the_limits():
    """``limits="enforce"`` with ``tasks=`` (the multi-task SNS, docs/design.md §13): at random
    states every command is inside its box and every torque within its effort (RNEA), a
    command already inside is returned bitwise, each level reports its scale ``s_k`` and a
    kept, exact level meets ``J_k q̈ = s_k a_k``; a weighted stack refuses the limits."""
    r = lwa4.Robot.lwa4()
    stack = [tasks.Position(), tasks.Level([tasks.Position("link_4", axes="z")], pinv="damped")]
    kw = dict(tasks=stack, objective=lwa4.objectives.JointMotion(k=50), model="full")
    free, lim = lwa4.Controller(r, **kw), lwa4.Controller(r, limits="enforce", **kw)
    assert free.limits == "measure" and lim.limits == "enforce"
    _, d = free.step(0.0, Q0, Z)
    assert np.isinf(d["qdd_upper"]).all() and d["task_scale"] == 1.0 and d["limits_feasible"]
    assert [lv["scale"] for lv in d["levels"]] == [1.0, 1.0]
    lower, upper, vmax, effort = r.lower_limits, r.upper_limits, r.velocity_limits, r.effort_limits
    rng = np.random.default_rng(1212)
    counts = dict(inside=0, scaled=0, infeasible=0)
    for k in range(60):
        if k % 4 == 0:  # at the start, near the references, slow: inside every bound
            q, qd, t = Q0 + 0.002 * rng.standard_normal(7), 0.001 * rng.uniform(-vmax, vmax), 0.0
        else:
            q = 0.95 * rng.uniform(lower, upper)
            qd = rng.uniform(-vmax, vmax) * rng.choice([0.05, 0.3, 0.9])
            t = float(rng.uniform(0.0, 20.0))
        tau0, d0 = free.step(t, q, qd)
        tau, d = lim.step(t, q, qd)
        lo, hi, qdd = d["qdd_lower"], d["qdd_upper"], d["qdd_ref"]
        assert np.allclose(r.rnea(q, qd, qdd), tau, rtol=1e-9, atol=1e-9), k
        assert (np.abs(tau) <= effort * (1 + 1e-9)).all(), k
        if np.all((lo <= d0["qdd_ref"]) & (d0["qdd_ref"] <= hi)):
            assert tau.tobytes() == tau0.tobytes(), k
            counts["inside"] += 1
            continue
        if not d["limits_feasible"]:
            counts["infeasible"] += 1
            continue
        assert np.all((lo <= qdd) & (qdd <= hi)), k
        levels = d["levels"]
        assert levels[0]["scale"] == d["task_scale"], k
        for lv in levels:
            assert 0.0 <= lv["scale"] <= 1.0
            if lv["exact"]:
                a = lv["commanded"]
                err = np.linalg.norm(lv["achieved"] - lv["scale"] * a)
                assert err <= 1e-8 * (1 + np.linalg.norm(a)), (k, err)
        counts["scaled"] += any(lv["scale"] < 1.0 for lv in levels) or d["subtask_scale"] < 1.0
    assert counts["inside"] >= 3 and counts["scaled"] >= 10, counts
    with pytest.raises(lwa4.ParameterError, match="strict stack only"):
        lwa4.Controller(r, tasks=stack, mode="weighted", limits="enforce")


def test_limited_stack_scenarios_run_from_python():
    """``NAME_limited`` of a stack experiment, or ``Scenario.limits = "enforce"`` (the
    override): no violation, every level's scale in the metrics."""
    for sc in (lwa4.scenario("priorities_limited"), lwa4.scenario("priorities")):
        sc.limits = "enforce"
        run = lwa4.run(sc, duration=0.3)
        m = run.metrics
        lv = m["limit_violations"]
        assert (lv["position"]["steps"], lv["velocity"]["steps"], lv["effort"]["steps"]) == (0, 0, 0)
        assert m["enforced_limits"]["task_scale_min"] == m["levels"][0]["scale"]["min"]
        for level in m["levels"]:
            s = level["scale"]
            assert 0.0 <= s["min"] <= s["mean"] <= 1.0 and s["scaled_time_s"] >= 0.0
    assert "scale" not in lwa4.run("priorities", duration=0.05).metrics["levels"][0]
