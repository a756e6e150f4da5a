"""MuJoCo as a second, independent plant (``lwa4.mujoco``, issue 13).

MuJoCo shares no code with lwa4: its URDF importer reads ``Robot.to_urdf()``, it
diagonalises every inertia tensor, computes M by its CRB and the bias by its RNE, factorises
M sparsely and integrates with its own RK4. Three checks:

- **the model**: MuJoCo's bodies carry exactly our masses, centres of mass and inertia
  tensors (rebuilt from its principal axes), and nothing else acts (no damping, armature,
  friction loss, limits, constraints);
- **one instant**: MuJoCo's q̈ at random (q, q̇, τ) against ``Robot.forward_dynamics``;
- **the closed loop**: ``lwa4.Controller`` on MuJoCo (RK4, 1 ms, τ held over each step)
  against ``lwa4.run`` of the same scenario with ``integrator="rk4"``,
  ``control_period=0.001`` (Rust controller, Rust ABA plant, Rust RK4, the same hold) over
  5 s of the thesis's reference path.

The measured agreement is printed in the oracle table at the end of the pytest run and
quoted in docs/plants.md.
"""

from __future__ import annotations

import doctest
import importlib
import sys

import mujoco  # installed by scripts/test.sh (requirements-test.txt)
import numpy as np
import pytest

import lwa4
import lwa4.mujoco
from pin_models import record, rel_err, samples

Q0 = np.array(lwa4.LWA4_Q0)
DT = 1e-3
DURATION = 5.0
ROBOTS = {
    "lwa4": lwa4.Robot.lwa4,
    # A second arm through the same path: masses and inertias scaled, gravity tilted.
    "lwa4 x1.7, tilted g": lambda: _tilted(lwa4.Robot.lwa4().with_scaled_masses(1.7)),
}
# Scenario name → the controller's objective (the scenario's, as lwa4.Scenario.builtin has it).
SCENARIOS = {
    "free_motion": None,
    "joint_motion_min": lambda: lwa4.objectives.JointMotion(50),
    "impact_max": lambda: lwa4.objectives.ImpactForce(30, [1, 0, 0], maximize=True),
}
Q_TOL = 1e-11  # rad, closed loop over 5 s (measured ≤ 7.8e-13, free_motion)
QD_TOL = 1e-10  # rad/s (measured ≤ 4.4e-13)
QDD_TOL = 1e-12  # relative, one instant (measured ≤ 8.7e-14)


def _tilted(r: lwa4.Robot) -> lwa4.Robot:
    r.gravity_vector = [1.2, -0.7, -9.7]
    return r


def _quat_to_mat(w: float, x: float, y: float, z: float) -> np.ndarray:
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


@pytest.mark.parametrize("name", ROBOTS)
def test_model_has_our_inertias_and_nothing_else(name):
    robot = ROBOTS[name]()
    m = lwa4.mujoco.load(robot)
    assert m.nv == robot.dof and m.nu == 0
    assert m.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4 and m.opt.timestep == DT
    np.testing.assert_array_equal(m.opt.gravity, robot.gravity_vector)
    for field in ("dof_damping", "dof_armature", "dof_frictionloss", "jnt_stiffness"):
        assert not np.any(getattr(m, field)), field
    assert not np.any(m.jnt_limited)
    assert m.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_CONSTRAINT
    for link in robot.link_names[1 : robot.dof + 1]:
        mass, com, inertia = robot.inertia(link)
        b = m.body(link)
        r = _quat_to_mat(*b.iquat)
        got = r @ np.diag(b.inertia) @ r.T
        assert abs(b.mass[0] - mass) <= 1e-15 * mass, link
        np.testing.assert_allclose(b.ipos, com, rtol=0, atol=1e-15)
        err = record(f"mujoco {name}", "inertia tensor", rel_err(got, inertia))
        assert err < 1e-13, f"{link}: {got} vs {inertia}"


@pytest.mark.parametrize("name", ROBOTS)
def test_accelerations_match_forward_dynamics(name):
    robot = ROBOTS[name]()
    m = lwa4.mujoco.load(robot)
    d = mujoco.MjData(m)
    qa, da = lwa4.mujoco.joint_addresses(m, robot)
    rng = np.random.default_rng(13)
    for q, qd, _ in samples(robot.dof, count=50, seed=13):
        tau = rng.uniform(-20, 20, robot.dof)
        d.qpos[qa], d.qvel[da] = q, qd
        d.qfrc_applied[:] = 0
        d.qfrc_applied[da] = tau
        mujoco.mj_forward(m, d)
        want = robot.forward_dynamics(q, qd, tau)
        err = record(f"mujoco {name}", "qdd, one instant", rel_err(d.qacc[da], want))
        assert err < QDD_TOL


def _controller(robot: lwa4.Robot, scenario: str) -> lwa4.Controller:
    objective = SCENARIOS[scenario]
    return lwa4.Controller(
        robot, lwa4.ReferenceTrajectory(robot, Q0), kp=100, kv=100, kn=100, objective=objective and objective()
    )


@pytest.mark.parametrize("scenario", SCENARIOS)
def test_closed_loop_matches_lwa4_run(scenario):
    robot = lwa4.Robot.lwa4()
    model = lwa4.mujoco.load(robot)
    mj = lwa4.mujoco.simulate(model, robot, _controller(robot, scenario), Q0, DURATION)
    run = lwa4.run(
        scenario, duration=DURATION, dt=DT, record_interval=DT, integrator="rk4", control_period=DT
    )
    np.testing.assert_array_equal(mj["t"], run.t)
    q_err = record(f"mujoco {scenario}", "closed loop 5 s, q (rad)", float(np.max(np.abs(mj["q"] - run.q))))
    qd_err = record(f"mujoco {scenario}", "closed loop 5 s, qd (rad/s)", float(np.max(np.abs(mj["qd"] - run.qd))))
    tau_err = record(f"mujoco {scenario}", "closed loop 5 s, tau", rel_err(mj["tau"][:-1], run.tau[:-1]))
    assert q_err < Q_TOL and qd_err < QD_TOL and tau_err < 1e-11, (q_err, qd_err, tau_err)
    # A real test: the path moves the arm (a plant that did nothing would not agree).
    assert float(np.max(np.abs(run.q - Q0))) > 0.05


def test_closed_loop_tells_a_wrong_plant():
    """The comparison can fail: a plant 1 % heavier than the controller's model drifts far
    beyond the tolerance."""
    robot = lwa4.Robot.lwa4()
    model = lwa4.mujoco.load(robot.with_scaled_masses(1.01))
    mj = lwa4.mujoco.simulate(model, robot, _controller(robot, "joint_motion_min"), Q0, 1.0)
    run = lwa4.run("joint_motion_min", duration=1.0, dt=DT, record_interval=DT, integrator="rk4", control_period=DT)
    assert float(np.max(np.abs(mj["q"] - run.q))) > 1e3 * Q_TOL


def test_docstring_example_runs():
    runner = doctest.DocTestRunner()
    tests = doctest.DocTestFinder().find(lwa4.mujoco, "lwa4.mujoco", globs={"lwa4": lwa4})
    assert sum(len(t.examples) for t in tests) > 0
    for t in tests:
        runner.run(t)
    assert runner.failures == 0


def test_bad_arguments_are_value_errors():
    robot = lwa4.Robot.lwa4()
    for kw in ({"timestep": 0.0}, {"timestep": float("nan")}, {"integrator": "rk3"}):
        with pytest.raises(ValueError):
            lwa4.mujoco.load(robot, **kw)
    model = lwa4.mujoco.load(robot)
    ctrl = _controller(robot, "free_motion")
    with pytest.raises(ValueError, match="whole number of steps"):
        lwa4.mujoco.simulate(model, robot, ctrl, Q0, 0.0005)
    with pytest.raises(ValueError, match="need 7 values"):
        lwa4.mujoco.simulate(model, robot, ctrl, Q0[:6], 0.01)


def test_missing_mujoco_is_a_clear_import_error(monkeypatch):
    monkeypatch.setitem(sys.modules, "mujoco", None)  # `import mujoco` now raises ImportError
    monkeypatch.delitem(sys.modules, "lwa4.mujoco")
    with pytest.raises(ImportError, match="pip install mujoco"):
        importlib.import_module("lwa4.mujoco")
