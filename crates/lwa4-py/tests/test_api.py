"""The Python API around the maths: constructors, properties, setters, copies, docs."""

from __future__ import annotations

import copy
import doctest

import numpy as np
import pytest

import lwa4
from pin_models import LWA4_URDF, repo_file

Q0 = np.array(lwa4.LWA4_Q0)


def test_docstring_examples_run():
    """The ``>>>`` examples in the module and class docstrings are correct."""
    for obj in (lwa4, lwa4.Robot, lwa4.Controller, lwa4.Sphere, lwa4.Scenario, lwa4.objectives, lwa4.tasks, lwa4.run, lwa4.Sweep, lwa4.sweep):
        finder = doctest.DocTestFinder(recurse=False)
        runner = doctest.DocTestRunner()
        tests = finder.find(obj, obj.__name__, globs={"lwa4": lwa4})
        assert sum(len(t.examples) for t in tests) > 0
        for t in tests:
            runner.run(t)
        assert runner.failures == 0


PUBLIC_CLASSES = [
    lwa4.Robot,
    lwa4.Controller,
    lwa4.Trajectory,
    lwa4.ReferenceTrajectory,
    lwa4.PathTrajectory,
    lwa4.PathSegment,
    lwa4.ConstantTarget,
    lwa4.SampledTrajectory,
    lwa4.Sphere,
    lwa4.Scenario,
    lwa4.Run,
    lwa4.Sweep,
    lwa4.objectives.Objective,
    lwa4.objectives.JointMotion,
    lwa4.objectives.Singularity,
    lwa4.objectives.ImpactForce,
    lwa4.objectives.Obstacles,
    lwa4.objectives.JointLimits,
    lwa4.objectives.PotentialEnergy,
    lwa4.objectives.Sum,
    lwa4.tasks.Task,
    lwa4.tasks.Position,
    lwa4.tasks.Orientation,
    lwa4.tasks.Pose,
    lwa4.tasks.Posture,
    lwa4.tasks.Level,
]


@pytest.mark.parametrize("cls", PUBLIC_CLASSES, ids=lambda c: c.__name__)
def test_every_public_method_is_documented(cls):
    assert cls.__doc__
    for name in dir(cls):
        if not name.startswith("_") and name != "OVERRIDES":
            assert getattr(cls, name).__doc__, f"{cls.__name__}.{name}"


def test_every_public_function_is_documented():
    for fn in (lwa4.run, lwa4.run_many, lwa4.scenario, lwa4.scenarios, lwa4.sweep, lwa4.sweep_batch):
        assert fn.__doc__, fn.__name__
    assert lwa4.objectives.Singularity.__module__ == "lwa4.objectives"
    assert lwa4.Controller.__module__ == "lwa4"


def test_properties():
    r = lwa4.Robot.lwa4()
    assert (r.dof, r.name, r.base_name, r.tool_name) == (7, "lwa4", "base", "tool")
    assert r.link_names == ["base"] + [f"link_{k}" for k in range(1, 8)]
    assert r.joint_names == [f"joint_{k}" for k in range(1, 8)]
    assert r.joint_types == ["revolute"] * 7
    assert r.link_index("link_3") == 3 and r.link_index("base") == 0
    np.testing.assert_array_equal(r.tool_offset, [0.0, 0.0, 0.0757])
    assert repr(r) == 'Robot(name="lwa4", dof=7, base="base", tool="tool")'


def test_link_poses_layout():
    r = lwa4.Robot.lwa4()
    poses = r.link_poses(Q0)
    assert poses.shape == (8, 4, 4)
    np.testing.assert_array_equal(poses[0], np.eye(4))
    np.testing.assert_array_equal(poses[:, 3], np.tile([0.0, 0.0, 0.0, 1.0], (8, 1)))
    for p in poses:
        np.testing.assert_allclose(p[:3, :3] @ p[:3, :3].T, np.eye(3), atol=1e-14)
    # The tool point is 0.0757 m along z of DH frame 7.
    np.testing.assert_allclose(poses[7, :3, 3] + 0.0757 * poses[7, :3, 2], r.tool_position(Q0), atol=1e-15)


def test_setters_take_effect_and_copies_are_independent():
    r = lwa4.Robot.lwa4()
    c = copy.copy(r)
    d = copy.deepcopy(r)
    c.gravity_vector = [0.0, 0.0, 0.0]
    np.testing.assert_array_equal(c.gravity(Q0), np.zeros(7))
    assert np.any(r.gravity(Q0) != 0.0) and np.array_equal(d.gravity(Q0), r.gravity(Q0))
    c.tool_offset = [0.0, 0.0, 0.0]
    np.testing.assert_allclose(c.tool_position(np.zeros(7)), [0.0, 0.0, 0.945248], atol=1e-15)
    c.set_limits("joint_2", lower=-1.0, upper=1.5, velocity=2.0, effort=np.inf)
    assert (c.lower_limits[1], c.upper_limits[1], c.velocity_limits[1], c.effort_limits[1]) == (-1.0, 1.5, 2.0, np.inf)
    assert r.upper_limits[1] == 2.12


def test_set_inertia_round_trips_and_changes_the_dynamics():
    r = lwa4.Robot.lwa4()
    inertia = np.array([[0.02, 0.001, 0.0], [0.001, 0.03, 0.0], [0.0, 0.0, 0.025]])  # a physical body
    before = r.mass_matrix(Q0)
    r.set_inertia(3, 2.5, [0.01, -0.02, 0.1], inertia)
    mass, com, got = r.inertia("link_3")
    assert mass == 2.5
    np.testing.assert_allclose(com, [0.01, -0.02, 0.1], atol=1e-15)
    np.testing.assert_allclose(got, inertia, atol=1e-15)
    assert not np.allclose(r.mass_matrix(Q0), before)


def test_scaled_masses():
    r = lwa4.Robot.lwa4()
    h = r.with_scaled_masses(2.0)
    assert h.total_mass == pytest.approx(2 * r.total_mass, rel=1e-15)
    np.testing.assert_allclose(h.mass_matrix(Q0), 2 * r.mass_matrix(Q0), rtol=1e-14)


def test_urdf_round_trip_gives_the_same_numbers(tmp_path):
    r = lwa4.Robot.lwa4()
    path = tmp_path / "lwa4.urdf"
    path.write_text(r.to_urdf())
    for other in (lwa4.Robot.from_urdf(path), lwa4.Robot.from_urdf(str(path)), lwa4.Robot.from_urdf_string(r.to_urdf())):
        rng = np.random.default_rng(5)
        for _ in range(10):
            q, qd, qdd = rng.uniform(-3, 3, (3, 7))
            np.testing.assert_allclose(other.tool_position(q), r.tool_position(q), atol=1e-12)
            np.testing.assert_allclose(other.jacobian(q), r.jacobian(q), atol=1e-12)
            np.testing.assert_allclose(other.rnea(q, qd, qdd), r.rnea(q, qd, qdd), atol=1e-12)
            np.testing.assert_allclose(other.mass_matrix(q), r.mass_matrix(q), atol=1e-12)
        np.testing.assert_array_equal(other.upper_limits, r.upper_limits)


def test_committed_urdf_is_the_built_in_arm():
    r = lwa4.Robot.lwa4()
    u = lwa4.Robot.from_urdf(repo_file(LWA4_URDF))
    q = np.random.default_rng(9).uniform(-3, 3, (20, 7))
    np.testing.assert_allclose(u.tool_position_batch(q), r.tool_position_batch(q), atol=1e-12)
    np.testing.assert_allclose(u.mass_matrix_batch(q), r.mass_matrix_batch(q), atol=1e-12)


def test_urdf_options_base_tip_and_tool_offset():
    r = lwa4.Robot.lwa4()
    xml = r.to_urdf()
    sub = lwa4.Robot.from_urdf_string(xml, base="link_2", tip="link_5")
    assert sub.dof == 3 and sub.joint_names == ["joint_3", "joint_4", "joint_5"]
    off = lwa4.Robot.from_urdf_string(xml, tool_offset=(0.0, 0.0, 0.1))
    np.testing.assert_allclose(off.tool_position(np.zeros(7)), [0.0, 0.0, 1.120948], atol=1e-12)


def test_from_dh_with_prismatic_and_theta():
    # A revolute then a prismatic joint along the rotated z: the tool moves by q2 along z.
    r = lwa4.Robot.from_dh([[0.1, 0.2, 0.0, 0.0], [0.0, 0.0, 0.0, np.pi / 2]], joint_types=["revolute", "prismatic"])
    assert r.joint_types == ["revolute", "prismatic"]
    np.testing.assert_allclose(r.tool_position([0.0, 0.25]), [0.2, 0.0, 0.35], atol=1e-15)
    np.testing.assert_allclose(r.jacobian([0.0, 0.25])[:3, 1], [0.0, 0.0, 1.0], atol=1e-15)


def test_point_jacobian_of_the_tool_is_the_tool_jacobian():
    r = lwa4.Robot.lwa4()
    np.testing.assert_allclose(r.point_jacobian(Q0, 7, [0, 0, 0.0757]), r.jacobian(Q0), atol=1e-15)
    np.testing.assert_allclose(
        r.point_jacobian_dot(Q0, np.ones(7), "link_7", [0, 0, 0.0757]), r.jacobian_dot(Q0, np.ones(7)), atol=1e-14
    )
