"""The whole closed loop against an independent implementation (``closed_loop_oracle``).

The oracle shares nothing with lwa4: Pinocchio's model of the arm (built from the thesis's
DH table and docs/design.md §3's solids), Pinocchio's J, J̇, M, G and ABA, the thesis's equations
5.9, 5.13/5.22, 5.14 and J̇⁺ written out in numpy, ``g = k∇det(JJᵀ)`` (singularity) or
``g = −k∇(uᵀJJᵀu)`` (impact maximisation) and ``ġ`` by finite differences, docs/design.md §5's reference path, and a Bogacki–Shampine RK3 loop. Three loops run
the thesis's ``free_motion``, ``singularity`` and ``impact_max`` experiments for 1 s at
dt = 1 ms:

- **oracle**: the numpy controller on the Pinocchio plant;
- **hybrid**: ``lwa4.Controller`` on the Pinocchio plant (same numpy RK3 loop);
- **lwa4**: ``lwa4.run(name, duration=1)`` (Rust controller, Rust ABA plant, Rust RK3).

oracle vs lwa4 checks everything at once; hybrid vs lwa4 isolates the plant and the
integrator, oracle vs hybrid the controller. Measured (the table pytest prints at the end):
q agrees to ~3e-13 rad, q̇ to ~1e-12 rad/s, τ to ~7e-15 relative (free motion), ~5e-13
(singularity) and ~3e-12 (impact_max); one step alone to ~2e-12 (τ), with g ~4e-11 and
ġ ~7e-10 relative.
The tolerances (closed loop: q 1e-10 rad, τ 1e-9 relative to max |τ|; one step 1e-9) are
not tighter because the oracle's g and ġ are (nested) finite differences, ġ good to
~5e-10 relative (see ``closed_loop_oracle``): the largest error of the chain, which the
closed loop damps (K_N = 100) but a single step shows as is.
"""

from __future__ import annotations

import numpy as np
import pytest

import lwa4
from closed_loop_oracle import Q0, Arm, reference, simulate
from pin_models import record, rel_err

DURATION = 1.0
DT = 1e-3
RECORD_EVERY = 10  # lwa4-sim's default record interval, 10 ms
Q_TOL = 1e-10  # rad
TAU_TOL = 1e-9  # relative to max |τ|
STEP_TOL = 1e-9  # relative, one controller step

# Scenario name: (oracle objective, gain) with the thesis's gains (§6.3).
CASES = {"free_motion": (None, None), "singularity": ("singularity", 50.0), "impact_max": ("impact_max", 30.0)}


def oracle_arm(name: str) -> Arm:
    objective, k = CASES[name]
    return Arm(k=k, objective=objective or "singularity")


def lwa4_controller(name: str) -> lwa4.Controller:
    objective, k = CASES[name]
    r = lwa4.Robot.lwa4()
    obj = {
        None: None,
        "singularity": lambda: lwa4.objectives.Singularity(k),
        "impact_max": lambda: lwa4.objectives.ImpactForce(k, [1, 0, 0], maximize=True),
    }[objective]
    return lwa4.Controller(r, lwa4.ReferenceTrajectory(r, Q0), kp=100, kv=100, kn=100, objective=obj and obj())


@pytest.fixture(scope="module", params=list(CASES))
def loops(request):
    name = request.param
    arm = oracle_arm(name)
    oracle = simulate(lambda t, q, qd: arm.control(t, q, qd)["tau"], arm.plant, Q0, DURATION, DT, RECORD_EVERY)
    ctrl = lwa4_controller(name)
    hybrid = simulate(ctrl.torque, arm.plant, Q0, DURATION, DT, RECORD_EVERY)
    run = lwa4.run(name, duration=DURATION, dt=DT, record_interval=DT * RECORD_EVERY)
    return name, oracle, hybrid, run


def _compare(label: str, name: str, a, b) -> None:
    (ta, qa, qda, taua), (tb, qb, qdb, taub) = a, b
    np.testing.assert_array_equal(ta, tb)
    q_err = float(np.max(np.abs(qa - qb)))
    qd_err = float(np.max(np.abs(qda - qdb)))
    tau_err = rel_err(taua, taub)
    record(name, f"closed loop {label} q (rad)", q_err)
    record(name, f"closed loop {label} qd (rad/s)", qd_err)
    record(name, f"closed loop {label} tau", tau_err)
    assert q_err <= Q_TOL, f"{name} {label}: q differs by {q_err:.3e} rad"
    assert qd_err <= 100 * Q_TOL, f"{name} {label}: q̇ differs by {qd_err:.3e} rad/s"
    assert tau_err <= TAU_TOL, f"{name} {label}: τ differs by {tau_err:.3e} (relative)"


def test_oracle_vs_lwa4_run(loops):
    name, oracle, _, run = loops
    _compare("oracle vs lwa4.run", name, oracle, (run.t, run.q, run.qd, run.tau))


def test_plant_and_integrator(loops):
    """lwa4's controller on Pinocchio's plant in the numpy loop = lwa4.run."""
    name, _, hybrid, run = loops
    _compare("hybrid vs lwa4.run", name, hybrid, (run.t, run.q, run.qd, run.tau))


def test_controller_in_the_loop(loops):
    name, oracle, hybrid, _ = loops
    _compare("oracle vs hybrid", name, oracle, hybrid)


def test_the_loops_are_not_trivial(loops):
    """The arm moves, and the subtask changes the motion by far more than the tolerance
    (otherwise agreement would prove nothing about eq. 5.14)."""
    name, oracle, _, run = loops
    assert np.max(np.abs(run.q - Q0)) > 1e-2
    assert np.max(np.abs(run.tau[:, 1])) > 10.0  # gravity on joint 2
    if name != "free_motion":
        free = lwa4.run("free_motion", duration=DURATION)
        assert np.max(np.abs(free.q - run.q)) > 1e4 * Q_TOL
        assert np.max(np.abs(free.tau - run.tau)) > 1e4 * TAU_TOL * np.max(np.abs(run.tau))


# ----------------------------------------------------------------- one step alone


def _states(n_states: int, seed: int):
    rng = np.random.default_rng(seed)
    for _ in range(n_states):
        q = Q0 + rng.uniform(-0.6, 0.6, 7)
        qd = rng.uniform(-0.8, 0.8, 7)
        t = float(rng.uniform(0.0, 20.0))
        yield t, q, qd


@pytest.mark.parametrize("name", list(CASES))
def test_one_step_matches_the_oracle(name):
    """τ and every intermediate term of one step, at random states and times (all five
    segments of the reference path), against the oracle."""
    arm = oracle_arm(name)
    ctrl = lwa4_controller(name)
    worst = {}
    for t, q, qd in _states(12, seed=len(name)):
        want = arm.control(t, q, qd)
        tau, diag = ctrl.step(t, q, qd)
        np.testing.assert_array_equal(tau, diag["tau"])
        for key in ("tau", "x", "x_d", "e", "e_dot", "g", "g_dot", "e_n_dot", "theta_n_ddot", "qdd_ref"):
            scale = max(float(np.max(np.abs(want[key]))), 1e-300)
            err = float(np.max(np.abs(diag[key] - want[key]))) / scale if np.any(want[key]) else 0.0
            if not np.any(want[key]):
                np.testing.assert_array_equal(diag[key], 0.0)
            worst[key] = max(worst.get(key, 0.0), err)
        assert abs(diag["manipulability"] - want["manipulability"]) <= 1e-12
    for key, err in worst.items():
        record(name, f"one step {key}", err)
        assert err <= STEP_TOL, f"{name}: {key} relative error {err:.3e}"


def test_reference_trajectory_matches_design():
    """lwa4.ReferenceTrajectory against docs/design.md §5's table written out in numpy."""
    r = lwa4.Robot.lwa4()
    traj = lwa4.ReferenceTrajectory(r, Q0)
    p0 = r.tool_position(Q0)
    ts = np.concatenate([np.linspace(-1.0, 21.0, 2201), [0.0, 4.0, 8.0, 14.0, 17.0, 20.0]])
    x, v, a = traj.sample_many(ts)
    for i, t in enumerate(ts):
        want = reference(float(t), p0)
        for got, w in zip((x[i], v[i], a[i]), want):
            np.testing.assert_allclose(got, w, rtol=0, atol=1e-14)
    assert traj.corner_times == [0.0, 4.0, 8.0, 14.0, 17.0, 20.0]
    np.testing.assert_array_equal(traj.start_point, p0)
