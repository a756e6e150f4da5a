"""An independent implementation of the thesis's closed loop, for the oracle tests.

Nothing here calls lwa4: the arm is the Pinocchio model that ``pin_models`` builds from the
thesis's DH table and docs/design.md §3's solids; kinematics (J, J̇, tool point), dynamics (M, G)
and the plant's forward dynamics (``pinocchio.aba``) are Pinocchio's; the controller, the
reference trajectory, the singularity objective and the integrator are written out below in
numpy from the thesis's equations:

- main task, thesis eq. 5.9: ``τ = M {J⁺ (ẍ_d + K_v ė + K_p e − J̇ q̇) + θ̈_N} + G`` with
  ``J⁺ = Jᵀ(JJᵀ)⁻¹`` (eq. 5.7) and ``N_c = G`` (the thesis's gravity-only model, §6.1);
- subtask, eqs. 5.13/5.22 and 5.14: ``ė_N = P g − P q̇`` with ``P = I − J⁺J``, and
  ``θ̈_N = P ġ − (J⁺ J̇ J⁺ + J̇⁺) J g + K_N ė_N`` with
  ``J̇⁺ = J̇ᵀ(JJᵀ)⁻¹ − J⁺(J̇Jᵀ + JJ̇ᵀ)(JJᵀ)⁻¹`` (docs/design.md §4); free self-motion: ``θ̈_N = 0``;
- singularity avoidance, eq. 5.29: ``g = k ∇det(JJᵀ)``, or impact-force maximisation,
  eq. 5.34 and §5.5.3.1: ``g = −k ∇(uᵀJJᵀu)``; the gradient by a fourth-order central
  difference of the function in each joint and ``ġ`` by a sixth-order one of
  ``g(q + ε q̇)`` at ε = 0 (nested differences: slow, but they share nothing with lwa4's
  analytic Hessian contraction);
- reference trajectory, docs/design.md §5 (lines and a half circle with quintic timing);
- Bogacki–Shampine RK3 at a fixed step, controller evaluated at every stage (continuous
  time), as Simulink's ode3 and lwa4-sim do.

The gradient's stencil ``(−f(2h) + 8f(h) − 8f(−h) + f(−2h))/(12h)`` (truncation
``h⁴ f⁽⁵⁾/30``, h = 10⁻³ rad) is good to ~10⁻¹¹ relative. ``ġ`` differentiates g, whose
rounding noise the step divides: with the fourth-order stencil and h = 10⁻³ that gave
~4·10⁻⁹ relative, so ``ġ`` uses the sixth-order stencil (truncation ``h⁶ f⁽⁷⁾/140``) with
a ten times larger step: measured ~5·10⁻¹⁰ relative at random states. These differences,
not Pinocchio or the integrator, are the largest error of the chain.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from pin_models import build_lwa4_dh_model

LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
Q0 = np.deg2rad([0.0, -25.0, 0.0, -35.0, 0.0, 0.0, 0.0])
FD_STEP = 1e-3  # rad, the gradient's stencil
FD_STEP_DOT = 1e-2  # rad along q̇/‖q̇‖, the stencil of ġ


def quintic(tau: float) -> tuple[float, float, float]:
    """s(τ) = 10τ³ − 15τ⁴ + 6τ⁵ and its first two derivatives, τ clamped to [0, 1]."""
    t = min(max(tau, 0.0), 1.0)
    return (
        10 * t**3 - 15 * t**4 + 6 * t**5,
        30 * t**2 - 60 * t**3 + 30 * t**4,
        60 * t - 180 * t**2 + 120 * t**3,
    )


def reference(t: float, p0: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """docs/design.md §5's reference path: (x_d, ẋ_d, ẍ_d) at time t, offsets from p0 in metres."""
    lines = [
        (0.0, 4.0, (0.0, 0.0, 0.0), (0.0, 0.15, 0.0)),
        (4.0, 8.0, (0.0, 0.15, 0.0), (0.0, 0.15, -0.15)),
        (14.0, 17.0, (0.0, -0.15, -0.15), (0.0, -0.15, 0.0)),
        (17.0, 20.0, (0.0, -0.15, 0.0), (0.0, 0.0, 0.0)),
    ]
    zero = np.zeros(3)
    if t <= 0.0:
        return p0.copy(), zero, zero
    if t >= 20.0:
        return p0.copy(), zero, zero
    for t0, t1, a, b in lines:
        if t0 <= t < t1:
            T = t1 - t0
            s, ds, dds = quintic((t - t0) / T)
            d = np.subtract(b, a)
            return p0 + np.add(a, d * s), d * ds / T, d * dds / T**2
    # 8–14 s: (−0.15 sin φ, 0.15 cos φ, −0.15), φ = π s.
    T = 6.0
    s, ds, dds = quintic((t - 8.0) / T)
    phi, dphi, ddphi = np.pi * s, np.pi * ds / T, np.pi * dds / T**2
    r = 0.15
    x = np.array([-r * np.sin(phi), r * np.cos(phi), -0.15])
    dx_dphi = np.array([-r * np.cos(phi), -r * np.sin(phi), 0.0])
    d2x_dphi2 = np.array([r * np.sin(phi), -r * np.cos(phi), 0.0])
    return p0 + x, dx_dphi * dphi, d2x_dphi2 * dphi**2 + dx_dphi * ddphi


def stencil(f, h: float):
    """Fourth-order central difference of f at 0 with step h (error h⁴ f⁽⁵⁾/30)."""
    return (-f(2 * h) + 8 * f(h) - 8 * f(-h) + f(-2 * h)) / (12 * h)


def stencil6(f, h: float):
    """Sixth-order central difference of f at 0 with step h (error h⁶ f⁽⁷⁾/140)."""
    return (f(3 * h) - 9 * f(2 * h) + 45 * f(h) - 45 * f(-h) + 9 * f(-2 * h) - f(-3 * h)) / (60 * h)


@dataclass
class Arm:
    """The Pinocchio arm and the thesis's controller on it."""

    model: pin.Model = field(default_factory=build_lwa4_dh_model)
    kp: float = 100.0
    kv: float = 100.0
    kn: float = 100.0
    k: float | None = None  # objective gain; None: free self-motion
    # "singularity": f = k det(J Jᵀ), g = +∇f (eq. 5.29); "impact_max": f = k uᵀ J Jᵀ u
    # along u = (1, 0, 0), g = −∇f (eq. 5.34, §5.5.3.1).
    objective: str = "singularity"

    def __post_init__(self) -> None:
        self.data = self.model.createData()
        self.fid = self.model.getFrameId("tool")
        self.p0 = self.tool(Q0)

    # --- Pinocchio ---------------------------------------------------------------

    def tool(self, q: np.ndarray) -> np.ndarray:
        pin.framesForwardKinematics(self.model, self.data, q)
        return self.data.oMf[self.fid].translation.copy()

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        return pin.computeFrameJacobian(self.model, self.data, q, self.fid, LWA)[:3].copy()

    def jacobian_dot(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        pin.computeJointJacobiansTimeVariation(self.model, self.data, q, qd)
        pin.updateFramePlacements(self.model, self.data)
        return pin.getFrameJacobianTimeVariation(self.model, self.data, self.fid, LWA)[:3].copy()

    def mass(self, q: np.ndarray) -> np.ndarray:
        m = pin.crba(self.model, self.data, q).copy()
        return np.triu(m) + np.triu(m, 1).T

    def gravity(self, q: np.ndarray) -> np.ndarray:
        return pin.computeGeneralizedGravity(self.model, self.data, q).copy()

    def plant(self, q: np.ndarray, qd: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """q̈ of the arm (thesis eq. 5.8 without friction), Pinocchio's ABA."""
        return pin.aba(self.model, self.data, q, qd, tau).copy()

    # --- objective ---------------------------------------------------------------

    def value(self, q: np.ndarray) -> float:
        """The objective function without its gain: det(J Jᵀ) or uᵀ J Jᵀ u."""
        j = self.jacobian(q)
        if self.objective == "singularity":
            return float(np.linalg.det(j @ j.T))
        u = np.array([1.0, 0.0, 0.0])
        return float(u @ j @ j.T @ u)

    def grad(self, q: np.ndarray) -> np.ndarray:
        """g = ±k ∇f by the fourth-order stencil in each joint: + for singularity
        avoidance (eq. 5.29), − for impact-force maximisation (§5.5.3.1)."""
        n = len(q)
        g = np.empty(n)
        for i in range(n):
            e = np.zeros(n)
            e[i] = 1.0
            g[i] = stencil(lambda h: self.value(q + h * e), FD_STEP)
        sign = 1.0 if self.objective == "singularity" else -1.0
        return sign * self.k * g

    def grad_dot(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """ġ = (∂g/∂q) q̇ as the derivative of g(q + ε q̇) at ε = 0 (sixth-order stencil)."""
        speed = float(np.linalg.norm(qd))
        if speed == 0.0:
            return np.zeros(len(q))
        return stencil6(lambda h: self.grad(q + h * qd), FD_STEP_DOT / speed)

    # --- controller --------------------------------------------------------------

    def control(self, t: float, q: np.ndarray, qd: np.ndarray) -> dict[str, np.ndarray]:
        """Thesis eq. 5.9 with the subtask of eq. 5.14; returns τ and the intermediate terms."""
        n = len(q)
        x = self.tool(q)
        j = self.jacobian(q)
        jd = self.jacobian_dot(q, qd)
        x_d, xd_d, xdd_d = reference(t, self.p0)
        e = x_d - x
        e_dot = xd_d - j @ qd
        a = j @ j.T
        a_inv = np.linalg.inv(a)
        jp = j.T @ a_inv  # eq. 5.7
        a_dot = jd @ j.T + j @ jd.T
        jp_dot = jd.T @ a_inv - jp @ a_dot @ a_inv
        p = np.eye(n) - jp @ j
        if self.k is None:
            g = np.zeros(n)
            g_dot = np.zeros(n)
            e_n = -p @ qd
            th_ddot = np.zeros(n)
        else:
            g = self.grad(q)
            g_dot = self.grad_dot(q, qd)
            e_n = p @ g - p @ qd  # eq. 5.13 with θ̇_N = P q̇ (eq. 5.22)
            th_ddot = p @ g_dot - (jp @ jd @ jp + jp_dot) @ j @ g + self.kn * e_n  # eq. 5.14
        qdd_ref = jp @ (xdd_d + self.kv * e_dot + self.kp * e - jd @ qd) + th_ddot
        tau = self.mass(q) @ qdd_ref + self.gravity(q)  # eq. 5.9, N_c = G
        return {
            "tau": tau,
            "x": x,
            "x_d": x_d,
            "e": e,
            "e_dot": e_dot,
            "g": g,
            "g_dot": g_dot,
            "e_n_dot": e_n,
            "theta_n_ddot": th_ddot,
            "qdd_ref": qdd_ref,
            "manipulability": float(np.sqrt(max(np.linalg.det(a), 0.0))),
        }


# Bogacki–Shampine 3(2), the third-order weights (Bogacki & Shampine 1989).
BS_C = (0.0, 0.5, 0.75)
BS_B = (2.0 / 9.0, 1.0 / 3.0, 4.0 / 9.0)


def simulate(torque, plant, q0: np.ndarray, duration: float, dt: float, record_every: int):
    """Fixed-step Bogacki–Shampine RK3 of ``q̈ = plant(q, q̇, torque(t, q, q̇))`` from rest
    at q0; the torque is evaluated at every stage. Returns (t, q, q̇, τ) at every
    ``record_every``-th step and at the end, τ being the torque at the recorded state."""
    n = len(q0)
    y = np.concatenate([q0, np.zeros(n)])
    steps = int(round(duration / dt))

    def f(t, y):
        q, qd = y[:n], y[n:]
        tau = torque(t, q, qd)
        return np.concatenate([qd, plant(q, qd, tau)]), tau

    ts, qs, qds, taus = [], [], [], []
    for i in range(steps + 1):
        t = i * dt
        k1, tau = f(t, y)
        if i % record_every == 0 or i == steps:
            ts.append(t)
            qs.append(y[:n].copy())
            qds.append(y[n:].copy())
            taus.append(tau)
        if i == steps:
            break
        k2, _ = f(t + BS_C[1] * dt, y + dt * 0.5 * k1)
        k3, _ = f(t + BS_C[2] * dt, y + dt * 0.75 * k2)
        y = y + dt * (BS_B[0] * k1 + BS_B[1] * k2 + BS_B[2] * k3)
    return np.array(ts), np.array(qs), np.array(qds), np.array(taus)
