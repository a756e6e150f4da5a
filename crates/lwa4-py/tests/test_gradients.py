"""Analytic gradients (kinematic Hessian) against central differences of Pinocchio's J.

The measures of thesis eq. 5.27/5.29/5.34 are evaluated from Pinocchio's LOCAL_WORLD_ALIGNED
tool Jacobian, differenced with step h = 1e-6 (truncation ~h² ≈ 1e-12, round-off
~1e-16/h ≈ 1e-10 relative), and compared with lwa4's analytic gradients at 1e-7 relative.
Time derivatives of gradients are compared with central differences along q̇ of the
(Pinocchio-verified) analytic gradients; Ġ with differences of Pinocchio's G.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from pin_models import Case, make_case, record, rel_err, samples

H = 1e-6
TOL = 1e-7
LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


@pytest.fixture(scope="module", params=["lwa4-dh", "lwa4d-urdf"])
def case(request) -> Case:
    return make_case(request.param)


def central(f, q: np.ndarray, direction: np.ndarray | None = None) -> np.ndarray:
    """Central differences: the gradient of scalar f at q, or the derivative along direction."""
    if direction is not None:
        return (np.asarray(f(q + H * direction)) - np.asarray(f(q - H * direction))) / (2 * H)
    g = np.zeros_like(q)
    for k in range(q.size):
        e = np.zeros_like(q)
        e[k] = H
        g[k] = (f(q + e) - f(q - e)) / (2 * H)
    return g


def pin_jv(case: Case, q: np.ndarray) -> np.ndarray:
    data = case.model.createData()
    return pin.computeFrameJacobian(case.model, data, q, case.frame_id(case.tool_frame), LWA)[:3]


def check(case: Case, quantity: str, got, want, tol: float = TOL) -> None:
    err = record(case.name, f"fd {quantity}", rel_err(got, want))
    assert err <= tol, f"{case.name}: {quantity} relative error {err:.3e} > {tol:.0e}"


def test_manipulability_and_its_gradient(case: Case):
    r = case.robot
    w = lambda q: np.sqrt(np.linalg.det(pin_jv(case, q) @ pin_jv(case, q).T))  # noqa: E731
    for q, _, _ in samples(r.dof, count=16):
        check(case, "manipulability (value)", r.manipulability(q), w(q), 1e-12)
        check(case, "dw/dq", r.manipulability_gradient(q), central(w, q))


def test_det_jjt_gradient(case: Case):
    r = case.robot
    det = lambda q: np.linalg.det(pin_jv(case, q) @ pin_jv(case, q).T)  # noqa: E731
    for q, _, _ in samples(r.dof, count=16):
        check(case, "det JJt (value)", r.det_jjt(q), det(q), 1e-12)
        check(case, "d det JJt/dq", r.det_jjt_gradient(q), central(det, q))


def test_compatibility_gradient(case: Case):
    r = case.robot
    rng = np.random.default_rng(3)
    for q, _, _ in samples(r.dof, count=16):
        u = rng.normal(size=3)
        u_unit = u / np.linalg.norm(u)
        c = lambda q: u_unit @ pin_jv(case, q) @ pin_jv(case, q).T @ u_unit  # noqa: E731
        check(case, "compatibility (value)", r.compatibility(q, u), c(q), 1e-12)
        check(case, "d compatibility/dq", r.compatibility_gradient(q, u), central(c, q))


def test_gradient_time_derivatives(case: Case):
    r = case.robot
    u = np.array([0.3, -0.5, 0.8])
    for q, qd, _ in samples(r.dof, count=16):
        check(case, "d/dt dw/dq", r.manipulability_gradient_dot(q, qd), central(r.manipulability_gradient, q, qd))
        check(case, "d/dt d det/dq", r.det_jjt_gradient_dot(q, qd), central(r.det_jjt_gradient, q, qd))
        want = central(lambda x: r.compatibility_gradient(x, u), q, qd)
        check(case, "d/dt d compat/dq", r.compatibility_gradient_dot(q, qd, u), want)


def test_gravity_dot(case: Case):
    data = case.model.createData()
    g = lambda q: pin.computeGeneralizedGravity(case.model, data, q).copy()  # noqa: E731
    for q, qd, _ in samples(case.robot.dof, count=16):
        check(case, "Gdot", case.robot.gravity_dot(q, qd), central(g, q, qd))


def test_potential_energy_gradient_is_gravity(case: Case):
    """∂P/∂q = G(q) (the sign convention of lwa4's potential energy)."""
    r = case.robot
    for q, _, _ in samples(r.dof, count=8):
        check(case, "dP/dq = G", central(r.potential_energy, q), r.gravity(q))
