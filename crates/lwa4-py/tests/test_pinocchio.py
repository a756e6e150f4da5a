"""lwa4 against Pinocchio at 64 random (q, q̇, q̈) per model, to 1e-10 relative.

Models (see ``pin_models``): ``lwa4-dh`` (Robot.lwa4() vs a Pinocchio model built from
the DH table and docs/design.md §3's solids, sharing nothing with lwa4's code), ``lwa4-urdf``
(models/lwa4.urdf in both) and ``lwa4d-urdf`` (models/lwa4d/lwa4d.urdf in both).

Frames: lwa4's Jacobians are world-aligned with linear rows first, which is Pinocchio's
``LOCAL_WORLD_ALIGNED`` frame Jacobian ``[v; ω]`` of the tool frame.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import lwa4
from pin_models import Case, full_crba, make_case, record, rel_err, samples

TOL = 1e-10
LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
CASES = ["lwa4-dh", "lwa4-urdf", "lwa4d-urdf"]


@pytest.fixture(scope="module", params=CASES)
def case(request) -> Case:
    return make_case(request.param)


def check(case: Case, quantity: str, got, want) -> None:
    err = record(case.name, quantity, rel_err(got, want))
    assert err <= TOL, f"{case.name}: {quantity} relative error {err:.3e} > {TOL:.0e}"


def test_same_size_and_joints(case: Case):
    assert case.robot.dof == case.model.nq == case.model.nv
    if case.name != "lwa4-dh":
        assert case.robot.joint_names == list(case.model.names)[1:]


def test_tool_position(case: Case):
    data = case.model.createData()
    fid = case.frame_id(case.tool_frame)
    for q, _, _ in samples(case.robot.dof):
        pin.framesForwardKinematics(case.model, data, q)
        check(case, "tool position", case.robot.tool_position(q), data.oMf[fid].translation)


def test_link_poses(case: Case):
    data = case.model.createData()
    fids = [case.frame_id(name) for name in case.link_frames]
    for q, _, _ in samples(case.robot.dof):
        pin.framesForwardKinematics(case.model, data, q)
        want = np.stack([data.oMf[f].homogeneous for f in fids])
        check(case, "link poses", case.robot.link_poses(q), want)


def test_jacobian(case: Case):
    data = case.model.createData()
    fid = case.frame_id(case.tool_frame)
    for q, _, _ in samples(case.robot.dof):
        want = pin.computeFrameJacobian(case.model, data, q, fid, LWA)
        check(case, "J", case.robot.jacobian(q), want)


def test_jacobian_dot(case: Case):
    """J̇ against Pinocchio's LOCAL_WORLD_ALIGNED frame Jacobian time variation.

    What Pinocchio's dJ means in LOCAL_WORLD_ALIGNED: it is the plain time derivative of the
    LOCAL_WORLD_ALIGNED frame Jacobian (checked below against central differences of
    Pinocchio's own J along q̇), so ``J q̈ + dJ q̇`` is the frame's *classical* acceleration
    (``getFrameClassicalAcceleration``: the second derivative of the frame origin, plus the
    angular acceleration), not ``getFrameAcceleration`` (the spatial acceleration, whose
    linear part lacks ``ω × v``). lwa4's J̇ is the time derivative of the same world-aligned
    point Jacobian, so the two matrices must be equal; the tests compare (1) the matrices,
    (2) ``J q̈ + J̇ q̇`` with Pinocchio's classical acceleration, and (3) Pinocchio's dJ with
    its own finite differences (to pin down the meaning, at a looser tolerance).
    """
    model = case.model
    data = model.createData()
    fid = case.frame_id(case.tool_frame)
    for i, (q, qd, qdd) in enumerate(samples(case.robot.dof)):
        pin.computeJointJacobiansTimeVariation(model, data, q, qd)
        pin.updateFramePlacements(model, data)
        dj = pin.getFrameJacobianTimeVariation(model, data, fid, LWA).copy()
        jd = case.robot.jacobian_dot(q, qd)
        check(case, "Jdot", jd, dj)

        pin.forwardKinematics(model, data, q, qd, qdd)
        pin.updateFramePlacements(model, data)
        classical = pin.getFrameClassicalAcceleration(model, data, fid, LWA).vector
        check(case, "J qdd + Jdot qd", case.robot.jacobian(q) @ qdd + jd @ qd, classical)

        pin.forwardKinematics(model, data, q, qd, np.zeros_like(q))
        pin.updateFramePlacements(model, data)
        classical0 = pin.getFrameClassicalAcceleration(model, data, fid, LWA).vector
        check(case, "jdot_qd", case.robot.jdot_qd(q, qd), classical0)

        if i < 8:
            h = 1e-6
            jp = pin.computeFrameJacobian(model, data, q + h * qd, fid, LWA)
            jm = pin.computeFrameJacobian(model, data, q - h * qd, fid, LWA)
            err = record(case.name, "fd pinocchio dJ = d/dt J_LWA", rel_err(dj, (jp - jm) / (2 * h)))
            assert err < 1e-7


def test_point_jacobian(case: Case):
    """The Jacobian of a point fixed on link k (given in lwa4's link frame k) against a
    Pinocchio frame placed at that point."""
    model = pin.Model(case.model)
    rng = np.random.default_rng(7)
    n = case.robot.dof
    points = {}
    for k in range(1, n + 1):
        point = rng.uniform(-0.2, 0.2, 3)
        base = model.frames[case.frame_id(case.link_frames[k])]
        placement = base.placement * pin.SE3(np.eye(3), point)
        fid = model.addFrame(pin.Frame(f"point_{k}", base.parentJoint, placement, pin.FrameType.OP_FRAME))
        points[k] = (point, fid)
    data = model.createData()
    for q, qd, _ in samples(n, count=16):
        for k, (point, fid) in points.items():
            want = pin.computeFrameJacobian(model, data, q, fid, LWA)
            check(case, "point J", case.robot.point_jacobian(q, k, point), want)
            pin.computeJointJacobiansTimeVariation(model, data, q, qd)
            pin.updateFramePlacements(model, data)
            dj = pin.getFrameJacobianTimeVariation(model, data, fid, LWA)
            check(case, "point Jdot", case.robot.point_jacobian_dot(q, qd, case.robot.link_names[k], point), dj)
    assert np.array_equal(case.robot.point_jacobian(q, 0, [0.1, 0.2, 0.3]), np.zeros((6, n)))


def test_rnea(case: Case):
    data = case.model.createData()
    for q, qd, qdd in samples(case.robot.dof):
        check(case, "RNEA", case.robot.rnea(q, qd, qdd), pin.rnea(case.model, data, q, qd, qdd))


def test_mass_matrix(case: Case):
    data = case.model.createData()
    for q, _, _ in samples(case.robot.dof):
        check(case, "M", case.robot.mass_matrix(q), full_crba(case.model, data, q))


def test_gravity(case: Case):
    data = case.model.createData()
    for q, _, _ in samples(case.robot.dof):
        check(case, "G", case.robot.gravity(q), pin.computeGeneralizedGravity(case.model, data, q))


def test_bias_and_coriolis(case: Case):
    data = case.model.createData()
    for q, qd, _ in samples(case.robot.dof):
        nle = pin.nonLinearEffects(case.model, data, q, qd).copy()
        check(case, "bias (nle)", case.robot.bias(q, qd), nle)
        c = pin.computeCoriolisMatrix(case.model, data, q, qd) @ qd
        check(case, "C qd", case.robot.coriolis(q, qd), c)


def test_forward_dynamics(case: Case):
    data = case.model.createData()
    for q, qd, qdd in samples(case.robot.dof):
        tau = pin.rnea(case.model, data, q, qd, qdd).copy()
        want = pin.aba(case.model, data, q, qd, tau)
        check(case, "forward dynamics (aba)", case.robot.forward_dynamics(q, qd, tau), want)


def test_energies(case: Case):
    data = case.model.createData()
    for q, qd, _ in samples(case.robot.dof):
        check(case, "kinetic energy", case.robot.kinetic_energy(q, qd), pin.computeKineticEnergy(case.model, data, q, qd))
        # Both zero at the base height: P = −Σ m gᵀ c.
        check(case, "potential energy", case.robot.potential_energy(q), pin.computePotentialEnergy(case.model, data, q))


def test_dh_model_shares_the_documented_numbers():
    """The hand-built oracle itself: docs/design.md §3 check values and total mass."""
    model = make_case("lwa4-dh").model
    data = model.createData()
    tool = model.getFrameId("tool")
    pin.framesForwardKinematics(model, data, np.zeros(7))
    np.testing.assert_allclose(data.oMf[tool].translation, [0.0, 0.0, 1.020948], atol=1e-12)
    pin.framesForwardKinematics(model, data, np.array(lwa4.LWA4_Q0))
    np.testing.assert_allclose(data.oMf[tool].translation, [0.478922, 0.0, 0.793743], atol=1e-6)
    assert abs(sum(i.mass for i in model.inertias) - 11.95) < 1e-12


def test_the_comparison_can_fail(case: Case):
    """A model off by one part in 10⁸ in mass is caught: the tolerance is not vacuous."""
    heavier = case.robot.with_scaled_masses(1.0 + 1e-8)
    data = case.model.createData()
    q, qd, qdd = samples(case.robot.dof, count=1)[0]
    assert rel_err(heavier.mass_matrix(q), full_crba(case.model, data, q)) > TOL
    assert rel_err(heavier.rnea(q, qd, qdd), pin.rnea(case.model, data, q, qd, qdd)) > TOL
