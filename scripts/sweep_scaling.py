"""Scaling of lwa4.sweep: runs per second on 1 and 2 local workers (rayon) and on a local
Ray instance with the same number of CPUs, and Ray's overhead per run against rayon.

    python scripts/sweep_scaling.py [--runs 48] [--duration 0.5] [--repeats 3]

Each configuration runs the same sweep (free_motion, `--runs` runs of `--duration` s,
K_N over a grid); the repeats are interleaved so that a change of machine load hits every
configuration alike, and the best of the repeats is reported. The load average is printed:
on a shared machine the figures are lower bounds of what the code can do.

Measured 2026-12-15, 2 cores shared with six other engineers' builds (load average 16):

    48 runs of 0.5 s:   rayon 1: 165 runs/s   rayon 2: 170 runs/s   ray 1: 319 runs/s   ray 2: 312 runs/s
    200 runs of 2 ms:   rayon 1: 11980/s      rayon 2: 8090/s       ray 1: 4170/s       ray 2: 3480/s
                        Ray overhead per run (default batching) +0.16 ms at 1 and at 2 workers

At that load the figures measure the scheduler more than the code: the kernel's autogroup
(/proc/sys/kernel/sched_autogroup_enabled = 1) gives each session an equal CPU share, and
Ray's workers run in sessions of their own, so against 16 runnable threads they get more of
the two cores than the driver's rayon threads do (hence "Ray faster than rayon", and 2
workers no faster than 1). The 2-ms runs bound Ray's own cost: 0.16 ms per run, below 0.1 %
of a 20-s thesis run (0.3-0.6 s here). Re-measure on an idle machine for scaling figures.
"""

from __future__ import annotations

import argparse
import os
import time

import lwa4


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=48)
    ap.add_argument("--duration", type=float, default=0.5)
    ap.add_argument("--repeats", type=int, default=3)
    a = ap.parse_args()
    import ray

    spec = {"name": "scaling", "base": "free_motion", "axes": [
        {"path": "controller.gains.kn", "values": [50.0 + k for k in range(a.runs)]},
        {"path": "sim.duration", "values": [a.duration]}]}
    s = lwa4.Sweep(spec)
    best: dict[str, float] = {}
    for _ in range(a.repeats):
        for jobs in (1, 2):
            t = time.perf_counter()
            s.run(jobs=jobs)
            key = f"rayon {jobs}"
            best[key] = min(best.get(key, 1e9), time.perf_counter() - t)
        for cpus in (1, 2):
            ray.init(num_cpus=cpus, include_dashboard=False, logging_level="error")
            # Warm the workers once (process start is a one-off cost, not per run).
            lwa4.sweep(spec, backend="ray", frame=False, batch_size=a.runs)
            t = time.perf_counter()
            lwa4.sweep(spec, backend="ray", frame=False)
            key = f"ray {cpus}"
            best[key] = min(best.get(key, 1e9), time.perf_counter() - t)
            ray.shutdown()
    print(f"{a.runs} runs of {a.duration} s ({int(a.duration * 1000)} RK3 steps each), best of {a.repeats}, "
          f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    for k, v in best.items():
        print(f"{k:<8} {v:7.3f} s  {a.runs / v:7.1f} runs/s")
    for n in (1, 2):
        over = (best[f"ray {n}"] - best[f"rayon {n}"]) / a.runs * 1e3
        print(f"Ray overhead per run at {n} worker(s): {over:+.2f} ms ({best[f'ray {n}'] / best[f'rayon {n}']:.2f}x)")


if __name__ == "__main__":
    main()
