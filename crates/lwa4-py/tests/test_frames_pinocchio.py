"""Frame Jacobians (linear and angular rows) and classical ``J̇ q̇`` of points on every link
of the Franka Emika Panda (``models/panda/panda.urdf``, chain ``panda_link0`` →
``panda_link8``) against Pinocchio: the rows every task of the task stack is built from
(``lwa4_kin::frame``; the Rust tests check that the stack's rows are these).

Pinocchio loads the whole URDF (the two finger joints too); they are locked at 0 with
``buildReducedModel``, leaving the 7 arm joints in lwa4's order. For each link k a frame is
added at a point of link k's frame; Pinocchio's ``LOCAL_WORLD_ALIGNED`` frame Jacobian, its
time variation and the *classical* frame acceleration at q̈ = 0 (not the spatial one,
stack-of-tasks/pinocchio#1205) are the oracles.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

import lwa4
from pin_models import ROOT, record, rel_err, repo_file, samples

PANDA = ROOT / "models" / "panda" / "panda.urdf"
LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
TOL = 1e-10


def panda_models():
    path = repo_file(PANDA)
    robot = lwa4.Robot.from_urdf(path, base="panda_link0", tip="panda_link8")
    full = pin.buildModelFromUrdf(str(path))
    lock = [full.getJointId(n) for n in ("panda_finger_joint1", "panda_finger_joint2") if full.existJointName(n)]
    model = pin.buildReducedModel(full, lock, pin.neutral(full)) if lock else full
    assert model.nq == robot.dof == 7
    names = [model.names[i] for i in range(1, model.njoints)]
    assert names == robot.joint_names, (names, robot.joint_names)
    return robot, model


def test_panda_frame_jacobians_and_classical_jdot_qd_match_pinocchio():
    robot, model = panda_models()
    point = np.array([0.03, -0.02, 0.05])
    fids = []
    for k in range(1, robot.dof + 1):
        parent = model.getFrameId(robot.link_names[k])
        f = model.frames[parent]
        placement = f.placement * pin.SE3(np.eye(3), point)
        fids.append(model.addFrame(pin.Frame(f"task_point_{k}", f.parentJoint, parent, placement, pin.FrameType.OP_FRAME)))
    data = model.createData()
    for q, qd, _ in samples(robot.dof, count=24):
        pin.computeJointJacobiansTimeVariation(model, data, q, qd)
        pin.forwardKinematics(model, data, q, qd, np.zeros(7))
        pin.updateFramePlacements(model, data)
        for k, fid in enumerate(fids, start=1):
            j_want = pin.getFrameJacobian(model, data, fid, LWA)
            dj_want = pin.getFrameJacobianTimeVariation(model, data, fid, LWA)
            acc = pin.getFrameClassicalAcceleration(model, data, fid, LWA).vector
            j = robot.point_jacobian(q, k, point)
            dj = robot.point_jacobian_dot(q, qd, robot.link_names[k], point)
            for what, got, want in (("J", j, j_want), ("Jdot", dj, dj_want), ("Jdot qd", dj @ qd, acc)):
                err = record("panda", f"frame {what}", rel_err(got, want))
                assert err < TOL, f"link {k}: {what} off by {err:e}"
            # The angular rows (orientation task) alone, and the spatial acceleration is
            # really different (the test can fail).
            assert rel_err(j[3:], j_want[3:]) < TOL
            spatial = pin.getFrameAcceleration(model, data, fid, LWA).vector
            if np.linalg.norm(qd) > 0.1:
                assert rel_err(dj @ qd, spatial) > 1e-6
