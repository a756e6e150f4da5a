"""lwa4.Controller, the trajectories and lwa4.objectives from Python.

Null-space properties (thesis eqs. 5.15–5.17) measured with ``robot.jacobian``, the
pseudo-inverse policies at the straight-arm singularity, the diagnostics dict, the
objectives against lwa4.Robot's measures, every error path, a garbage sweep (no panic),
and concurrent use of one controller. The closed loop itself is checked against an
independent oracle in ``test_oracle_loop.py``.
"""

from __future__ import annotations

import inspect
import math
import threading

import numpy as np
import pytest

import lwa4
from lwa4 import objectives as ob
from no_panic import no_panic

Q0 = np.array(lwa4.LWA4_Q0)
Z7 = np.zeros(7)
STEP_FIELDS = {
    "t",
    "tau",
    "x",
    "x_dot",
    "x_d",
    "x_d_dot",
    "x_d_ddot",
    "e",
    "e_dot",
    "qdd_ref",
    "g",
    "g_dot",
    "e_n_dot",
    "theta_n_dot",
    "theta_n_ddot",
    "objective",
    "manipulability",
    "det_jjt",
    "compatibility",
    "sigma_min",
    "damping",
    "clearance",
    "min_clearance",
    "qdd_lower",
    "qdd_upper",
    "mqdd_lower",
    "mqdd_upper",
    "task_scale",
    "subtask_scale",
    "saturated",
    "saturated_torques",
    "limits_feasible",
}


@pytest.fixture(scope="module")
def r() -> lwa4.Robot:
    return lwa4.Robot.lwa4()


@pytest.fixture(scope="module")
def traj(r) -> lwa4.ReferenceTrajectory:
    return lwa4.ReferenceTrajectory(r, Q0)


def objectives_under_test():
    return [
        ob.JointMotion(),
        ob.Singularity(50),
        ob.ImpactForce(30, [1, 0, 0], maximize=True),
        ob.ImpactForce(100, [0, 1, 1], maximize=False),
        ob.JointLimits(2.0),
        ob.PotentialEnergy(0.1),
        ob.Obstacles([lwa4.Sphere([0.0, -0.05, 0.6])], vm=50),
        ob.Obstacles(
            [lwa4.Sphere([0.14, 0.4, 0.62], 0.05, velocity=[0, -0.04, 0])],
            vm=5,
            law="soi",
            link_radius=0.04,
            influence=0.2,
            safety=0.02,
        ),
        ob.Sum([(1.0, ob.Singularity(50)), (0.5, ob.JointLimits(1.0))]),
    ]


def random_states(count: int, seed: int):
    rng = np.random.default_rng(seed)
    for _ in range(count):
        yield float(rng.uniform(0, 20)), Q0 + rng.uniform(-1.0, 1.0, 7), rng.uniform(-1.0, 1.0, 7)


# ------------------------------------------------------------------ null space


@pytest.mark.parametrize("objective", objectives_under_test(), ids=repr)
def test_subtask_stays_in_the_null_space(r, traj, objective):
    """J θ̈_N ≈ 0 and J ė_N ≈ 0 (eqs. 5.15–5.17) with J from robot.jacobian, and the
    commanded acceleration reproduces the task: J q̈_ref = ẍ_d + K_v ė + K_p e − J̇ q̇."""
    c = lwa4.Controller(r, traj, kp=[100, 80, 60], kv=[100, 90, 80], kn=np.linspace(50, 150, 7), objective=objective)
    for t, q, qd in random_states(10, seed=3):
        _, d = c.step(t, q, qd)
        j = r.jacobian(q)[:3]
        jn = np.linalg.norm(j, 2)
        for key in ("theta_n_ddot", "e_n_dot", "theta_n_dot"):
            v = d[key]
            assert np.linalg.norm(j @ v) <= 1e-10 * max(jn * np.linalg.norm(v), 1e-12), key
        # J(I − J⁺J) θ̈_N = 0 too, with J⁺ from numpy.
        jp = np.linalg.pinv(j)
        p = np.eye(7) - jp @ j
        assert np.linalg.norm(j @ p @ d["theta_n_ddot"]) <= 1e-10 * max(np.linalg.norm(d["theta_n_ddot"]), 1e-12)
        a = d["x_d_ddot"] + np.array([100, 90, 80]) * d["e_dot"] + np.array([100, 80, 60]) * d["e"]
        a = a - r.jdot_qd(q, qd)[:3]
        np.testing.assert_allclose(j @ d["qdd_ref"], a, rtol=0, atol=1e-10 * max(np.abs(a).max(), 1.0))
        np.testing.assert_allclose(d["x"], r.tool_position(q), rtol=0, atol=1e-15)
        np.testing.assert_allclose(d["x_dot"], j @ qd, rtol=0, atol=1e-14)


def test_torque_is_computed_torque(r, traj):
    """τ = M q̈_ref + G (gravity model) and = rnea(q, q̇, q̈_ref) (full model)."""
    for model in ("gravity", "full"):
        c = lwa4.Controller(r, traj, objective=ob.Singularity(50), model=model)
        for t, q, qd in random_states(5, seed=4):
            tau, d = c.step(t, q, qd)
            want = r.rnea(q, qd if model == "full" else Z7, d["qdd_ref"])
            if model == "gravity":
                want = r.mass_matrix(q) @ d["qdd_ref"] + r.gravity(q)
            np.testing.assert_allclose(tau, want, rtol=0, atol=1e-12 * max(np.abs(want).max(), 1))


def test_free_self_motion(r, traj):
    c = lwa4.Controller(r, traj)
    _, d = c.step(1.0, Q0 + 0.1, np.full(7, 0.2))
    np.testing.assert_array_equal(d["theta_n_ddot"], 0.0)
    np.testing.assert_array_equal(d["g"], 0.0)
    np.testing.assert_array_equal(d["e_n_dot"], -d["theta_n_dot"])
    assert math.isnan(d["objective"])
    assert c.objective is None


def test_diagnostics_dict_has_every_step_field(r, traj):
    c = lwa4.Controller(r, traj, objective=ob.Obstacles([lwa4.Sphere([0, -0.05, 0.6])], vm=50))
    tau, d = c.step(0.5, Q0, Z7)
    assert set(d) == STEP_FIELDS
    assert d["t"] == 0.5
    assert d["clearance"].shape == (4,) and len(c.clearance_pairs) == 4
    assert d["min_clearance"] == d["clearance"].min() > 0
    for k in ("x", "x_dot", "x_d", "x_d_dot", "x_d_ddot", "e", "e_dot"):
        assert d[k].shape == (3,) and d[k].dtype == np.float64
    for k in ("tau", "qdd_ref", "g", "g_dot", "e_n_dot", "theta_n_dot", "theta_n_ddot"):
        assert d[k].shape == (7,)
    assert abs(d["manipulability"] - r.manipulability(Q0)) < 1e-15
    assert abs(d["det_jjt"] - r.det_jjt(Q0)) < 1e-15
    assert abs(d["compatibility"] - r.compatibility(Q0, [1, 0, 0])) < 1e-15
    assert math.isnan(d["objective"])
    np.testing.assert_array_equal(c.torque(0.5, Q0, Z7), tau)


def test_torque_batch_equals_per_call(r, traj):
    c = lwa4.Controller(r, traj, objective=ob.Singularity(50))
    rng = np.random.default_rng(5)
    n = 200
    ts = rng.uniform(0, 20, n)
    qs = Q0 + rng.uniform(-1, 1, (n, 7))
    qds = rng.uniform(-1, 1, (n, 7))
    got = c.torque_batch(ts, qs, qds)
    want = np.stack([c.torque(ts[i], qs[i], qds[i]) for i in range(n)])
    np.testing.assert_array_equal(got, want)
    with pytest.raises(lwa4.DimensionError, match=r"t: expected shape \(200,\)"):
        c.torque_batch(ts[:5], qs, qds)
    qs[17] = 0.0  # the straight arm: singular for the exact policy
    with pytest.raises(lwa4.SingularError, match="^row 17: "):
        c.torque_batch(ts, qs, qds)


# -------------------------------------------------------------------- singularity


def test_exact_policy_is_singular_at_the_straight_arm(r, traj):
    c = lwa4.Controller(r, traj, pinv="exact")
    with pytest.raises(lwa4.SingularError, match="damped or svd"):
        c.step(1.0, Z7, Z7)
    # The controller stays usable.
    assert np.all(np.isfinite(c.torque(1.0, Q0, Z7)))


@pytest.mark.parametrize("pinv,kw", [("damped", {}), ("damped", {"threshold": 0.1, "max_damping": 0.05}), ("svd", {})])
def test_bounded_policies_at_the_straight_arm(r, traj, pinv, kw):
    c = lwa4.Controller(r, traj, objective=ob.Singularity(50), pinv=pinv, **kw)
    assert math.isfinite(c.pinv_norm_bound)
    for qd in (Z7, np.full(7, 0.3)):
        for q in (Z7, np.full(7, 1e-9), np.full(7, 1e-4)):
            tau, d = c.step(2.0, q, qd)
            assert np.all(np.isfinite(tau)), (q, qd, tau)
            assert np.all(np.isfinite(d["qdd_ref"]))
            assert d["sigma_min"] < 1e-3
            if pinv == "damped":
                assert d["damping"] > 0.0
    if pinv == "damped":
        assert c.threshold == kw.get("threshold", 0.04) and c.max_damping == kw.get("max_damping", 0.04)


# --------------------------------------------------------------------- objectives


def test_objective_values_against_the_robot(r):
    rng = np.random.default_rng(6)
    for _ in range(5):
        q = Q0 + rng.uniform(-1, 1, 7)
        qd = rng.uniform(-1, 1, 7)
        f, g, gd = ob.Singularity(50).evaluate(r, q, qd)
        assert abs(f - 50 * r.det_jjt(q)) <= 1e-14
        np.testing.assert_allclose(g, 50 * r.det_jjt_gradient(q), rtol=0, atol=1e-13)
        np.testing.assert_allclose(gd, 50 * r.det_jjt_gradient_dot(q, qd), rtol=0, atol=1e-12)
        f, g, gd = ob.ImpactForce(30, [2, 0, 0]).evaluate(r, q, qd)
        assert abs(f - 30 * r.compatibility(q, [1, 0, 0])) <= 1e-14
        np.testing.assert_allclose(g, -30 * r.compatibility_gradient(q, [1, 0, 0]), rtol=0, atol=1e-13)
        np.testing.assert_allclose(gd, -30 * r.compatibility_gradient_dot(q, qd, [1, 0, 0]), rtol=0, atol=1e-12)
        f, g, gd = ob.ImpactForce(30, [1, 0, 0], maximize=False).evaluate(r, q, qd)
        np.testing.assert_allclose(g, 30 * r.compatibility_gradient(q, [1, 0, 0]), rtol=0, atol=1e-13)
        f, g, _ = ob.PotentialEnergy(2.0).evaluate(r, q)
        assert abs(f + 2.0 * r.potential_energy(q)) <= 1e-12
        np.testing.assert_allclose(g, -2.0 * r.gravity(q), rtol=0, atol=1e-12)
        f, g, gd = ob.JointMotion().evaluate(r, q, qd)
        assert f == 0 and not g.any() and not gd.any()


def test_sum_is_the_weighted_sum(r):
    a, b = ob.Singularity(50), ob.JointLimits(2.0)
    q, qd = Q0 + 0.3, np.full(7, 0.2)
    fa, ga, gda = a.evaluate(r, q, qd)
    fb, gb, gdb = b.evaluate(r, q, qd)
    f, g, gd = ob.Sum([(2.0, a), (-0.5, b)]).evaluate(r, q, qd)
    assert abs(f - (2 * fa - 0.5 * fb)) < 1e-14
    np.testing.assert_allclose(g, 2 * ga - 0.5 * gb, atol=1e-14)
    np.testing.assert_allclose(gd, 2 * gda - 0.5 * gdb, atol=1e-14)


def test_gradients_against_finite_differences_of_f(r):
    """g = ±∇f for every objective with a value, by central differences of f."""
    q = Q0 + np.array([0.1, -0.2, 0.3, 0.1, -0.1, 0.2, 0.05])
    h = 1e-6
    for objective, sign in [
        (ob.Singularity(50), 1),
        (ob.ImpactForce(30, [1, 0, 0]), -1),
        (ob.ImpactForce(30, [0, 0, 1], maximize=False), 1),
        (ob.JointLimits(2.0), 1),
        (ob.PotentialEnergy(1.0), 1),
    ]:
        _, g, _ = objective.evaluate(r, q)
        fd = np.array([(objective.evaluate(r, q + h * e)[0] - objective.evaluate(r, q - h * e)[0]) / (2 * h) for e in np.eye(7)])
        np.testing.assert_allclose(g, sign * fd, rtol=0, atol=1e-8 * max(np.abs(fd).max(), 1e-3))


def test_objective_round_trips_and_equality():
    for o in objectives_under_test():
        back = ob.Objective.from_dict(o.to_dict())
        assert type(back) is type(o) and back == o and back.to_dict() == o.to_dict()
    assert ob.Singularity(50).to_dict() == {"type": "singularity", "k": 50.0}
    o = ob.Obstacles([lwa4.Sphere([0, 0, 1], 0.1)], vm=3, law="soi", influence=0.3, safety=0.05, link_radius=0.02)
    assert (o.vm, o.law, o.influence, o.safety, o.link_radius) == (3.0, "soi", 0.3, 0.05, 0.02)
    assert o.spheres[0].radius == 0.1 and o.spheres[0].motion == "static"
    s = ob.Sum([(1.0, ob.JointMotion()), (2.0, {"type": "singularity", "k": 5})])
    assert [w for w, _ in s.terms] == [1.0, 2.0] and s.terms[1][1] == ob.Singularity(5)


def test_sphere_motions():
    s = lwa4.Sphere([0.1, 0.2, 0.3], 0.05, velocity=[0.0, -0.04, 0.0])
    np.testing.assert_allclose(s.position(10.0), [0.1, -0.2, 0.3], atol=1e-15)
    np.testing.assert_allclose(s.velocity(3.0), [0.0, -0.04, 0.0])
    c = lwa4.Sphere.circular([0, 0, 0.5], [0, 0, 2], [0.2, 0, 0.5], angular_velocity=np.pi / 2, radius=0.01)
    np.testing.assert_allclose(c.position(1.0), [0.0, 0.2, 0.5], atol=1e-15)
    np.testing.assert_allclose(c.velocity(0.0), [0.0, 0.2 * np.pi / 2, 0.0], atol=1e-15)
    p = lwa4.Sphere.samples([0.0, 1.0, 2.0], [[0, 0, 0], [0, 0.1, 0], [0, 0.2, 0]])
    np.testing.assert_allclose(p.position(1.0), [0, 0.1, 0], atol=1e-15)
    np.testing.assert_allclose(p.position(5.0), [0, 0.2, 0], atol=1e-15)
    for sph in (s, c, p):
        assert lwa4.Sphere.from_dict(sph.to_dict()) == sph


def test_moving_obstacle_controller(r, traj):
    """A sphere moving through the elbow: clearances follow its motion, ġ includes ∂g/∂t."""
    moving = lwa4.Sphere([0.14, 0.4, 0.62], 0.05, velocity=[0.0, -0.04, 0.0])
    o = ob.Obstacles([moving], vm=5, law="soi", link_radius=0.04, influence=0.2, safety=0.02)
    c = lwa4.Controller(r, traj, objective=o)
    _, d0 = c.step(0.0, Q0, Z7)
    _, d1 = c.step(10.0, Q0, Z7)
    assert d1["min_clearance"] < d0["min_clearance"]
    assert np.any(d1["g_dot"] != 0.0)  # at rest: ġ is the obstacle's motion, ∂g/∂t


# --------------------------------------------------------------------- trajectories


def test_trajectories():
    p = lwa4.PathTrajectory(
        [0, 0, 0],
        [
            lwa4.PathSegment.line([0, 0.1, 0], 2.0),
            lwa4.PathSegment.arc([0, 0, 0], [0, 0, 1], np.pi / 2, 1.0),
            lwa4.PathSegment.hold(0.5),
        ],
    )
    x, v, a = p.sample(1.0)
    np.testing.assert_allclose(x, [0, 0.05, 0], atol=1e-15)  # s(½) = ½
    np.testing.assert_allclose(p.end_point, [-0.1, 0, 0], atol=1e-15)
    assert p.corner_times == [0.0, 2.0, 3.0, 3.5] and p.end_time == 3.5
    np.testing.assert_array_equal(p.sample(2.0)[1], 0.0)
    c = lwa4.ConstantTarget([0.1, 0.2, 0.3])
    np.testing.assert_array_equal(c.sample(5.0)[0], [0.1, 0.2, 0.3])
    s = lwa4.SampledTrajectory([0.0, 1.0, 2.0], [[0, 0, 0], [1, 0, 0], [1, 1, 0]])
    np.testing.assert_allclose(s.sample(1.0)[0], [1, 0, 0], atol=1e-15)
    np.testing.assert_array_equal(s.sample(0.0)[1], 0.0)
    ref = lwa4.ReferenceTrajectory.at([0, 0, 1])
    np.testing.assert_allclose(ref.sample(4.0)[0], [0, 0.15, 1], atol=1e-15)
    # FD check of the analytic derivatives of a path.
    for traj in (p, s, ref):
        for t in np.linspace(0.1, 3.3, 9):
            h = 1e-5
            xp, vp, _ = traj.sample(t + h)
            xm, vm, _ = traj.sample(t - h)
            _, v, a = traj.sample(t)
            np.testing.assert_allclose(v, (xp - xm) / (2 * h), atol=1e-8)
            np.testing.assert_allclose(a, (vp - vm) / (2 * h), atol=1e-6)


def test_constant_target_regulation(r):
    """With an exact model and the full N_c, the task converges as ë + K_v ė + K_p e = 0."""
    goal = r.tool_position(Q0) + np.array([0.0, 0.02, -0.01])
    c = lwa4.Controller(r, lwa4.ConstantTarget(goal), kp=100, kv=20, objective=ob.JointMotion(), model="full")
    q, qd, dt = Q0.copy(), Z7.copy(), 1e-3
    for i in range(2000):  # semi-implicit Euler, 2 s
        tau = c.torque(i * dt, q, qd)
        qdd = r.forward_dynamics(q, qd, tau)
        qd = qd + dt * qdd
        q = q + dt * qd
    assert np.linalg.norm(r.tool_position(q) - goal) < 1e-5


# ----------------------------------------------------------------------- errors


@pytest.mark.parametrize(
    "kwargs,cls,match",
    [
        ({"kp": -1}, lwa4.ParameterError, "kp"),
        ({"kv": math.nan}, lwa4.ParameterError, "kv"),
        ({"kn": [100] * 6}, lwa4.DimensionError, "kn: expected length 7, got 6"),
        ({"kp": [1, 2]}, lwa4.DimensionError, "kp: expected length 3"),
        ({"kp": [[1, 2, 3]]}, lwa4.DimensionError, "kp"),
        ({"kp": "x"}, lwa4.InputError, "kp"),
        ({"kp": True}, lwa4.InputError, "kp"),
        ({"model": "fast"}, lwa4.ParameterError, "model: unknown name 'fast'; expected one of 'gravity', 'full'"),
        ({"pinv": "magic"}, lwa4.ParameterError, "pinv='magic': unknown variant `magic`, expected one of `exact`, `damped`, `svd`"),
        ({"pinv": "exact", "threshold": 0.1}, lwa4.ParameterError, "pinv='exact': unknown field `threshold`"),
        ({"threshold": 0.1}, lwa4.ParameterError, "pinv='exact': unknown field `threshold`"),
        ({"pinv": "svd", "max_damping": 0.1}, lwa4.ParameterError, "pinv='svd': unknown field `max_damping`"),
        ({"pinv": "damped", "threshold": -0.1}, lwa4.ParameterError, "damping threshold"),
        ({"pinv": "damped", "max_damping": 0.0}, lwa4.ParameterError, "max damping"),
        ({"pinv": "svd", "threshold": math.nan}, lwa4.NonFiniteError, "pinv: threshold is not finite"),
        ({"max_damping": 0.1, "damping": 0.1}, lwa4.ParameterError, "old name of max_damping"),
        ({"compatibility_direction": [0, 0, 0]}, lwa4.ParameterError, "non-zero"),
        ({"compatibility_direction": [0, math.nan, 1]}, lwa4.NonFiniteError, "compatibility direction"),
        ({"objective": "singularity"}, lwa4.InputError, "objective"),
        ({"objective": {"type": "nope"}}, lwa4.ScenarioError, "objective"),
        ({"clearance": [1, 2]}, lwa4.InputError, "clearance"),
        ({"clearance": [lwa4.Sphere([0, 0, 1])], "clearance_link_radius": -1}, lwa4.ParameterError, "link radius"),
    ],
)
def test_bad_controller_parameters(r, traj, kwargs, cls, match):
    with pytest.raises(cls, match=match):
        lwa4.Controller(r, traj, **kwargs)


@pytest.mark.parametrize(
    "make,cls,match",
    [
        (lambda: ob.Singularity(-1), lwa4.ParameterError, "singularity k"),
        (lambda: ob.Singularity(math.nan), lwa4.ParameterError, "singularity k"),
        (lambda: ob.JointMotion(-1), lwa4.ParameterError, "joint motion k"),
        (lambda: ob.ImpactForce(30, [0, 0, 0]), lwa4.ParameterError, "non-zero"),
        (lambda: ob.ImpactForce(30, [math.nan, 0, 0]), lwa4.NonFiniteError, "impact direction"),
        (lambda: ob.ImpactForce(-30), lwa4.ParameterError, "impact k"),
        (lambda: ob.ImpactForce(30, [1, 0]), lwa4.DimensionError, r"u: expected shape \(3,\)"),
        (lambda: ob.JointLimits(math.inf), lwa4.ParameterError, "joint limits k"),
        (lambda: ob.PotentialEnergy(-2), lwa4.ParameterError, "potential energy k"),
        (lambda: ob.Obstacles([], vm=-1), lwa4.ParameterError, "vm"),
        (lambda: ob.Obstacles([], law="magnet"), lwa4.ParameterError, "law='magnet': unknown variant `magnet`, expected `thesis` or `soi`"),
        (lambda: ob.Obstacles([], law="soi", influence=0.1), lwa4.ParameterError, "law='soi': missing field `safety`"),
        (lambda: ob.Obstacles([], law="soi", influence=0.1, safety=0.1), lwa4.ParameterError, "influence"),
        (lambda: ob.Obstacles([], law="soi", influence=0.05, safety=0.1), lwa4.ParameterError, "influence"),
        (lambda: ob.Obstacles([], law="soi", influence=0.2, safety=-0.1), lwa4.ParameterError, "safety"),
        (lambda: ob.Obstacles([], law="thesis", influence=0.2), lwa4.ParameterError, "law='thesis': unknown field `influence`"),
        (lambda: ob.Obstacles([], influence=0.2), lwa4.ParameterError, "law='thesis': unknown field `influence`"),
        (lambda: ob.Obstacles([], link_radius=-0.1), lwa4.ParameterError, "link radius"),
        (lambda: ob.Obstacles([[0, 0, 1]]), lwa4.InputError, r"spheres\[0\]"),
        (lambda: ob.Obstacles(5), lwa4.InputError, "spheres"),
        (lambda: ob.Sum([]), lwa4.ParameterError, "at least one"),
        (lambda: ob.Sum([(math.nan, ob.JointMotion())]), lwa4.ParameterError, "sum weight"),
        (lambda: ob.Sum([(1.0,)]), lwa4.InputError, r"terms\[0\]"),
        (lambda: ob.Sum([(1.0, None)]), lwa4.InputError, "None"),
        (lambda: lwa4.Sphere([0, 0, 1], -0.1), lwa4.ParameterError, "obstacle radius"),
        (lambda: lwa4.Sphere([0, math.nan, 1]), lwa4.NonFiniteError, "obstacle position"),
        (lambda: lwa4.Sphere([0, 0, 1], velocity=[math.inf, 0, 0]), lwa4.NonFiniteError, "velocity"),
        (lambda: lwa4.Sphere.circular([0, 0, 0], [0, 0, 0], [1, 0, 0], 1.0), lwa4.ParameterError, "axis"),
        (lambda: lwa4.Sphere.samples([0.0, 0.0], [[0, 0, 0], [1, 0, 0]]), lwa4.ParameterError, "increase"),
        (lambda: lwa4.Sphere.samples([0.0], [[0, 0, 0]]), lwa4.ParameterError, "at least 2"),
        (lambda: lwa4.Sphere.samples([0.0, 1.0], [[0, 0, 0]]), lwa4.DimensionError, "sample points"),
        (lambda: lwa4.PathTrajectory([0, 0, 0], [lwa4.PathSegment.line([0, 0, 1], 0.0)]), lwa4.ParameterError, "duration"),
        (lambda: lwa4.PathTrajectory([0, 0, 0], [lwa4.PathSegment.arc([0, 0, 0], [0, 0, 0], 1, 1)]), lwa4.ParameterError, "arc axis"),
        (lambda: lwa4.PathTrajectory([0, 0, 0], ["line"]), lwa4.InputError, r"segments\[0\]"),
        (lambda: lwa4.ConstantTarget([0, 0, math.nan]), lwa4.NonFiniteError, "target"),
        (lambda: lwa4.SampledTrajectory([1.0, 0.5], [[0, 0, 0], [1, 0, 0]]), lwa4.ParameterError, "increase"),
        (lambda: lwa4.SampledTrajectory([0.0, 1.0], [[0, 0], [1, 0]]), lwa4.DimensionError, r"\(N, 3\)"),
        (lambda: lwa4.ReferenceTrajectory(lwa4.Robot.lwa4(), [0, 0]), lwa4.DimensionError, "q0"),
        (lambda: lwa4.ReferenceTrajectory(lwa4.Robot.from_dh([[0.1, 0.2, 0]])), lwa4.DimensionError, "q0"),
        (lambda: ob.Objective.from_dict({"type": "singularity", "k": -1}), lwa4.ParameterError, "singularity k"),
        (lambda: ob.Objective.from_dict({"type": "singularity", "gain": 1}), lwa4.ScenarioError, "gain"),
    ],
)
def test_bad_objective_and_trajectory_parameters(make, cls, match):
    with pytest.raises(cls, match=match):
        make()


def test_joint_limits_need_limits():
    arm = lwa4.Robot.from_dh([[0.1, 0.2, 0], [0, 0.3, 0], [0, 0.2, 0], [0, 0.1, 0]])
    with pytest.raises(lwa4.ParameterError, match="no joint with finite"):
        lwa4.Controller(arm, lwa4.ConstantTarget([0.5, 0, 0.1]), objective=ob.JointLimits())


def test_step_input_errors(r, traj):
    c = lwa4.Controller(r, traj, objective=ob.Singularity(50))
    with pytest.raises(lwa4.DimensionError, match=r"q: expected shape \(7,\), got \(6,\)"):
        c.step(0.0, np.zeros(6), Z7)
    with pytest.raises(lwa4.NonFiniteError, match=r"qd\[2\]"):
        c.step(0.0, Q0, [0, 0, math.nan, 0, 0, 0, 0])
    with pytest.raises(lwa4.NonFiniteError, match=r"^t\[0\]"):
        c.step(math.inf, Q0, Z7)
    with pytest.raises(lwa4.NonFiniteError, match="t is not finite"):
        traj.sample(math.nan)
    with pytest.raises(lwa4.InputError):
        c.step(0.0, "q", Z7)
    with pytest.raises(TypeError):
        c.step("now", Q0, Z7)


# ---------------------------------------------------------------- garbage sweep

GARBAGE = [None, "x", 1.5, -3, True, [], [1, 2, 3], np.zeros(7) + 1j, np.full(7, np.nan), np.zeros((7, 7)), object(), {"a": 1}, float("inf")]


def _call_all(fn, good: list) -> None:
    for pos in range(len(good)):
        for junk in GARBAGE:
            args = list(good)
            args[pos] = junk
            no_panic(f"{fn}{tuple(type(a).__name__ for a in args)}", fn, *args)


def test_no_panic_on_garbage(r, traj):
    sphere = lwa4.Sphere([0, 0, 0.5])
    constructors = [
        (lwa4.Controller, [r, traj, 100, 100, 100, ob.Singularity(50), "gravity", "damped", 0.04, 0.04, [1, 0, 0], [sphere], 0.0]),
        (lwa4.ReferenceTrajectory, [r, Q0]),
        (lwa4.ReferenceTrajectory.at, [[0, 0, 1]]),
        (lwa4.PathTrajectory, [[0, 0, 0], [lwa4.PathSegment.hold(1.0)], 0.0]),
        (lwa4.PathSegment.line, [[0, 0, 1], 1.0]),
        (lwa4.PathSegment.arc, [[0, 0, 0], [0, 0, 1], 1.0, 1.0]),
        (lwa4.ConstantTarget, [[0, 0, 1]]),
        (lwa4.SampledTrajectory, [[0.0, 1.0], [[0, 0, 0], [1, 0, 0]]]),
        (lwa4.Sphere, [[0, 0, 1], 0.1, [0, 0, 0]]),
        (lwa4.Sphere.circular, [[0, 0, 0], [0, 0, 1], [1, 0, 0], 1.0, 0.1]),
        (lwa4.Sphere.samples, [[0.0, 1.0], [[0, 0, 0], [1, 0, 0]], 0.0]),
        (lwa4.Sphere.from_dict, [sphere.to_dict()]),
        (ob.JointMotion, [1.0]),
        (ob.Singularity, [1.0]),
        (ob.ImpactForce, [1.0, [1, 0, 0], True]),
        (ob.Obstacles, [[sphere], 50.0, "soi", 0.0, 0.2, 0.02]),
        (ob.JointLimits, [1.0]),
        (ob.PotentialEnergy, [1.0]),
        (ob.Sum, [[(1.0, ob.JointMotion())]]),
        (ob.Objective.from_dict, [{"type": "singularity", "k": 1}]),
    ]
    for fn, good in constructors:
        _call_all(fn, good)
    c = lwa4.Controller(r, traj, objective=ob.Singularity(50), pinv="damped")
    _call_all(c.step, [1.0, Q0, Z7])
    _call_all(c.torque, [1.0, Q0, Z7])
    _call_all(c.torque_batch, [np.ones(2), np.tile(Q0, (2, 1)), np.zeros((2, 7))])
    _call_all(traj.sample, [1.0])
    _call_all(traj.sample_many, [np.ones(3)])
    _call_all(ob.Singularity(50).evaluate, [r, Q0, Z7, 0.0])
    _call_all(sphere.position, [1.0])
    # Every public method was exercised.
    public = [n for n, _ in inspect.getmembers(lwa4.Controller) if not n.startswith("_") and n != "damping"]
    names = {n for n in public if callable(getattr(c, n))}
    assert names == {"step", "torque", "torque_batch"}


# ---------------------------------------------------------------------- threads


def test_concurrent_steps_on_one_controller(r, traj):
    """Eight threads step one controller; every result equals the single-threaded one."""
    c = lwa4.Controller(r, traj, objective=ob.Singularity(50))
    ref = lwa4.Controller(r, traj, objective=ob.Singularity(50))
    states = list(random_states(32, seed=9))
    want = [ref.step(t, q, qd)[0] for t, q, qd in states]
    errors: list[BaseException] = []

    def worker(seed: int):
        try:
            for i in range(400):
                k = (seed * 7 + i) % len(states)
                t, q, qd = states[k]
                np.testing.assert_array_equal(c.torque(t, q, qd), want[k])
                if i % 100 == 0:
                    np.testing.assert_array_equal(c.torque_batch(*map(np.array, zip(*states))), np.stack(want))
        except BaseException as e:  # noqa: BLE001 - reported below
            errors.append(e)

    threads = [threading.Thread(target=worker, args=(s,)) for s in range(8)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors, errors[0]


# ------------------------------------------------------- one vocabulary, one controller


def test_the_same_controller_from_a_scenario_and_from_lwa4_controller(r):
    """``lwa4.Controller(...)`` builds the ``ControllerSpec`` a scenario's ``controller``
    holds and calls its ``build``: the torque a run records at a state is the one
    ``Controller.step`` gives there, bit for bit."""
    s = lwa4.scenario("singularity").replace(
        duration=0.05, kn=[20.0, 30.0, 40.0, 50.0, 60.0, 70.0, 80.0], pinv="damped", pinv_threshold=0.05, model="full"
    )
    d = s.to_dict()["controller"]
    assert d["pinv"] == {"type": "damped", "threshold": 0.05, "max_damping": 0.04}
    c = lwa4.Controller(
        r,
        lwa4.ReferenceTrajectory(r, Q0),
        kn=d["gains"]["kn"],
        objective=ob.Objective.from_dict(d["objective"]),
        model=d["model"],
        pinv=d["pinv"]["type"],
        threshold=d["pinv"]["threshold"],
    )
    assert (c.kp, c.kv, c.model, c.pinv, c.threshold, c.max_damping) == (100.0, 100.0, "full", "damped", 0.05, 0.04)
    run = lwa4.run(s)
    for k in range(run.t.shape[0]):
        tau, _ = c.step(float(run.t[k]), run.q[k], run.qd[k])
        assert np.array_equal(tau, run.tau[k]), k


def test_defaults_are_the_scenario_defaults(r, traj):
    """Every default of the Python constructors is the scenario default: the signature's
    value equals what an empty spec gets."""
    import inspect

    for cls, data, key in [
        (ob.JointMotion, {"type": "joint_motion"}, "k"),
        (ob.Singularity, {"type": "singularity"}, "k"),
        (ob.JointLimits, {"type": "joint_limits"}, "k"),
        (ob.PotentialEnergy, {"type": "potential_energy"}, "k"),
        (ob.Obstacles, {"type": "obstacles", "spheres": []}, "vm"),
    ]:
        default = inspect.signature(cls).parameters[key].default
        assert getattr(ob.Objective.from_dict(data), key) == default, cls.__name__
        assert cls([]) == ob.Objective.from_dict(data) if cls is ob.Obstacles else cls() == ob.Objective.from_dict(data)
    assert ob.ImpactForce(1.0) == ob.Objective.from_dict({"type": "impact_force", "k": 1.0})
    assert ob.Obstacles([]).law == "thesis"
    c = lwa4.Controller(r, traj)
    s = lwa4.Scenario("x")
    assert (c.kp, c.kv, c.kn, c.model, c.pinv) == (s.kp, s.kv, s.kn, s.model, s.pinv) == (100.0, 100.0, 100.0, "gravity", "exact")
    damped = lwa4.Controller(r, traj, pinv="damped")
    assert (damped.threshold, damped.max_damping) == (0.04, 0.04)
    assert lwa4.Controller(r, traj, pinv="svd").threshold == 0.01


def test_names_are_the_scenario_names(r, traj):
    assert lwa4.PathSegment.hold(1.0).kind == "hold"
    assert lwa4.Sphere([0, 0, 1], velocity=[0, 1, 0]).motion == "linear"
    for o in objectives_under_test():
        assert o.kind == o.to_dict()["type"]
    assert repr(ob.Singularity(5)) == "Singularity(k=5)"
    assert "objective=singularity" in repr(lwa4.Controller(r, traj, objective=ob.Singularity()))


def test_manipulability_is_a_deprecated_alias_of_singularity():
    with pytest.warns(DeprecationWarning, match=r"lwa4.objectives.Manipulability is deprecated.*lwa4.objectives.Singularity"):
        old = ob.Manipulability
    assert old is ob.Singularity
    with pytest.warns(DeprecationWarning, match="Singularity"):
        from lwa4.objectives import Manipulability  # noqa: F401
    with pytest.raises(AttributeError, match="Nope"):
        ob.Nope  # noqa: B018


def test_damping_is_a_deprecated_name_of_max_damping(r, traj):
    with pytest.warns(DeprecationWarning, match=r"damping=.*max_damping="):
        c = lwa4.Controller(r, traj, pinv="damped", damping=0.05)
    assert c.max_damping == 0.05
    with pytest.warns(DeprecationWarning, match="Controller.max_damping"):
        assert c.damping == 0.05
