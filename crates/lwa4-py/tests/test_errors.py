"""Every error path reachable from Python, and no panic on garbage input.

A Rust panic would surface as ``pyo3_runtime.PanicException``, a ``BaseException`` that
``except Exception`` does not catch; the garbage sweep at the end calls every method with
bad arguments and requires an ordinary, documented exception each time.
"""

from __future__ import annotations

import inspect
import math

import numpy as np
import pytest

import lwa4
from no_panic import no_panic

Q0 = np.array(lwa4.LWA4_Q0)
Z7 = np.zeros(7)

TREE_URDF = """<?xml version="1.0"?>
<robot name="tree">
  <link name="base"/>
  <link name="a"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="left"/>
  <link name="right"/>
  <joint name="j0" type="revolute"><parent link="base"/><child link="a"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="jl" type="revolute"><parent link="a"/><child link="left"/><origin xyz="0 0.1 0"/><axis xyz="1 0 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="jr" type="revolute"><parent link="a"/><child link="right"/><origin xyz="0 -0.1 0"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
</robot>
"""


@pytest.fixture(scope="module")
def r() -> lwa4.Robot:
    return lwa4.Robot.lwa4()


def test_hierarchy():
    assert issubclass(lwa4.Error, ValueError)
    for cls in (
        lwa4.DimensionError,
        lwa4.NonFiniteError,
        lwa4.InputError,
        lwa4.UrdfError,
        lwa4.UnknownLinkError,
        lwa4.ModelError,
        lwa4.InertiaError,
        lwa4.ParameterError,
        lwa4.SingularError,
    ):
        assert issubclass(cls, lwa4.Error)
        assert cls.__module__ == "lwa4"


# ----------------------------------------------------------------------------- shapes


@pytest.mark.parametrize("bad", [np.zeros(6), np.zeros(8), np.zeros((7, 1)), np.zeros((1, 7)), np.float64(1.0), []])
def test_wrong_vector_shape_says_expected_and_got(r, bad):
    with pytest.raises(lwa4.DimensionError) as e:
        r.rnea(Z7, bad, Z7)
    shape = np.shape(bad)
    got = f"({shape[0]},)" if len(shape) == 1 else "(" + ", ".join(map(str, shape)) + ")"
    assert str(e.value) == f"qd: expected shape (7,), got {got}"


def test_wrong_batch_shapes(r):
    with pytest.raises(lwa4.DimensionError, match=r"q: expected shape \(N, 7\), got \(7,\)"):
        r.rnea_batch(Z7, Z7, Z7)
    with pytest.raises(lwa4.DimensionError, match=r"q: expected shape \(N, 7\), got \(4, 6\)"):
        r.mass_matrix_batch(np.zeros((4, 6)))
    with pytest.raises(lwa4.DimensionError, match=r"qdd: expected shape \(4, 7\) \(as many rows as q\), got \(3, 7\)"):
        r.rnea_batch(np.zeros((4, 7)), np.zeros((4, 7)), np.zeros((3, 7)))
    with pytest.raises(lwa4.DimensionError, match=r"q: expected shape \(N, 7\), got \(2, 3, 7\)"):
        r.jacobian_batch(np.zeros((2, 3, 7)))


def test_wrong_small_vectors(r):
    with pytest.raises(lwa4.DimensionError, match=r"point: expected shape \(3,\), got \(2,\)"):
        r.point_jacobian(Z7, 3, [0.0, 1.0])
    with pytest.raises(lwa4.DimensionError, match=r"u: expected shape \(3,\)"):
        r.compatibility(Q0, [1, 0, 0, 0])
    with pytest.raises(lwa4.DimensionError, match=r"inertia: expected shape \(3, 3\), got \(3,\)"):
        r.copy().set_inertia(1, 1.0, [0, 0, 0], [1, 1, 1])
    with pytest.raises(lwa4.DimensionError, match="gravity_vector"):
        r.copy().gravity_vector = [0, -9.81]
    with pytest.raises(lwa4.DimensionError, match=r"dh: expected shape \(n, 3\) or \(n, 4\), got \(2, 2\)"):
        lwa4.Robot.from_dh([[0, 0], [0, 0]])
    with pytest.raises(lwa4.DimensionError, match="joint_types"):
        lwa4.Robot.from_dh([[0.1, 0, 0]], joint_types=["revolute", "prismatic"])


# ------------------------------------------------------------------------ non-finite


@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf])
def test_non_finite_per_call(r, value):
    q = Q0.copy()
    q[3] = value
    with pytest.raises(lwa4.NonFiniteError, match=r"q\[3\] is not finite"):
        r.jacobian(q)
    with pytest.raises(lwa4.NonFiniteError, match=r"tau\[3\]"):
        r.forward_dynamics(Z7, Z7, q)


def test_non_finite_batch_names_row_and_column(r):
    qs = np.zeros((10, 7))
    qs[6, 2] = np.nan
    with pytest.raises(lwa4.NonFiniteError, match=r"qd\[6, 2\] is not finite \(NaN\)"):
        r.rnea_batch(np.zeros((10, 7)), qs, np.zeros((10, 7)))


def test_non_finite_parameters(r):
    c = r.copy()
    with pytest.raises(lwa4.NonFiniteError):
        c.gravity_vector = [0, 0, math.nan]
    with pytest.raises(lwa4.NonFiniteError):
        c.tool_offset = [math.inf, 0, 0]
    with pytest.raises(lwa4.NonFiniteError):
        c.point_jacobian(Z7, 2, [0, math.nan, 0])
    with pytest.raises(lwa4.NonFiniteError):
        lwa4.Robot.from_urdf_string(r.to_urdf(), tool_offset=[0, 0, math.nan])
    with pytest.raises(lwa4.ParameterError, match="non-finite"):
        lwa4.Robot.from_dh([[0.1, math.nan, 0.0]])
    # The failed setters changed nothing.
    np.testing.assert_array_equal(c.gravity_vector, [0.0, 0.0, -9.81])


# --------------------------------------------------------------------------- dtypes


def test_int_arrays_lists_and_tuples_work(r):
    want = r.mass_matrix(np.zeros(7))
    for q in (np.zeros(7, dtype=np.int64), np.zeros(7, dtype=np.int32), np.zeros(7, dtype=np.uint8), [0] * 7, (0,) * 7):
        np.testing.assert_array_equal(r.mass_matrix(q), want)
    np.testing.assert_array_equal(r.tool_position(np.zeros(7, dtype=np.float32)), r.tool_position(Z7))
    qs = np.arange(14, dtype=np.int64).reshape(2, 7)
    np.testing.assert_array_equal(r.gravity_batch(qs), r.gravity_batch(qs.astype(float)))
    np.testing.assert_array_equal(r.gravity_batch(qs.tolist()), r.gravity_batch(qs.astype(float)))


def test_strided_and_fortran_inputs(r):
    rng = np.random.default_rng(0)
    big = rng.uniform(-1, 1, (7, 30))
    q = big[:, 5]  # a strided column
    np.testing.assert_array_equal(r.jacobian(q), r.jacobian(q.copy()))
    qs = np.asfortranarray(rng.uniform(-1, 1, (9, 7)))
    np.testing.assert_array_equal(r.rnea_batch(qs, qs, qs), r.rnea_batch(qs.copy(order="C"), qs, qs))
    np.testing.assert_array_equal(r.gravity_batch(big.T[::3]), r.gravity_batch(np.ascontiguousarray(big.T[::3])))
    np.testing.assert_array_equal(r.gravity(Q0.astype(">f8")), r.gravity(Q0))


def test_read_only_inputs(r):
    q = Q0.copy()
    q.flags.writeable = False
    np.testing.assert_array_equal(r.jacobian(q), r.jacobian(Q0))
    qs = np.tile(Q0, (3, 1))
    qs.flags.writeable = False
    np.testing.assert_array_equal(r.gravity_batch(qs)[1], r.gravity(Q0))


@pytest.mark.parametrize(
    "bad",
    [
        "abcdefg",
        None,
        [1j] * 7,
        np.ones(7, dtype=complex),
        np.ones(7, dtype=bool),
        True,
        [[1, 2], [3]],
        {"q": 1},
        object(),
        np.array(["1"] * 7),
        ["1"] * 7,
    ],
)
def test_not_numbers_raise_input_error(r, bad):
    with pytest.raises(lwa4.InputError, match="^q: "):
        r.gravity(bad)
    with pytest.raises(lwa4.InputError, match="^q: "):
        r.gravity_batch(bad)


# ------------------------------------------------------------------------ model errors


def test_file_not_found():
    with pytest.raises(FileNotFoundError) as e:
        lwa4.Robot.from_urdf("/definitely/not/here.urdf")
    assert e.value.filename == "/definitely/not/here.urdf"
    assert e.value.errno == 2


def test_directory_is_an_os_error(tmp_path):
    with pytest.raises(OSError):
        lwa4.Robot.from_urdf(tmp_path)


def test_bad_urdf():
    with pytest.raises(lwa4.UrdfError, match="cannot read URDF"):
        lwa4.Robot.from_urdf_string("this is not xml <<<")
    with pytest.raises(lwa4.ModelError, match="no revolute"):
        lwa4.Robot.from_urdf_string("<robot name='x'><link name='only'/></robot>")
    bad_inertia = TREE_URDF.replace('<mass value="1"/>', '<mass value="-1"/>')
    with pytest.raises(lwa4.InertiaError, match="'a'"):
        lwa4.Robot.from_urdf_string(bad_inertia, tip="left")


def test_bad_urdf_file(tmp_path):
    p = tmp_path / "bad.urdf"
    p.write_text("<robot name='broken'><link name='a'/><joint name='j' type='revolute'>")
    with pytest.raises(lwa4.UrdfError):
        lwa4.Robot.from_urdf(p)


def test_unsupported_joint():
    xml = TREE_URDF.replace('name="j0" type="revolute"', 'name="j0" type="floating"')
    with pytest.raises(lwa4.UrdfError, match="j0"):
        lwa4.Robot.from_urdf_string(xml, tip="left")


def test_branching_urdf_needs_a_tip():
    with pytest.raises(lwa4.UrdfError, match="left") as e:
        lwa4.Robot.from_urdf_string(TREE_URDF)
    assert "right" in str(e.value)
    left = lwa4.Robot.from_urdf_string(TREE_URDF, tip="left")
    assert left.dof == 2 and left.joint_names == ["j0", "jl"] and left.tool_name == "left"
    right = lwa4.Robot.from_urdf_string(TREE_URDF, tip="right")
    assert right.joint_names == ["j0", "jr"]


def test_unknown_links(r):
    with pytest.raises(lwa4.UnknownLinkError, match="nope"):
        lwa4.Robot.from_urdf_string(TREE_URDF, tip="nope")
    with pytest.raises(lwa4.UnknownLinkError, match="nope"):
        lwa4.Robot.from_urdf_string(TREE_URDF, base="nope", tip="left")
    with pytest.raises(lwa4.UnknownLinkError, match="known links: base, link_1"):
        r.point_jacobian(Z7, "nope", [0, 0, 0])
    with pytest.raises(lwa4.UnknownLinkError):
        r.link_index("nope")


def test_indices_out_of_range(r):
    with pytest.raises(lwa4.ModelError, match=r"link index 8 out of range"):
        r.point_jacobian(Z7, 8, [0, 0, 0])
    with pytest.raises(lwa4.ModelError, match="negative"):
        r.point_jacobian(Z7, -1, [0, 0, 0])
    with pytest.raises(lwa4.InputError):
        r.point_jacobian(Z7, 1.5, [0, 0, 0])
    with pytest.raises(lwa4.InputError):
        r.point_jacobian(Z7, True, [0, 0, 0])
    with pytest.raises(lwa4.ModelError, match="link index 0"):
        r.inertia(0)
    with pytest.raises(lwa4.ModelError, match="joint index 7"):
        r.copy().set_limits(7, lower=-1.0)
    with pytest.raises(lwa4.ModelError, match="unknown joint 'nope'"):
        r.copy().set_limits("nope", lower=-1.0)
    with pytest.raises(lwa4.ModelError, match="empty"):
        lwa4.Robot.from_dh(np.zeros((0, 3)))


def test_bad_parameters(r):
    c = r.copy()
    with pytest.raises(lwa4.InertiaError, match="mass must be positive"):
        c.set_inertia(2, -1.0, [0, 0, 0], np.eye(3))
    with pytest.raises(lwa4.InertiaError, match="positive semi-definite"):
        c.set_inertia(2, 1.0, [0, 0, 0], -np.eye(3))
    with pytest.raises(lwa4.InertiaError, match="symmetric"):
        c.set_inertia("link_2", 1.0, [0, 0, 0], [[1, 0.5, 0], [0, 1, 0], [0, 0, 1]])
    with pytest.raises(lwa4.ParameterError, match="lower"):
        c.set_limits(0, lower=2.0, upper=1.0)
    with pytest.raises(lwa4.ParameterError, match="non-negative"):
        c.set_limits("joint_1", velocity=-1.0)
    with pytest.raises(lwa4.ParameterError, match="non-zero"):
        c.compatibility(Q0, [0, 0, 0])
    with pytest.raises(lwa4.ParameterError):
        c.with_scaled_masses(0.0)
    with pytest.raises(lwa4.InputError, match="joint_types"):
        lwa4.Robot.from_dh([[0.1, 0, 0]], joint_types=["spherical"])
    # Nothing changed.
    assert c.inertia(2)[0] == r.inertia(2)[0]
    np.testing.assert_array_equal(c.lower_limits, r.lower_limits)


def test_singular_manipulability_gradient(r):
    # q = 0: the arm stands straight up, the position Jacobian has rank 2.
    assert r.manipulability(Z7) == 0.0
    with pytest.raises(lwa4.SingularError, match="det_jjt_gradient"):
        r.manipulability_gradient(Z7)
    with pytest.raises(lwa4.SingularError):
        r.manipulability_gradient_dot(Z7, np.ones(7))
    # det(J Jᵀ)'s gradient is defined there.
    assert np.all(np.isfinite(r.det_jjt_gradient(Z7)))
    qs = np.stack([Q0, Q0, Z7, Q0, Z7])
    with pytest.raises(lwa4.SingularError, match="^row 2: "):
        r.manipulability_gradient_batch(qs)


def test_massless_forward_dynamics_is_singular():
    r = lwa4.Robot.from_dh([[0.1, 0.2, 0.0], [0.0, 0.3, 0.0]])
    with pytest.raises(lwa4.SingularError, match="positive definite"):
        r.forward_dynamics([0, 0], [0, 0], [1, 1])
    with pytest.raises(lwa4.SingularError, match="^row 0: "):
        r.forward_dynamics_batch([[0, 0]], [[0, 0]], [[1, 1]])


# ---------------------------------------------------------------------- garbage sweep

GARBAGE = [
    None,
    "x",
    b"bytes",
    1.5,
    -3,
    2**70,
    True,
    [],
    [[]],
    [1, 2, 3],
    np.zeros(7) + 1j,
    np.full(7, np.nan),
    np.zeros((7, 7)),
    np.zeros((0, 7)),
    np.zeros((3, 3, 7)),
    object(),
    {"a": 1},
    np.array([object()] * 7),
    np.zeros(7)[::2],
    float("inf"),
]


def _methods():
    r = lwa4.Robot.lwa4()
    for name, member in inspect.getmembers(type(r)):
        if name.startswith("_") or not callable(member):
            continue
        yield name


@pytest.mark.parametrize("name", sorted(set(_methods())))
def test_no_panic_on_garbage(name):
    """Each method, with each argument position filled with garbage (the others valid or
    garbage), raises an ordinary exception or returns; PanicException fails the test."""
    r = lwa4.Robot.lwa4()
    method = getattr(r, name)
    sig = inspect.signature(method)
    params = [p for p in sig.parameters.values() if p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD)]
    good = {"q": Q0, "qd": Q0, "qdd": Q0, "tau": Q0, "u": [1.0, 0.0, 0.0], "point": [0.0, 0.0, 0.1], "link": 3}
    for pos in range(len(params)):
        for junk in GARBAGE:
            args = [good.get(p.name, junk) for p in params]
            args[pos] = junk
            for batch in (False, True):
                if batch and name.endswith("_batch"):
                    args = [np.atleast_2d(a) if isinstance(a, np.ndarray) and a is not junk else a for a in args]
                no_panic(f"{name}{tuple(type(a).__name__ for a in args)}", method, *args)
