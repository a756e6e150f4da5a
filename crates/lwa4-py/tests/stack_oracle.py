"""An independent closed loop of a two-level task stack with orientation and the thesis's
gradient subtask underneath, for the oracle test (``test_stack_oracle``).

Nothing here calls lwa4: the arm, its kinematics (the tool frame's 6×n Jacobian and its
time variation, LOCAL_WORLD_ALIGNED: world-aligned rows, the classical derivative), M, G
and the plant's forward dynamics are Pinocchio's (``closed_loop_oracle.Arm``, built from
the thesis's DH table and docs/design.md §3's solids); the stack is written out below in
numpy from its equations (docs/design.md §12, ``lwa4_ctrl::stack``):

- level 1, the tool point on docs/design.md §5's path: ``e_1 = x_d − x``,
  ``a_1 = ẍ_d + K_v (ẋ_d − J_p q̇) + K_p e_1 − J̇_p q̇`` (thesis eq. 5.9's task acceleration);
- level 2, the tool's orientation held at a fixed world orientation ``R_d`` (given by
  roll-pitch-yaw, ``R_d = R_z(y) R_y(p) R_x(r)``, Pinocchio's ``rpyToMatrix``): the
  quaternion error ``e_2 = 2 sgn(η̃) ε̃`` of ``Q̃ = Q_d ⊗ Q⁻¹`` (Siciliano et al. 2009,
  eq. 3.91; quaternions of Pinocchio's ``Quaternion(R)``, the product and the sign rule
  written out here), ``a_2 = K_v (0 − ω) + k_p e_2 − J̇_o q̇``;
- strict priorities (Siciliano & Slotine 1991, at the acceleration level):
  ``q̈_1 = J_1⁺ a_1``, ``P_1 = I − J_1⁺ J_1``, ``q̈_2 = q̈_1 + (J_2 P_1)⁺ (a_2 − J_2 q̈_1)``,
  pseudo-inverses by numpy's SVD (``np.linalg.pinv``; lwa4 uses an eigen-decomposition of
  ``J̃ J̃ᵀ``);
- the gradient subtask in the 1-D null space of both levels in the thesis's own form,
  eqs. 5.13/5.22 and 5.14 with ``J`` the 6 stacked rows: ``P = I − J⁺J``,
  ``ė_N = P g − P q̇``, ``θ̈_N = P ġ − (J⁺ J̇ J⁺ + J̇⁺) J g + K_N ė_N`` with
  ``J⁺ = Jᵀ(JJᵀ)⁻¹`` and ``J̇⁺ = J̇ᵀ(JJᵀ)⁻¹ − J⁺(J̇Jᵀ + JJ̇ᵀ)(JJᵀ)⁻¹`` (lwa4 uses the
  rewritten form ``P (ġ − J̇ᵀ (J⁺)ᵀ g + K_N ė_N)``, without ``J̇⁺``: the two agree only if
  that rewrite is right); ``g = k ∇det(J_p J_pᵀ)`` (singularity avoidance, eq. 5.29, on the
  tool point's 3×n Jacobian) and ``ġ`` by the nested finite differences of
  ``closed_loop_oracle.Arm``;
- ``τ = M (q̈_2 + θ̈_N) + G`` (eq. 5.9 with the thesis's ``N_c = G``), the plant
  ``pinocchio.aba``, Bogacki–Shampine RK3 with the controller at every stage
  (``closed_loop_oracle.simulate``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from closed_loop_oracle import LWA, Q0, Arm, reference


def quat(r: np.ndarray) -> np.ndarray:
    """(w, x, y, z) of a rotation matrix (Pinocchio's conversion, normalised)."""
    q = pin.Quaternion(r)
    q.normalize()
    return np.array([q.w, q.x, q.y, q.z])


def qmul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product of (w, x, y, z) quaternions."""
    w1, v1 = a[0], a[1:]
    w2, v2 = b[0], b[1:]
    return np.concatenate([[w1 * w2 - v1 @ v2], w1 * v2 + w2 * v1 + np.cross(v1, v2)])


def orientation_error(q_d: np.ndarray, q: np.ndarray) -> np.ndarray:
    """e_o = 2 sgn(η̃) ε̃ of Q̃ = Q_d ⊗ Q⁻¹ (world axes)."""
    e = qmul(q_d, np.array([q[0], -q[1], -q[2], -q[3]]))
    return (2.0 if e[0] >= 0.0 else -2.0) * e[1:]


@dataclass
class StackArm(Arm):
    """The Pinocchio arm with the two-level stack (tool point, tool orientation) and the
    singularity objective (gain ``k``; None: free self-motion) underneath."""

    rpy_d: tuple[float, float, float] | None = None  # world roll-pitch-yaw of R_d; None: the start's

    def __post_init__(self) -> None:
        super().__post_init__()
        pin.framesForwardKinematics(self.model, self.data, Q0)
        r0 = self.data.oMf[self.fid].rotation.copy()
        r_d = r0 if self.rpy_d is None else pin.rpy.rpyToMatrix(*self.rpy_d)
        self.q_d = quat(r_d)

    def frame(self, q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(R, p, J (6×n), J̇ (6×n)) of the tool frame, world-aligned rows."""
        pin.computeJointJacobiansTimeVariation(self.model, self.data, q, qd)
        pin.updateFramePlacements(self.model, self.data)
        m = self.data.oMf[self.fid]
        j = pin.getFrameJacobian(self.model, self.data, self.fid, LWA).copy()
        jd = pin.getFrameJacobianTimeVariation(self.model, self.data, self.fid, LWA).copy()
        return m.rotation.copy(), m.translation.copy(), j, jd

    def stack(self, t: float, q: np.ndarray, qd: np.ndarray) -> dict[str, np.ndarray]:
        """τ of the strict two-level stack with the subtask at (t, q, q̇), and its parts."""
        n = len(q)
        r, x, j6, jd6 = self.frame(q, qd)
        # Level 1: the tool point (eq. 5.9's task acceleration).
        j1, jd1 = j6[:3], jd6[:3]
        x_d, xd_d, xdd_d = reference(t, self.p0)
        e1 = x_d - x
        e1_dot = xd_d - j1 @ qd
        a1 = xdd_d + self.kv * e1_dot + self.kp * e1 - jd1 @ qd
        # Level 2: the tool orientation, a constant reference (ω_d = ω̇_d = 0).
        j2, jd2 = j6[3:], jd6[3:]
        e2 = orientation_error(self.q_d, quat(r))
        e2_dot = -(j2 @ qd)
        a2 = self.kv * e2_dot + self.kp * e2 - jd2 @ qd
        # Strict priorities.
        j1p = np.linalg.pinv(j1)
        qdd1 = j1p @ a1
        p1 = np.eye(n) - j1p @ j1
        qdd2 = qdd1 + np.linalg.pinv(j2 @ p1) @ (a2 - j2 @ qdd1)
        # The subtask in the null space of both levels, thesis eqs. 5.13/5.22, 5.14.
        j, jd = j6, jd6
        a_inv = np.linalg.inv(j @ j.T)
        jp = j.T @ a_inv
        jp_dot = jd.T @ a_inv - jp @ (jd @ j.T + j @ jd.T) @ a_inv
        p = np.eye(n) - jp @ j
        if self.k is None:
            g = np.zeros(n)
            e_n = -p @ qd
            th_ddot = np.zeros(n)
        else:
            g = self.grad(q)
            g_dot = self.grad_dot(q, qd)
            e_n = p @ g - p @ qd
            th_ddot = p @ g_dot - (jp @ jd @ jp + jp_dot) @ j @ g + self.kn * e_n
        qdd = qdd2 + th_ddot
        tau = self.mass(q) @ qdd + self.gravity(q)
        return {"tau": tau, "e1": e1, "e2": e2, "qdd1": qdd1, "qdd2": qdd2, "g": g, "e_n_dot": e_n,
                "theta_n_ddot": th_ddot, "qdd": qdd, "a1": a1, "a2": a2, "j1": j1, "j2": j2}
