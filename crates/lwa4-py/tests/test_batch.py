"""Batch calls equal per-call results bit for bit, with the documented shapes."""

from __future__ import annotations

import numpy as np
import pytest

import lwa4
from pin_models import LWA4D_URDF, repo_file

N = 257  # not a multiple of the rayon task size, so the last task is partial


def robots():
    yield "lwa4", lwa4.Robot.lwa4()
    yield "lwa4d", lwa4.Robot.from_urdf(repo_file(LWA4D_URDF))
    yield "two_link", lwa4.Robot.from_dh([[0.0, 0.4, np.pi / 2], [0.0, 0.3, 0.0]])


@pytest.fixture(scope="module", params=[name for name, _ in robots()])
def robot(request) -> lwa4.Robot:
    robot = dict(robots())[request.param]
    if request.param == "two_link":
        for k in (1, 2):
            robot.set_inertia(k, 1.0, [-0.1, 0.0, 0.0], np.diag([0.01, 0.02, 0.02]))
    return robot


@pytest.fixture(scope="module")
def data(robot):
    rng = np.random.default_rng(11)
    n = robot.dof
    return rng.uniform(-3, 3, (N, n)), rng.uniform(-2, 2, (N, n)), rng.uniform(-5, 5, (N, n))


CASES = [
    # (batch method, per-call method, number of (N, n) inputs, per-row output shape)
    ("tool_position_batch", "tool_position", 1, lambda n: (3,)),
    ("link_poses_batch", "link_poses", 1, lambda n: (n + 1, 4, 4)),
    ("jacobian_batch", "jacobian", 1, lambda n: (6, n)),
    ("jacobian_dot_batch", "jacobian_dot", 2, lambda n: (6, n)),
    ("jdot_qd_batch", "jdot_qd", 2, lambda n: (6,)),
    ("rnea_batch", "rnea", 3, lambda n: (n,)),
    ("bias_batch", "bias", 2, lambda n: (n,)),
    ("gravity_batch", "gravity", 1, lambda n: (n,)),
    ("mass_matrix_batch", "mass_matrix", 1, lambda n: (n, n)),
    ("forward_dynamics_batch", "forward_dynamics", 3, lambda n: (n,)),
    ("kinetic_energy_batch", "kinetic_energy", 2, lambda n: ()),
    ("manipulability_batch", "manipulability", 1, lambda n: ()),
    ("manipulability_gradient_batch", "manipulability_gradient", 1, lambda n: (n,)),
    ("det_jjt_gradient_batch", "det_jjt_gradient", 1, lambda n: (n,)),
]


@pytest.mark.parametrize("batch, single, n_inputs, shape", CASES, ids=[c[0] for c in CASES])
def test_batch_equals_per_call(robot, data, batch, single, n_inputs, shape):
    if robot.dof == 2 and "manipulability_gradient" in single:
        pytest.skip("a 2-joint arm has a rank-2 position Jacobian: w = 0 everywhere")
    args = data[:n_inputs]
    out = getattr(robot, batch)(*args)
    assert out.dtype == np.float64 and out.flags.c_contiguous
    assert out.shape == (N, *shape(robot.dof))
    for i in range(N):
        want = getattr(robot, single)(*(a[i] for a in args))
        np.testing.assert_array_equal(out[i], want, err_msg=f"{batch} row {i}")


def test_empty_batch(robot):
    n = robot.dof
    assert robot.rnea_batch(np.zeros((0, n)), np.zeros((0, n)), np.zeros((0, n))).shape == (0, n)
    assert robot.mass_matrix_batch(np.zeros((0, n))).shape == (0, n, n)
    assert robot.manipulability_batch(np.zeros((0, n))).shape == (0,)


def test_batch_inputs_are_not_modified(robot, data):
    q, qd, qdd = (a.copy() for a in data)
    robot.rnea_batch(q, qd, qdd)
    for a, b in zip((q, qd, qdd), data):
        np.testing.assert_array_equal(a, b)


def test_batch_results_are_independent_arrays(robot, data):
    q = data[0]
    a = robot.gravity_batch(q)
    b = robot.gravity_batch(q)
    a[:] = 0.0
    assert np.any(b != 0.0)
