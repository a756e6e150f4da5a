"""Pinocchio models used as oracles, and the comparison helpers.

Three (lwa4 robot, Pinocchio model) pairs are compared:

- ``lwa4-dh``: ``lwa4.Robot.lwa4()`` against a Pinocchio model built here, joint by joint,
  from the thesis's DH table (Table 4.1) and docs/design.md §3's documented solids. It shares
  nothing with lwa4's code (not the DH mapping, not the inertia formulas, not the URDF
  writer), which makes it the strongest oracle.
- ``lwa4-urdf``: ``models/lwa4.urdf`` loaded by both libraries.
- ``lwa4d-urdf``: the public SCHUNK LWA4D description ``models/lwa4d/lwa4d.urdf``
  loaded by both libraries, tool = the ``arm_ee_link`` frame.

Both URDF files are tracked in the repository; ``repo_file`` fails the test that needs one
if it is missing (never a skip).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import lwa4

ROOT = Path(__file__).resolve().parents[3]
LWA4_URDF = ROOT / "models" / "lwa4.urdf"
LWA4D_URDF = ROOT / "models" / "lwa4d" / "lwa4d.urdf"


def repo_file(path: Path) -> Path:
    """``path`` (a file tracked in the repository), or a test failure naming it if it is
    missing: a test that needs a file fails loudly, it never skips."""
    if not path.is_file():
        where = path.relative_to(ROOT)
        pytest.fail(f"{where} is missing ({path}): it is tracked in the repository; is the checkout complete?")
    return path

# Thesis Table 4.1: (d, a, alpha) of the LWA4, standard DH, all revolute.
DH_TABLE = [
    (0.3, 0.0, np.pi / 2),
    (0.0, 0.0, -np.pi / 2),
    (0.328, 0.0, np.pi / 2),
    (0.0, 0.0, -np.pi / 2),
    (0.317248, 0.0, np.pi / 2),
    (0.0, 0.0, -np.pi / 2),
    (0.0, 0.0, 0.0),
]
# Tool point P_e along z of DH frame 7 (thesis eq. 4.7), m.
TOOL = 0.0757
# docs/design.md §3: masses (kg) and bodies; radii of the cylinders and spheres (m).
MASSES = [3.6, 2.0, 2.0, 1.2, 1.2, 1.9, 0.05]
R_CYL = 0.06
R_SPH = 0.07


def _rot_x(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def dh_static(d: float, a: float, alpha: float) -> pin.SE3:
    """The part of a standard DH transform after the joint rotation Rz(q):
    Tz(d) Tx(a) Rx(alpha) (thesis eq. 3.8 with theta = q)."""
    return pin.SE3(_rot_x(alpha), np.array([a, 0.0, d]))


def cylinder(mass: float, radius: float, a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Centre of mass and inertia about it (world axes) of a uniform solid cylinder whose
    axis runs from a to b: I_axis = m r²/2, I_transverse = m (3 r² + L²)/12."""
    axis = b - a
    length = float(np.linalg.norm(axis))
    u = axis / length
    i_axial = 0.5 * mass * radius**2
    i_trans = mass * (3.0 * radius**2 + length**2) / 12.0
    inertia = i_trans * (np.eye(3) - np.outer(u, u)) + i_axial * np.outer(u, u)
    return 0.5 * (a + b), inertia


def sphere(mass: float, radius: float, centre: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Uniform solid sphere: I = 2/5 m r² · 1."""
    return centre.copy(), 0.4 * mass * radius**2 * np.eye(3)


def build_lwa4_dh_model() -> pin.Model:
    """The LWA4 as a Pinocchio model, straight from Table 4.1 and docs/design.md §3.

    Joint k rotates about z of DH frame k−1, so its Pinocchio joint frame is DH frame k−1
    (rotated by q_k) and its placement in joint k−1's frame is the static part of row k−1,
    Tz(d) Tx(a) Rx(alpha). Frames ``dh_k`` are DH frame k (on joint k), ``tool`` is P_e.
    """
    model = pin.Model()
    model.name = "lwa4_from_dh"
    parent = 0
    placement = pin.SE3.Identity()
    for k, (d, a, alpha) in enumerate(DH_TABLE, start=1):
        jid = model.addJoint(parent, pin.JointModelRZ(), placement, f"joint_{k}")
        model.addJointFrame(jid)
        placement = dh_static(d, a, alpha)
        model.addFrame(pin.Frame(f"dh_{k}", jid, 0, placement, pin.FrameType.OP_FRAME))
        parent = jid
    tool_in_joint7 = dh_static(*DH_TABLE[6]) * pin.SE3(np.eye(3), np.array([0.0, 0.0, TOOL]))
    model.addFrame(pin.Frame("tool", parent, 0, tool_in_joint7, pin.FrameType.OP_FRAME))

    # The DH frames at q = 0 (world poses), from the table alone: F_k = F_{k-1} Tz Tx Rx.
    frames = [pin.SE3.Identity()]
    for d, a, alpha in DH_TABLE:
        frames.append(frames[-1] * dh_static(d, a, alpha))
    o = [f.translation for f in frames]
    tool = (frames[7] * pin.SE3(np.eye(3), np.array([0.0, 0.0, TOOL]))).translation
    m = MASSES
    bodies = [
        cylinder(m[0], R_CYL, o[0], o[1]),
        sphere(m[1], R_SPH, o[2]),
        cylinder(m[2], R_CYL, o[2], o[3]),
        sphere(m[3], R_SPH, o[4]),
        cylinder(m[4], R_CYL, o[4], o[5]),
        sphere(m[5], R_SPH, o[6]),
        cylinder(m[6], R_CYL, o[7], tool),
    ]
    # Body k hangs on joint k, whose frame at q = 0 is DH frame k−1: express it there.
    for k, (com_w, inertia_w) in enumerate(bodies, start=1):
        frame = frames[k - 1]
        rot = frame.rotation
        com = rot.T @ (com_w - frame.translation)
        inertia = rot.T @ inertia_w @ rot
        model.appendBodyToJoint(k, pin.Inertia(m[k - 1], com, inertia), pin.SE3.Identity())
    return model


@dataclass
class Case:
    """One robot as seen by lwa4 and by Pinocchio."""

    name: str
    robot: lwa4.Robot
    model: pin.Model
    tool_frame: str
    # Pinocchio frame name of lwa4's link frame k, for k = 0..n.
    link_frames: list[str]

    def frame_id(self, name: str) -> int:
        fid = self.model.getFrameId(name)
        assert fid < len(self.model.frames), f"{self.name}: Pinocchio has no frame {name!r}"
        return fid


def make_case(name: str) -> Case:
    if name == "lwa4-dh":
        robot = lwa4.Robot.lwa4()
        links = ["universe"] + [f"dh_{k}" for k in range(1, 8)]
        return Case(name, robot, build_lwa4_dh_model(), "tool", links)
    if name == "lwa4-urdf":
        path = repo_file(LWA4_URDF)
    elif name == "lwa4d-urdf":
        path = repo_file(LWA4D_URDF)
    else:
        raise ValueError(name)
    robot = lwa4.Robot.from_urdf(path)
    model = pin.buildModelFromUrdf(str(path))
    return Case(name, robot, model, robot.tool_name, robot.link_names)


N_SAMPLES = 64
SEED = 20240607

# Largest relative error seen per (model, quantity); printed by conftest.py at the end.
MAX_ERR: dict[tuple[str, str], float] = {}


def record(model: str, quantity: str, err: float) -> float:
    """Keeps the largest error per (model, quantity) and returns ``err``."""
    MAX_ERR[(model, quantity)] = max(MAX_ERR.get((model, quantity), 0.0), err)
    return err


def samples(n: int, count: int = N_SAMPLES, seed: int = SEED) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """``count`` random (q, q̇, q̈): q in [−π, π], q̇ in [−2, 2] rad/s, q̈ in [−5, 5] rad/s²."""
    rng = np.random.default_rng(seed)
    return [
        (rng.uniform(-np.pi, np.pi, n), rng.uniform(-2.0, 2.0, n), rng.uniform(-5.0, 5.0, n)) for _ in range(count)
    ]


def rel_err(got: np.ndarray, want: np.ndarray) -> float:
    """max |got − want| / max |want|: the error relative to the quantity's scale."""
    got = np.asarray(got, dtype=float)
    want = np.asarray(want, dtype=float)
    assert got.shape == want.shape, f"shape {got.shape} != {want.shape}"
    scale = float(np.max(np.abs(want))) if want.size else 0.0
    return float(np.max(np.abs(got - want))) / max(scale, 1e-300)


def full_crba(model: pin.Model, data: pin.Data, q: np.ndarray) -> np.ndarray:
    """Pinocchio's crba fills the upper triangle only: mirror it."""
    m = pin.crba(model, data, q).copy()
    return np.triu(m) + np.triu(m, 1).T
