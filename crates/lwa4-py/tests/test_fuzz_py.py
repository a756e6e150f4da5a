"""Random arguments to every Python entry point (issue 10): only typed exceptions come out,
and whatever is returned is finite.

A seeded numpy generator draws each argument from a pool of ordinary arrays, arrays of
the wrong shape or dtype, huge and tiny magnitudes (1e200, 1e308, 5e-324), NaN, ±inf,
scalars, strings, None and nested lists, and calls every public method of ``lwa4.Robot``,
``lwa4.Controller``, the trajectories, ``lwa4.Sphere`` and the objectives with as many
arguments as its signature takes. A call may return — then every float in the result must
be finite (the silent NaN of issue 10 is a failure) except where the API documents NaN
(``diag["objective"]``, ``min_clearance``) — or raise ``lwa4.Error``, ``TypeError``,
``OverflowError`` or ``MemoryError``. Anything else (a ``PanicException``, another class)
fails, naming the call. The crash-proof side (a call that kills the process) is the
battery's (test_battery.py); this sweep runs in-process for speed: a few thousand calls in
a few seconds.
"""

from __future__ import annotations

import inspect
import math

import numpy as np
import pytest

import lwa4

SEED = 20261215
CALLS_PER_METHOD = 60
ALLOWED = (lwa4.Error, TypeError, OverflowError, MemoryError)
EXTREMES = [0.0, -0.0, 1.0, 1e-300, 5e-324, 1e6, 1e200, -1e200, 1e308, -1e308, np.nan, np.inf, -np.inf]


def _value(rng: np.random.Generator, n: int):
    """One random argument."""
    k = rng.integers(0, 14)
    if k <= 3:
        return rng.normal(size=n) * 2  # ordinary
    if k == 4:
        return rng.normal(size=n) * 10.0 ** rng.integers(-300, 308)
    if k == 5:
        v = rng.normal(size=n)
        v[rng.integers(0, n)] = rng.choice(EXTREMES)
        return v
    if k == 6:
        return np.full(n, rng.choice(EXTREMES))
    if k == 7:
        return rng.normal(size=int(rng.integers(0, 10)))  # wrong length
    if k == 8:
        return rng.normal(size=(int(rng.integers(1, 4)), n))  # a batch
    if k == 9:
        return float(rng.choice(EXTREMES)) if rng.random() < 0.5 else float(rng.normal() * 3)
    if k == 10:
        return int(rng.integers(-3, 10))
    if k == 11:
        return rng.choice(["", "a", "revolute", "link_3", "full", "nan"])
    if k == 12:
        return None
    return rng.normal(size=3).tolist()


def _finite_everywhere(x, path: str = "result"):
    """The path of the first non-finite float in `x`, or None."""
    if isinstance(x, (float, np.floating)):
        return None if math.isfinite(x) else path
    if isinstance(x, np.ndarray) and x.dtype.kind == "f":
        return None if np.isfinite(x).all() else path
    if isinstance(x, (list, tuple)):
        for i, v in enumerate(x):
            p = _finite_everywhere(v, f"{path}[{i}]")
            if p:
                return p
    if isinstance(x, dict):
        for k, v in x.items():
            # documented NaN / inf (the limits' bounds are ±inf when not enforced)
            if k in ("objective", "min_clearance", "qdd_lower", "qdd_upper", "mqdd_lower", "mqdd_upper"):
                continue
            p = _finite_everywhere(v, f"{path}[{k!r}]")
            if p:
                return p
    return None


def _arity(fn) -> int:
    try:
        sig = inspect.signature(fn)
    except (TypeError, ValueError):
        return 1
    return sum(1 for p in sig.parameters.values() if p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD))


def _targets():
    r = lwa4.Robot.lwa4()
    traj = lwa4.ReferenceTrajectory(r)
    ctrl = lwa4.Controller(r, traj, objective=lwa4.objectives.Singularity(k=50))
    sphere = lwa4.Sphere([0.5, 0.0, 0.5], 0.05, velocity=[0.1, 0.0, 0.0])
    objective = lwa4.objectives.JointMotion() if hasattr(lwa4.objectives, "JointMotion") else None
    skip = {"copy", "to_urdf", "to_dict", "reset", "damping"}  # damping: the deprecated name of max_damping
    objs = [("Robot", r), ("Controller", ctrl), ("ReferenceTrajectory", traj), ("Sphere", sphere)]
    if objective is not None:
        objs.append(("objective", objective))
    for label, obj in objs:
        for name in dir(obj):
            if name.startswith("_") or name in skip:
                continue
            attr = getattr(obj, name)
            if callable(attr):
                yield f"{label}.{name}", attr
    for name in ("from_dh", "from_urdf_string"):
        yield f"Robot.{name}", getattr(lwa4.Robot, name)
    yield "Sphere.circular", lwa4.Sphere.circular
    yield "Sphere.samples", lwa4.Sphere.samples
    yield "SampledTrajectory", lwa4.SampledTrajectory


def test_random_arguments_give_typed_errors_or_finite_results():
    rng = np.random.default_rng(SEED)
    calls, failures = 0, []
    for label, fn in _targets():
        arity = _arity(fn)
        for _ in range(CALLS_PER_METHOD):
            args = [_value(rng, 7 if rng.random() < 0.8 else 3) for _ in range(arity)]
            calls += 1
            try:
                out = fn(*args)
            except ALLOWED:
                continue
            except BaseException as e:  # noqa: BLE001 - PanicException is a BaseException
                failures.append(f"{label}{tuple(type(a).__name__ for a in args)} raised {type(e).__name__}: {e}")
                continue
            bad = _finite_everywhere(out)
            if bad:
                failures.append(f"{label} returned a non-finite {bad} for {args!r}")
    assert calls >= 2000, calls
    assert not failures, f"{len(failures)} of {calls} calls:\n" + "\n".join(failures[:20])


@pytest.mark.parametrize("n", [3, 7])
def test_from_dh_random_tables(n):
    """Random DH tables (extremes included) build a robot whose results are finite, or
    raise a typed error."""
    rng = np.random.default_rng(SEED + n)
    for _ in range(300):
        dh = rng.normal(size=(n, 4))
        dh[rng.integers(0, n), rng.integers(0, 4)] = rng.choice(EXTREMES)
        try:
            r = lwa4.Robot.from_dh(dh)
            out = (r.jacobian(np.zeros(n)), r.tool_position(rng.normal(size=n)), r.mass_matrix(np.zeros(n)))
        except ALLOWED:
            continue
        assert _finite_everywhere(out) is None, dh
