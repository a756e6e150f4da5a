#!/usr/bin/env python3
"""Python-side cost of the controller and simulation bindings (not a test; prints figures).

    .venv/bin/python crates/lwa4-py/benches/bench_controller.py       # after scripts/test.sh

- ``Controller.step`` (torque + the diagnostics dict), ``Controller.torque`` (torque only)
  and ``Controller.torque_batch`` per row, best of ``--repeat`` runs, µs per call; next to
  them the same step in Rust (criterion, ``cargo bench --bench control``), so the
  difference is the binding's overhead: argument conversion, output arrays, the dict;
- ``lwa4.run`` of every built-in 20-s scenario (wall time from Python, and the run's own
  ``metrics["wall_time_s"]``) and ``lwa4.run_many`` of all eight at once.
"""

from __future__ import annotations

import argparse
import os
import time
import timeit

import numpy as np

import lwa4
from lwa4 import objectives as ob


def best(fn, number: int, repeat: int) -> float:
    return min(timeit.repeat(fn, number=number, repeat=repeat)) / number


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--calls", type=int, default=20_000)
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--duration", type=float, default=20.0)
    args = ap.parse_args()

    r = lwa4.Robot.lwa4()
    traj = lwa4.ReferenceTrajectory(r)
    q = np.array(lwa4.LWA4_Q0) + 0.1
    qd = np.full(7, 0.2)
    spheres = [lwa4.Sphere([0.15, 0.15, 0.55]), lwa4.Sphere([-0.05, -0.15, 0.65])]
    cases = {
        "free motion": None,
        "joint motion": ob.JointMotion(),
        "singularity": ob.Singularity(50),
        "impact max": ob.ImpactForce(30),
        "obstacles (2)": ob.Obstacles(spheres, vm=30),
    }
    print(f"lwa4 {lwa4.__version__}, {os.cpu_count()} cores; µs per call, best of {args.repeat}")
    print(f"{'objective':<14} {'step':>8} {'torque':>8} {'batch/row':>10}")
    n = 10_000
    ts = np.full(n, 1.0)
    qs = np.tile(q, (n, 1))
    qds = np.tile(qd, (n, 1))
    for name, o in cases.items():
        c = lwa4.Controller(r, traj, objective=o)
        step = best(lambda: c.step(1.0, q, qd), args.calls, args.repeat)
        torque = best(lambda: c.torque(1.0, q, qd), args.calls, args.repeat)
        batch = best(lambda: c.torque_batch(ts, qs, qds), 3, args.repeat) / n
        print(f"{name:<14} {1e6 * step:>8.2f} {1e6 * torque:>8.2f} {1e6 * batch:>10.3f}")
    noop = best(lambda: r.tool_position(q), args.calls, args.repeat)
    print(f"(for scale: Robot.tool_position {1e6 * noop:.2f} µs)")

    print(f"\nlwa4.run, {args.duration:g} s at 1 ms (RK3, control at every stage): wall s from Python / run's own")
    total = 0.0
    for name in lwa4.scenarios():
        t0 = time.perf_counter()
        run = lwa4.run(name, duration=args.duration)
        dt = time.perf_counter() - t0
        total += dt
        print(f"  {name:<18} {dt:7.3f} / {run.metrics['wall_time_s']:.3f}")
    t0 = time.perf_counter()
    lwa4.run_many(lwa4.scenarios(), duration=args.duration)
    many = time.perf_counter() - t0
    print(f"  sequential total {total:.3f} s; run_many of all eight {many:.3f} s")


if __name__ == "__main__":
    main()
