"""The redundancy-resolution benchmark: writes docs/benchmark.md (one command).

    python scripts/benchmark.py                      # the full suite, this machine's cores
    python scripts/benchmark.py --quick              # 5 placements, 5 s runs: a smoke run
    python scripts/benchmark.py --address auto       # the same suite on a Ray cluster

A fixed, versioned suite (SUITE_VERSION): every arm (the built-in LWA4, the SCHUNK LWA4D and
the Franka Panda of models/) x every method (free self-motion and each objective) x N_c =
gravity / full x the same random obstacle placements (100; --quick 5). Every run tracks the
reference trajectory of docs/design.md §5 from the arm's start configuration, with one
sphere (r = 5 cm) placed uniformly in a 0.5 m box centred 0.25 m below the start tool point;
the avoidance method steers away from it (surface-of-influence law), the others ignore it
and it is only measured. Each configuration is one lwa4.Sweep; the draws are keyed by the
axis names, so every method and arm meets the same placements (common random numbers).
"""

from __future__ import annotations

import argparse
import datetime
import os
import platform
import sys
import time

import numpy as np

import lwa4

SUITE_VERSION = 1
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

ARMS = {
    "lwa4": ({"type": "lwa4"}, list(lwa4.LWA4_Q0)),
    "lwa4d": ({"type": "urdf", "path": os.path.join(ROOT, "models/lwa4d/lwa4d.urdf")}, list(lwa4.LWA4_Q0)),
    "panda": (
        {"type": "urdf", "path": os.path.join(ROOT, "models/panda/panda.urdf"), "tip": "panda_hand_tcp"},
        [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785],
    ),
}

# The methods: the subtask objective (None: free self-motion, θ̈_N = 0).
METHODS = {
    "free_motion": None,
    "joint_motion": {"type": "joint_motion", "k": 50.0},
    "singularity": {"type": "singularity", "k": 50.0},
    "impact_max": {"type": "impact_force", "k": 30.0, "maximize": True},
    "impact_min": {"type": "impact_force", "k": 100.0, "maximize": False},
    "joint_limits": {"type": "joint_limits", "k": 1.0},
    "potential_energy": {"type": "potential_energy", "k": 1.0},
    "obstacles": "obstacles",
}

RADIUS = 0.05
LINK_RADIUS = 0.04


def sweep_spec(arm: str, method: str, samples: int, duration: float) -> dict:
    robot, q0 = ARMS[arm]
    p0 = lwa4.Scenario.from_dict({"name": "x", "robot": robot}).build_robot().tool_position(q0)
    centre = [float(p0[0]), float(p0[1]), float(p0[2]) - 0.25]
    sphere = {"radius": RADIUS, "motion": {"type": "static", "position": centre}}
    objective = METHODS[method]
    controller: dict = {"pinv": {"type": "damped"}}
    if objective == "obstacles":
        controller["objective"] = {
            "type": "obstacles", "spheres": [sphere], "vm": 5.0,
            "law": {"type": "soi", "influence": 0.2, "safety": 0.02}, "link_radius": LINK_RADIUS,
        }
        at = "controller.objective.spheres.0.motion.position"
    else:
        if objective is not None:
            controller["objective"] = objective
        controller["clearance"] = {"spheres": [sphere], "link_radius": LINK_RADIUS}
        at = "controller.clearance.spheres.0.motion.position"
    base = {"name": f"{arm}_{method}", "robot": robot, "q0": q0, "controller": controller,
            "sim": {"duration": duration}}
    axes = [{"path": "controller.model", "name": "model", "values": ["gravity", "full"]}]
    for k, c in enumerate("xyz"):
        axes.append({"path": f"{at}.{k}", "name": f"obstacle_{c}",
                     "dist": {"type": "uniform", "low": centre[k] - 0.25, "high": centre[k] + 0.25}})
    return {"name": f"{arm}_{method}", "base": base, "seed": SUITE_VERSION, "samples": samples, "axes": axes}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="5 placements and 5-s runs instead of 100 and 20 s")
    ap.add_argument("--address", help="a Ray cluster address (\"auto\", \"ray://host:10001\"): run there")
    ap.add_argument("--out", default=os.path.join(ROOT, "docs/benchmark.md"))
    a = ap.parse_args(argv)
    samples, duration = (5, 5.0) if a.quick else (100, 20.0)
    backend = "ray" if a.address else "local"
    import pandas as pd

    tables = []
    started = time.time()
    for arm in ARMS:
        for method in METHODS:
            t = lwa4.sweep(sweep_spec(arm, method, samples, duration), backend=backend, address=a.address)
            t.insert(0, "arm", arm)
            t.insert(1, "method", method)
            tables.append(t)
            print(f"{arm:<6} {method:<17} {len(t)} runs  {time.time() - started:7.1f} s", file=sys.stderr)
    table = pd.concat(tables, ignore_index=True)
    wall = time.time() - started
    csv = os.path.splitext(a.out)[0] + ".csv"
    table.to_csv(csv, index=False)
    write_report(table, a.out, csv, samples, duration, wall, backend)
    print(f"wrote {a.out} and {csv} ({len(table)} runs in {wall:.0f} s)", file=sys.stderr)
    return 0


def write_report(table, out: str, csv: str, samples: int, duration: float, wall: float, backend: str) -> None:
    ok = table["error"].isna()
    t = table.assign(
        ok=ok,
        success=ok & (table["min_clearance_m"] > 0),
        limits=(table["limit_violations.position.steps"] + table["limit_violations.velocity.steps"]
                + table["limit_violations.effort.steps"]) > 0,
    )
    lines = [
        "# The redundancy-resolution benchmark",
        "",
        f"Suite version {SUITE_VERSION}: {len(ARMS)} arms × {len(METHODS)} methods × N_c gravity/full × "
        f"{samples} random obstacle placements, {duration:g}-s runs ({len(table)} runs). Regenerate with "
        f"`python scripts/benchmark.py{' --quick' if samples < 100 else ''}` (add `--address ADDR` to run on a "
        "Ray cluster); the table of every run is "
        f"[`{os.path.basename(csv)}`]({os.path.basename(csv)}).",
        "",
        "Every run tracks the reference trajectory (docs/design.md §5) from the arm's start configuration "
        "with the thesis's gains (k_p = k_v = 100, K_N = 100 I) and the damped pseudo-inverse; one sphere "
        f"(r = {RADIUS * 100:g} cm, links as capsules of r = {LINK_RADIUS * 100:g} cm) is placed uniformly in a "
        "0.5 m box centred 0.25 m below the start tool point, the same placements for every arm and method. "
        "`obstacles` steers away from it; every other method ignores it and it is only measured.",
        "",
        "Columns (means over the runs that ran to their end): **max |e|** the largest tracking error norm, mm; "
        "**objective** the time-averaged objective f (where it is defined); **limits** the share of runs "
        "that exceed a position, velocity or effort limit; **max |τ|** the largest torque, N·m; "
        "**‖ė_N‖** the time-averaged subtask error norm (eq. 5.13; the null-space drift for free motion is "
        "its ‖q̇‖ instead, column **max ‖q̇‖**); **success** the share of runs with no error and no collision "
        "(minimum clearance > 0); **µs/step** the median wall time of one RK3 step (three controller "
        "evaluations and the plant), on this machine.",
        "",
    ]
    for arm in ARMS:
        lines += [f"## {arm}", "",
                  "| method | N_c | runs | failed | max \\|e\\| (mm) | objective | limits | max \\|τ\\| | ‖ė_N‖ | max ‖q̇‖ | success | µs/step |",
                  "|---|---|---|---|---|---|---|---|---|---|---|---|"]
        for method in METHODS:
            for model in ("gravity", "full"):
                g = t[(t["arm"] == arm) & (t["method"] == method) & (t["model"] == model)]
                r = g[g["ok"]]

                def m(col, scale=1.0, fmt="{:.3g}"):
                    v = r[col].dropna()
                    return fmt.format(v.mean() * scale) if len(v) else "–"

                lines.append(
                    f"| {method} | {model} | {len(g)} | {int((~g['ok']).sum())} | {m('max_abs_error_m.norm', 1e3)} "
                    f"| {m('objective_mean')} | {g['limits'][g['ok']].mean():.0%} | {m('max_abs_torque.overall')} "
                    f"| {m('subtask_error_mean')} | {m('max_joint_speed.overall')} | {g['success'].mean():.0%} "
                    f"| {np.nanmedian(r['us_per_step']) if len(r) else float('nan'):.1f} |"
                )
        lines.append("")
    errors = table[~ok]
    if len(errors):
        lines += ["## Failed runs", "", "| arm | method | N_c | error (first of its kind) | runs |", "|---|---|---|---|---|"]
        for (arm, method, model, err), g in errors.groupby(["arm", "method", "model", "error"]):
            lines.append(f"| {arm} | {method} | {model} | {err} | {len(g)} |")
        lines.append("")
    load = os.getloadavg()
    lines += [
        "## Machine",
        "",
        f"{datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M} UTC, {platform.machine()}, "
        f"{os.cpu_count()} cores, backend `{backend}`, load average {load[0]:.1f} (shared machine: µs/step "
        f"is an upper bound), {wall:.0f} s wall for the suite.",
        "",
    ]
    with open(out, "w") as f:
        f.write("\n".join(lines))


if __name__ == "__main__":
    sys.exit(main())
