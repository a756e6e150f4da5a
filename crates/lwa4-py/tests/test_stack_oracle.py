"""A two-level task stack with orientation and the thesis's subtask underneath, against an
independent closed loop (``stack_oracle``: numpy + Pinocchio, nothing of lwa4), as
``test_oracle_loop`` does for the thesis's controller.

The stack (strict priorities, ``N_c = G``, the thesis's gains 100): level 1 the tool point
on the reference path, level 2 the tool's orientation at a fixed world orientation that is
*not* the start's (about 0.1 rad away, so the orientation error and its feedback are
exercised, not only round-off), singularity avoidance (k = 50) in the 1-D null space left
by the 6 rows. Three loops run it for 1 s at dt = 1 ms:

- **oracle**: the numpy stack on the Pinocchio plant;
- **hybrid**: ``lwa4.Controller(robot, tasks=[...], objective=...)`` on the Pinocchio
  plant (same numpy RK3);
- **lwa4**: ``lwa4.run`` of the same stack as a scenario (Rust controller, plant, RK3).

oracle vs lwa4 checks everything at once, hybrid vs lwa4 the plant and integrator, oracle
vs hybrid the controller. Measured (the table pytest prints at the end; 2026-12-21, load
~10 on 2 cores, which changes the time, ~1 min, not the numbers): q agrees to ~4e-15 rad,
q̇ to ~6e-14 rad/s, τ to ~3e-14 relative, the levels' errors to ~3e-15; one step at random
states to ~3e-14 (τ), with g ~3e-12 and θ̈_N ~2.5e-12 relative. The largest error of the
chain is the oracle's finite-difference ``g`` and ``ġ`` (``closed_loop_oracle``), which
only reaches τ through the one null-space direction, and there mostly through ``K_N ė_N``
with ``ė_N = P(g − q̇)`` small. The tolerances — q 1e-11 rad, q̇ 1e-10 rad/s, τ 1e-11
relative to max |τ|, one step 1e-10 relative — leave a factor ~40 over the measured
figures for that finite-difference noise (it grows with |q̇| and with the objective's
curvature, so other states can show more of it), and stay ten times tighter than
test_oracle_loop's for the thesis's controller, whose whole 4-D null space carries it.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import lwa4
from closed_loop_oracle import Q0, simulate
from pin_models import record, rel_err
from stack_oracle import StackArm, orientation_error, quat

DURATION = 1.0
DT = 1e-3
RECORD_EVERY = 10  # lwa4-sim's default record interval, 10 ms
Q_TOL = 1e-11  # rad
QD_TOL = 1e-10  # rad/s
TAU_TOL = 1e-11  # relative to max |τ|
STEP_TOL = 1e-10  # relative, one controller step
K = 50.0  # singularity avoidance, the thesis's gain (§6.3.3)


def target_rpy() -> tuple[float, float, float]:
    """A world orientation ~0.1 rad from the tool's at q0 (roll-pitch-yaw, rad)."""
    arm = StackArm()
    pin.framesForwardKinematics(arm.model, arm.data, Q0)
    r, p, y = pin.rpy.matrixToRpy(arm.data.oMf[arm.fid].rotation)
    return float(r + 0.06), float(p - 0.05), float(y + 0.07)


RPY = target_rpy()
TASKS = [lwa4.tasks.Position(), lwa4.tasks.Orientation(reference=list(RPY))]


def oracle_arm() -> StackArm:
    return StackArm(k=K, rpy_d=RPY)


def lwa4_controller() -> lwa4.Controller:
    return lwa4.Controller(lwa4.Robot.lwa4(), tasks=TASKS, objective=lwa4.objectives.Singularity(K))


def scenario() -> dict:
    return {
        "name": "stack_oracle",
        "controller": {"tasks": TASKS, "objective": {"type": "singularity", "k": K}},
        "sim": {"duration": DURATION, "dt": DT},
    }


@pytest.fixture(scope="module")
def loops():
    arm = oracle_arm()
    oracle = simulate(lambda t, q, qd: arm.stack(t, q, qd)["tau"], arm.plant, Q0, DURATION, DT, RECORD_EVERY)
    ctrl = lwa4_controller()
    hybrid = simulate(lambda t, q, qd: ctrl.torque(t, q, qd), arm.plant, Q0, DURATION, DT, RECORD_EVERY)
    return arm, oracle, hybrid, lwa4.run(scenario())


def test_the_start_has_an_orientation_error():
    arm = oracle_arm()
    e = orientation_error(arm.q_d, quat(arm.frame(Q0, np.zeros(7))[0]))
    assert 0.05 < np.linalg.norm(e) < 0.2, e


def test_one_step_matches_the_oracle():
    arm = oracle_arm()
    ctrl = lwa4_controller()
    rng = np.random.default_rng(11)
    worst = {"tau": 0.0, "e": 0.0, "g": 0.0, "theta_n_ddot": 0.0}
    for _ in range(8):
        q = Q0 + 0.3 * rng.standard_normal(7)
        qd = 0.5 * rng.standard_normal(7)
        t = float(rng.uniform(0.0, 20.0))
        want = arm.stack(t, q, qd)
        tau, diag = ctrl.step(t, q, qd)
        lv = diag["levels"]
        assert [x["rank"] for x in lv] == [3, 3] and diag["null_dim"] == 1
        worst["tau"] = max(worst["tau"], rel_err(tau, want["tau"]))
        worst["e"] = max(worst["e"], rel_err(lv[0]["e"], want["e1"]), rel_err(lv[1]["e"], want["e2"]))
        worst["g"] = max(worst["g"], rel_err(diag["g"], want["g"]))
        worst["theta_n_ddot"] = max(worst["theta_n_ddot"], rel_err(diag["theta_n_ddot"], want["theta_n_ddot"]))
        # Both levels are feasible: each achieves its commanded acceleration (the oracle's).
        assert rel_err(lv[0]["commanded"], want["a1"]) < STEP_TOL
        assert rel_err(lv[1]["commanded"], want["a2"]) < STEP_TOL
        assert rel_err(lv[0]["achieved"], want["a1"]) < STEP_TOL
        assert rel_err(lv[1]["achieved"], want["a2"]) < STEP_TOL
    for what, err in worst.items():
        record("lwa4 stack", f"one step {what}", err)
        assert err < STEP_TOL, (what, err)


def test_the_closed_loop_matches_the_oracle(loops):
    arm, (t_o, q_o, qd_o, tau_o), (t_h, q_h, qd_h, _), run = loops
    assert np.allclose(t_o, run.t) and np.allclose(t_h, run.t)
    for what, got, want, tol in (
        ("oracle vs lwa4 q", run.q, q_o, Q_TOL),
        ("hybrid vs lwa4 q", run.q, q_h, Q_TOL),
        ("oracle vs hybrid q", q_h, q_o, Q_TOL),
        ("oracle vs lwa4 qd", run.qd, qd_o, QD_TOL),
    ):
        err = record("lwa4 stack", what, float(np.max(np.abs(got - want))))
        assert err < tol, f"{what}: {err:e}"
    scale = float(np.max(np.abs(tau_o)))
    err = record("lwa4 stack", "oracle vs lwa4 τ (rel)", float(np.max(np.abs(run.tau - tau_o))) / scale)
    assert err < TAU_TOL, err
    # The levels' errors as the oracle sees them along its own trajectory.
    e1 = np.array([arm.stack(t, q, qd)["e1"] for t, q, qd in zip(t_o, q_o, qd_o)])
    e2 = np.array([orientation_error(arm.q_d, quat(arm.frame(q, qd)[0])) for q, qd in zip(q_o, qd_o)])
    err = record("lwa4 stack", "level errors (abs)", max(float(np.max(np.abs(run.levels[0]["e"] - e1))),
                                                       float(np.max(np.abs(run.levels[1]["e"] - e2)))))
    assert err < Q_TOL, err
    # The loop does something (the test can fail): the tool point follows the path (e_1
    # stays at the thesis's sub-mm level while the tool moves), the orientation error
    # decays (level 2's slow pole, 1/s, leaves about e^{-1} of it after 1 s) and the
    # null space moves.
    assert np.max(np.linalg.norm(e1, axis=1)) < 1e-3
    n2 = np.linalg.norm(e2, axis=1)
    assert n2[-1] < 0.5 * n2[0] and np.all(np.diff(n2) <= 1e-12)
    assert np.linalg.norm(q_o[-1] - q_o[0]) > 1e-2
