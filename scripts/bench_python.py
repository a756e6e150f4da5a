#!/usr/bin/env python3
"""Python-side timing of lwa4 against Pinocchio, side by side, on the built-in LWA4.

    .venv/bin/python scripts/bench_python.py            # after bash scripts/test.sh
    .venv/bin/python scripts/bench_python.py --n 10000 --repeat 7

Both libraries compute the same robot: lwa4's ``Robot.lwa4()`` and Pinocchio's model of
``models/lwa4.urdf`` (or ``Robot.lwa4().to_urdf()`` if that file is missing). Per-call
figures are the best of ``--repeat`` runs of many calls, in µs per call, including each
library's Python overhead (argument conversion, result allocation). The batch figures
compare one ``*_batch`` call on an (N, 7) array (GIL released, all cores) with a Python
loop calling Pinocchio (and lwa4's per-call method) N times.
"""

from __future__ import annotations

import argparse
import os
import platform
import tempfile
import timeit
from pathlib import Path

import numpy as np
import pinocchio as pin

import lwa4

ROOT = Path(__file__).resolve().parents[1]


def pin_model() -> tuple[pin.Model, str]:
    path = ROOT / "models" / "lwa4.urdf"
    if not path.exists():
        tmp = Path(tempfile.mkdtemp()) / "lwa4.urdf"
        tmp.write_text(lwa4.Robot.lwa4().to_urdf())
        path = tmp
    return pin.buildModelFromUrdf(str(path)), str(path)


def best(fn, number: int, repeat: int) -> float:
    """Best time per call of ``fn()``, seconds."""
    return min(timeit.repeat(fn, number=number, repeat=repeat)) / number


def cpu_name() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown CPU"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=10_000, help="batch size N (default 10000)")
    ap.add_argument("--calls", type=int, default=20_000, help="calls per per-call timing run")
    ap.add_argument("--repeat", type=int, default=7, help="timing runs; the best is kept")
    args = ap.parse_args()

    r = lwa4.Robot.lwa4()
    model, path = pin_model()
    data = model.createData()
    tool = model.getFrameId("tool")
    lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    rng = np.random.default_rng(0)
    q, qd, qdd = rng.uniform(-2, 2, (3, 7))

    # Both compute the same numbers (the tests check this to 1e-10; here a sanity check).
    assert np.allclose(r.rnea(q, qd, qdd), pin.rnea(model, data, q, qd, qdd), rtol=0, atol=1e-10)
    assert np.allclose(r.jacobian(q), pin.computeFrameJacobian(model, data, q, tool, lwa), rtol=0, atol=1e-12)

    print(f"lwa4 {lwa4.__version__} vs pinocchio {pin.__version__}, numpy {np.__version__}, Python {platform.python_version()}")
    print(f"{cpu_name()}, {os.cpu_count()} cores; Pinocchio model from {path}")
    print()

    per_call = [
        ("rnea", lambda: r.rnea(q, qd, qdd), lambda: pin.rnea(model, data, q, qd, qdd)),
        ("crba / mass_matrix", lambda: r.mass_matrix(q), lambda: pin.crba(model, data, q)),
        (
            "frame Jacobian (LWA)",
            lambda: r.jacobian(q),
            lambda: pin.computeFrameJacobian(model, data, q, tool, lwa),
        ),
        ("gravity", lambda: r.gravity(q), lambda: pin.computeGeneralizedGravity(model, data, q)),
        (
            "tool position (FK)",
            lambda: r.tool_position(q),
            lambda: (pin.framesForwardKinematics(model, data, q), data.oMf[tool].translation.copy()),
        ),
        ("forward dynamics / aba", lambda: r.forward_dynamics(q, qd, qdd), lambda: pin.aba(model, data, q, qd, qdd)),
    ]
    print(f"Per call, from Python (µs, best of {args.repeat} x {args.calls} calls)")
    print(f"{'':24}{'lwa4':>10}{'pinocchio':>12}{'pin / lwa4':>13}")
    for name, ours, theirs in per_call:
        a = best(ours, args.calls, args.repeat) * 1e6
        b = best(theirs, args.calls, args.repeat) * 1e6
        print(f"{name:24}{a:>10.2f}{b:>12.2f}{b / a:>12.1f}x")
    print()

    n = args.n
    qs, qds, qdds = rng.uniform(-2, 2, (3, n, 7))
    rows = list(zip(qs, qds, qdds))

    def loop_pin_rnea():
        for a, b, c in rows:
            pin.rnea(model, data, a, b, c)

    def loop_pin_crba():
        for a, _, _ in rows:
            pin.crba(model, data, a)

    def loop_pin_jac():
        for a, _, _ in rows:
            pin.computeFrameJacobian(model, data, a, tool, lwa)

    def loop_lwa4_rnea():
        for a, b, c in rows:
            r.rnea(a, b, c)

    def loop_lwa4_crba():
        for a, _, _ in rows:
            r.mass_matrix(a)

    def loop_lwa4_jac():
        for a, _, _ in rows:
            r.jacobian(a)

    batch = [
        ("rnea", lambda: r.rnea_batch(qs, qds, qdds), loop_pin_rnea, loop_lwa4_rnea),
        ("crba / mass_matrix", lambda: r.mass_matrix_batch(qs), loop_pin_crba, loop_lwa4_crba),
        ("frame Jacobian (LWA)", lambda: r.jacobian_batch(qs), loop_pin_jac, loop_lwa4_jac),
    ]
    reps = args.repeat
    print(f"Batch of N = {n} (ms per batch, best of {reps})")
    print(f"{'':24}{'lwa4 *_batch':>14}{'pin loop':>11}{'lwa4 loop':>11}{'pin loop / batch':>18}")
    for name, ours, pin_loop, our_loop in batch:
        a = best(ours, 1, reps) * 1e3
        b = best(pin_loop, 1, reps) * 1e3
        c = best(our_loop, 1, reps) * 1e3
        print(f"{name:24}{a:>14.2f}{b:>11.2f}{c:>11.2f}{b / a:>17.1f}x")


if __name__ == "__main__":
    main()
