"""docs/design.md §3's check values of the built-in LWA4, from Python."""

from __future__ import annotations

import numpy as np

import lwa4

Q0 = np.radians([0, -25, 0, -35, 0, 0, 0])


def test_q0_constant():
    np.testing.assert_allclose(lwa4.LWA4_Q0, Q0, rtol=0, atol=1e-15)
    assert lwa4.LWA4_TOOL == 0.0757


def test_tool_point_at_zero_is_straight_up():
    # 0.3 + 0.328 + 0.317248 + 0.0757 m above the base.
    np.testing.assert_allclose(lwa4.Robot.lwa4().tool_position(np.zeros(7)), [0.0, 0.0, 1.020948], atol=1e-12)


def test_tool_point_at_q0():
    np.testing.assert_allclose(lwa4.Robot.lwa4().tool_position(Q0), [0.478922, 0.0, 0.793743], atol=5e-7)


def test_manipulability_at_q0():
    assert abs(lwa4.Robot.lwa4().manipulability(Q0) - 0.039849) < 5e-7


def test_gravity_torques_at_q0():
    g = lwa4.Robot.lwa4().gravity(Q0)
    assert abs(abs(g[1]) - 14.2) < 0.1
    assert abs(abs(g[3]) - 6.9) < 0.1


def test_documented_masses_and_limits():
    r = lwa4.Robot.lwa4()
    assert [r.inertia(k)[0] for k in range(1, 8)] == [3.6, 2.0, 2.0, 1.2, 1.2, 1.9, 0.05]
    assert abs(r.total_mass - 11.95) < 1e-12
    np.testing.assert_array_equal(r.upper_limits, [3.1216, 2.12, 3.1216, 2.16, 3.1216, 2.07, 2.94])
    np.testing.assert_array_equal(r.lower_limits, -r.upper_limits)
    np.testing.assert_array_equal(r.velocity_limits, [0.436, 0.436, 0.419, 0.419, 0.436, 1.257, 1.257])
    np.testing.assert_array_equal(r.effort_limits, [216, 216, 81.5, 81.5, 20.7, 15, 15])
    np.testing.assert_array_equal(r.gravity_vector, [0.0, 0.0, -9.81])
