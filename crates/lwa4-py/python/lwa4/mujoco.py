"""Drive a MuJoCo model of a ``lwa4.Robot`` with ``lwa4.Controller`` (optional: ``pip install mujoco``).

MuJoCo is a second plant that shares no code with lwa4's: its own URDF importer, its own
inertia handling (it diagonalises every inertia tensor into principal axes), its own
recursive dynamics (CRB mass matrix and RNE bias, then a sparse factorisation) and its own
RK4. :func:`load` turns ``Robot.to_urdf()`` into an ``MjModel`` with the dynamics of eq. 5.8
and nothing else: no joint damping, armature, friction loss, joint limits, contacts or
other constraints (all switched off after compiling), the inertias exactly as given (no
``balanceinertia``), the robot's gravity vector, RK4 at a 1-ms step. :func:`simulate` then
closes the loop with the controller, held over each step (a zero-order hold: MuJoCo's RK4
keeps ``qfrc_applied`` constant across its four stages), as ``lwa4.run`` does with
``integrator="rk4"`` and ``control_period=dt``.

>>> import lwa4, lwa4.mujoco
>>> robot = lwa4.Robot.lwa4()
>>> model = lwa4.mujoco.load(robot)
>>> ctrl = lwa4.Controller(robot, lwa4.ReferenceTrajectory(robot, lwa4.LWA4_Q0),
...                        objective=lwa4.objectives.JointMotion(50))
>>> out = lwa4.mujoco.simulate(model, robot, ctrl, lwa4.LWA4_Q0, duration=0.1)
>>> out["q"].shape
(101, 7)

The agreement with ``lwa4.run`` of the same scenario (tests/test_mujoco.py) is at
round-off level: see docs/plants.md.
"""

from __future__ import annotations

import importlib.util
import re
from typing import Any

import numpy as np
import numpy.typing as npt

if importlib.util.find_spec("mujoco") is None:  # test_mujoco.py hides it to check this
    raise ImportError("lwa4.mujoco needs MuJoCo, an optional dependency of lwa4: pip install mujoco")
import mujoco  # type: ignore[import-untyped,unused-ignore]  # noqa: E402

from lwa4._lwa4 import Controller, Robot

__all__ = ["INTEGRATORS", "joint_addresses", "load", "simulate"]

#: MuJoCo's integrators by their MJCF names (``option/@integrator``).
INTEGRATORS = {
    "Euler": mujoco.mjtIntegrator.mjINT_EULER,
    "RK4": mujoco.mjtIntegrator.mjINT_RK4,
    "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
    "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
}

# MuJoCo's URDF extension: a <mujoco> element inside <robot> carries compiler options.
# discardvisual: no meshes to look for; fusestatic="false": every URDF link stays a body
# (the base and the tool keep their names); balanceinertia="false": the inertias as given.
_COMPILER = '<mujoco><compiler discardvisual="true" fusestatic="false" balanceinertia="false"/></mujoco>'


def load(robot: Robot, timestep: float = 1e-3, integrator: str = "RK4") -> Any:
    """``robot`` as a MuJoCo ``MjModel`` with the dynamics of thesis eq. 5.8 and nothing else.

    Loads ``robot.to_urdf()`` with the compiler options above, then sets the integrator
    (one of :data:`INTEGRATORS`, default ``"RK4"``), the step ``timestep`` (s, default 1 ms)
    and ``robot.gravity_vector``, and clears what MuJoCo would add to eq. 5.8: joint
    damping, armature and friction loss are set to 0, joint limits off, and constraints
    (limits, contacts, equalities) disabled. Raises ``ValueError`` for a non-positive or
    non-finite ``timestep`` or an unknown ``integrator``.
    """
    if not (np.isfinite(timestep) and timestep > 0):
        raise ValueError(f"timestep must be positive and finite, got {timestep}")
    if integrator not in INTEGRATORS:
        raise ValueError(f"unknown integrator {integrator!r}: one of {', '.join(INTEGRATORS)}")
    urdf = robot.to_urdf()
    # After the opening <robot ...> tag (the name is XML-escaped by to_urdf, so no '>' in it).
    xml, count = re.subn(r"(<robot\b[^>]*>)", lambda m: m.group(1) + _COMPILER, urdf, count=1)
    if count != 1:  # pragma: no cover - to_urdf always writes one <robot> element
        raise ValueError("Robot.to_urdf() gave no <robot> element")
    model = mujoco.MjModel.from_xml_string(xml)
    model.opt.timestep = timestep
    model.opt.integrator = INTEGRATORS[integrator]
    model.opt.gravity[:] = robot.gravity_vector
    model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONSTRAINT) | int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
    model.dof_damping[:] = 0.0
    model.dof_armature[:] = 0.0
    model.dof_frictionloss[:] = 0.0
    model.jnt_limited[:] = 0
    model.jnt_stiffness[:] = 0.0
    return model


def joint_addresses(model: Any, robot: Robot) -> tuple[np.ndarray, np.ndarray]:
    """``(qpos_adr, dof_adr)``: where each of ``robot``'s joints (in its order) sits in
    MuJoCo's ``qpos`` and ``qvel``/``qfrc_applied``, looked up by joint name."""
    qpos = np.array([model.joint(name).qposadr[0] for name in robot.joint_names], dtype=np.intp)
    dof = np.array([model.joint(name).dofadr[0] for name in robot.joint_names], dtype=np.intp)
    return qpos, dof


def simulate(
    model: Any,
    robot: Robot,
    controller: Controller,
    q0: npt.ArrayLike,
    duration: float,
    qd0: npt.ArrayLike | None = None,
) -> dict[str, np.ndarray]:
    """Closes the loop: ``controller`` drives ``model`` (from :func:`load`) for ``duration`` s.

    At the start of each step k (t = k · timestep, the same float lwa4's fixed-step loop
    computes) the controller's torque ``τ = controller.torque(t, q, q̇)`` is written to
    ``qfrc_applied`` and held over the step (``mj_step``). Returns ``{"t", "q", "qd", "tau"}``
    with one row per step start and a last row at the end (τ there is the torque the
    controller would apply next). ``q0``/``qd0`` are in ``robot``'s joint order (``qd0``
    default: at rest).
    """
    dt = float(model.opt.timestep)
    steps = int(round(duration / dt))
    if not (np.isfinite(duration) and duration >= 0) or abs(steps * dt - duration) > 1e-9 * max(dt, duration):
        raise ValueError(f"duration must be a whole number of steps of {dt} s, got {duration}")
    n = robot.dof
    q0 = np.asarray(q0, dtype=float)
    qd0 = np.zeros(n) if qd0 is None else np.asarray(qd0, dtype=float)
    if q0.shape != (n,) or qd0.shape != (n,):
        raise ValueError(f"q0 and qd0 need {n} values, got shapes {q0.shape} and {qd0.shape}")
    qa, da = joint_addresses(model, robot)
    data = mujoco.MjData(model)
    data.qpos[qa] = q0
    data.qvel[da] = qd0
    out = {k: np.empty((steps + 1, n)) for k in ("q", "qd", "tau")}
    t = np.empty(steps + 1)
    for k in range(steps + 1):
        tk = k * dt
        q = data.qpos[qa].copy()
        qd = data.qvel[da].copy()
        tau = controller.torque(tk, q, qd)
        t[k] = tk
        out["q"][k], out["qd"][k], out["tau"][k] = q, qd, tau
        if k == steps:
            break
        data.qfrc_applied[:] = 0.0
        data.qfrc_applied[da] = tau
        mujoco.mj_step(model, data)
    return {"t": t, **out}
