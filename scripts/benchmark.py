"""The redundancy-resolution benchmark: writes docs/benchmark.md and docs/benchmark.csv.

    python scripts/benchmark.py                      # the full suite on this machine's cores
    python scripts/benchmark.py --address auto       # the same suite on a Ray cluster
    python scripts/benchmark.py --quick              # 5 placements, 5-s runs: a smoke run
    python scripts/benchmark.py --parquet t.parquet  # the table as Parquet too (pandas + pyarrow)
    python scripts/benchmark.py --emit DIR           # every sweep as a file `lwa4 sweep` runs

The suite is data, docs/benchmark_suite.json, and this script is its one reader: every arm x
every method (free self-motion and each objective) x N_c = gravity / full x the same random
obstacle placements. Every run tracks the reference trajectory of docs/design.md §5 from the
arm's start configuration, with one sphere placed uniformly in a box centred below the
start tool point; the avoidance method steers away from it, the others ignore it and it is
only measured. Each (arm, method) is one lwa4 sweep; the placements are keyed by the axis
names and the suite's seed, so every arm and method meets the same ones (common random
numbers), and every run is a function of the suite alone: the table is bitwise the same
locally or on Ray (the timing columns aside).

The suite is versioned: its `version` and the first 12 hex digits of its file's SHA-256
are columns of the table and stated in the report, so results of different suites are not
compared by mistake (`compare_suites` refuses two tables of different suites).
"""

from __future__ import annotations

import argparse
import datetime
import hashlib
import json
import math
import os
import platform
import re
import sys
import time
from typing import Any

import lwa4
# The scaling section sweep_scaling.py writes between its markers survives a regeneration.
from sweep_scaling import BEGIN as SCALING_BEGIN, END as SCALING_END

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SUITE = os.path.join(ROOT, "docs", "benchmark_suite.json")


def load_suite(path: str = SUITE) -> dict[str, Any]:
    """The suite of `path`, with `sha` (12 hex digits of the file's SHA-256) added."""
    with open(path, "rb") as f:
        raw = f.read()
    suite = json.loads(raw)
    suite["sha"] = hashlib.sha256(raw).hexdigest()[:12]
    return suite


def sweep_spec(suite: dict, arm: dict, method: dict, placements: int, duration: float) -> dict:
    """The lwa4 sweep of one (arm, method): N_c x `placements` obstacle placements."""
    robot = dict(arm["robot"])
    if "path" in robot:
        robot["path"] = os.path.join(ROOT, robot["path"])
    q0 = [math.radians(d) for d in arm["q0_deg"]]
    p0 = lwa4.Scenario.from_dict({"name": "x", "robot": robot}).build_robot().tool_position(q0)
    ob = suite["obstacle"]
    centre = [float(p0[0]), float(p0[1]), float(p0[2]) - ob["below"]]
    sphere = {"radius": ob["radius"], "motion": {"type": "static", "position": centre}}
    controller = json.loads(json.dumps(suite["controller"]))
    if method.get("avoids"):
        controller["objective"] = {**method["objective"], "spheres": [sphere], "link_radius": ob["link_radius"]}
        at = "controller.objective.spheres.0.motion.position"
    else:
        if method["objective"] is not None:
            controller["objective"] = method["objective"]
        controller["clearance"] = {"spheres": [sphere], "link_radius": ob["link_radius"]}
        at = "controller.clearance.spheres.0.motion.position"
    # A method may put a task stack above its objective (the 6-D pose of the tool) or enforce
    # the arm's hard limits (saturation in the null space); both are controller fields as
    # scenarios spell them.
    # A stack takes its pseudo-inverse policy per level: each task becomes a level of its own
    # with the suite's policy.
    if "limits" in method:
        controller["limits"] = json.loads(json.dumps(method["limits"]))
    if "tasks" in method:
        pinv = controller.pop("pinv")
        controller["tasks"] = [{"tasks": [json.loads(json.dumps(t))], "pinv": pinv} for t in method["tasks"]]
    name = f"{arm['name']}_{method['name']}"
    base = {"name": name, "robot": robot, "q0": q0, "controller": controller,
            "sim": {**suite["sim"], "duration": duration}}
    axes: list[dict] = [{"path": "controller.model", "name": "model", "values": suite["models"]}]
    half = ob["box"] / 2
    for k, c in enumerate("xyz"):
        axes.append({"path": f"{at}.{k}", "name": f"obstacle_{c}",
                     "dist": {"type": "uniform", "low": centre[k] - half, "high": centre[k] + half}})
    return {"name": name, "base": base, "seed": suite["seed"], "samples": placements, "axes": axes}


def specs(suite: dict, placements: int, duration: float) -> list[tuple[str, str, dict]]:
    """(arm, method, sweep) for every arm and method of the suite, in the suite's order."""
    return [(a["name"], m["name"], sweep_spec(suite, a, m, placements, duration))
            for a in suite["arms"] for m in suite["methods"]]


def compare_suites(a, b) -> None:
    """Raises ValueError unless the tables `a` and `b` come from the same suite."""
    key = lambda t: sorted({(v, s) for v, s in zip(t["suite_version"], t["suite_sha"])})  # noqa: E731
    if key(a) != key(b):
        raise ValueError(f"the tables come from different benchmark suites: {key(a)} vs {key(b)}")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="5 placements and 5-s runs instead of the suite's")
    ap.add_argument("--address", help='a Ray cluster address ("auto", "ray://host:10001"): run there')
    ap.add_argument("--suite", default=SUITE, help="the suite file (default docs/benchmark_suite.json)")
    ap.add_argument("--out", default=os.path.join(ROOT, "docs/benchmark.md"), help="the report; the CSV goes beside it")
    ap.add_argument("--parquet", help="also write the table as Parquet here (needs pyarrow)")
    ap.add_argument("--emit", metavar="DIR", help="write every sweep as DIR/<arm>_<method>.json and stop")
    a = ap.parse_args(argv)
    suite = load_suite(a.suite)
    placements, duration = (5, 5.0) if a.quick else (suite["placements"], suite["sim"]["duration"])
    todo = specs(suite, placements, duration)
    if a.emit:
        os.makedirs(a.emit, exist_ok=True)
        for _, _, spec in todo:
            with open(os.path.join(a.emit, spec["name"] + ".json"), "w") as f:
                json.dump(spec, f, indent=1)
        print(f"wrote {len(todo)} sweeps to {a.emit} (lwa4 sweep FILE runs one)", file=sys.stderr)
        return 0
    import pandas as pd

    backend = "ray" if a.address else "local"
    started, load0 = time.time(), os.getloadavg()
    tables = lwa4.sweep_many([s for _, _, s in todo], backend=backend, address=a.address)
    wall = time.time() - started
    for (arm, method, _), t in zip(todo, tables):
        t.insert(0, "suite_version", suite["version"])
        t.insert(1, "suite_sha", suite["sha"])
        t.insert(2, "arm", arm)
        t.insert(3, "method", method)
    table = pd.concat(tables, ignore_index=True)
    csv = os.path.splitext(a.out)[0] + ".csv"
    table.to_csv(csv, index=False)
    if a.parquet:
        table.to_parquet(a.parquet, index=False)
    write_report(table, suite, a, csv, placements, duration, wall, backend, load0)
    print(f"wrote {a.out} and {csv} ({len(table)} runs in {wall:.0f} s)", file=sys.stderr)
    return 0


def write_report(table, suite, a, csv: str, placements: int, duration: float, wall: float, backend: str,
                 load0) -> None:
    ok = table["error"].isna()
    t = table.assign(
        ok=ok,
        success=ok & (table["min_clearance_m"] > 0),
        limits=(table["limit_violations.position.steps"] + table["limit_violations.velocity.steps"]
                + table["limit_violations.effort.steps"]) > 0,
    )
    arms, methods, ob = [x["name"] for x in suite["arms"]], [x["name"] for x in suite["methods"]], suite["obstacle"]
    command = "python scripts/benchmark.py" + (" --quick" if a.quick else "")
    lines = [
        "# The redundancy-resolution benchmark",
        "",
        f"**Suite version {suite['version']}** (`docs/benchmark_suite.json`, SHA-256 `{suite['sha']}…`"
        f"{', the --quick smoke run' if a.quick else ''}): {len(arms)} arms × {len(methods)} methods × "
        f"N_c gravity/full × {placements} random obstacle placements, {duration:g}-s runs at dt = "
        f"{suite['sim']['dt'] * 1e3:g} ms ({len(table)} runs). Regenerate with `{command}` (add `--address ADDR` "
        f"to run on a Ray cluster); the table of every run is [`{os.path.basename(csv)}`]({os.path.basename(csv)}), "
        "whose `suite_version` and `suite_sha` columns say which suite it is: compare only tables of one suite. "
        "The suite is data and this script its one reader: `lwa4` (the CLI) runs any one of its sweeps "
        "(`python scripts/benchmark.py --emit DIR`, then `lwa4 sweep DIR/<arm>_<method>.json`), but has no "
        "`benchmark` command of its own, which would be a second reader and a second report writer.",
        "",
        "Every run tracks the reference trajectory (docs/design.md §5) from the arm's start configuration "
        "with the thesis's gains (k_p = k_v = 100, K_N = 100 I) and the damped pseudo-inverse; one sphere "
        f"(r = {ob['radius'] * 100:g} cm, links as capsules of r = {ob['link_radius'] * 100:g} cm) is placed "
        f"uniformly in a {ob['box']:g} m box centred {ob['below']:g} m below the start tool point, the same "
        "placements for every arm and method. `obstacles` steers away from it; every other method ignores it "
        "and it is only measured. `+hard_limits` enforces the arm's position, velocity and acceleration limits "
        "(saturation in the null space, docs/design.md §13) on the commanded q̈: with N_c = full that is the "
        "plant's q̈ and the limits column must read 0%; with N_c = gravity the neglected Coriolis terms make "
        "the plant's q̈ differ from the command, so the limits hold only up to that difference; `pose+singularity` "
        "holds the tool's start orientation as well as tracking the path (a 6-D pose task, one level, with "
        "singularity avoidance in its null space; its max \\|e\\| is the position error). The arms are those of `models/` (the built-in LWA4 stands for `lwa4.urdf`, "
        "which is the same model; `lwa4d_podest.urdf` and `panda_collision.urdf` are the same arms as "
        "`lwa4d` and `panda`).",
        "",
        "Columns (means over the runs that ran to their end): **max \\|e\\|** the largest tracking error "
        "norm, mm; **objective** the time-averaged objective f (where the method defines one); **limits** the "
        "share of runs that exceed a position, velocity or effort limit; **max \\|τ\\|** the largest torque, "
        "N·m; **drift** the null-space drift ‖q(T) − q(0)‖, rad (the path is closed: what is left is "
        "self-motion not undone); **‖ė_N‖** the time-averaged subtask error (eq. 5.13); **success** the share "
        "of runs with no error and no collision (minimum clearance > 0); **µs/ctrl** the wall time of one "
        "controller evaluation (eq. 5.9 with its subtask; the stage timer), **µs/step** of one RK3 step (three "
        "controller evaluations and the plant), each the run's mean and of the fastest run: a run lasts a few "
        "scheduler time slices, so on a shared machine one preemption multiplies a run's mean (the CSV has "
        "every run's), while no run can be faster than the code.",
        "",
    ]
    head = ("| method | N_c | runs | failed | max \\|e\\| (mm) | objective | limits | max \\|τ\\| (N·m) | drift (rad) "
            "| ‖ė_N‖ | success | µs/ctrl | µs/step |")
    for arm in arms:
        lines += [f"## {arm}", "", head, "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
        for method in methods:
            for model in suite["models"]:
                g = t[(t["arm"] == arm) & (t["method"] == method) & (t["model"] == model)]
                r = g[g["ok"]]

                def m(col, scale=1.0):
                    v = r[col].dropna()
                    return f"{v.mean() * scale:.3g}" if len(v) else "–"

                def best(col):
                    v = r[col].dropna()
                    return f"{v.min():.1f}" if len(v) else "–"

                lim = f"{g['limits'][g['ok']].mean():.0%}" if len(r) else "–"
                lines.append(
                    f"| {method} | {model} | {len(g)} | {int((~g['ok']).sum())} | {m('max_abs_error_m.norm', 1e3)} "
                    f"| {m('objective_mean')} | {lim} | {m('max_abs_torque.overall')} | {m('joint_drift')} "
                    f"| {m('subtask_error_mean')} | {g['success'].mean():.0%} | {best('us_per_control')} "
                    f"| {best('us_per_step')} |"
                )
        lines.append("")
    errors = table[~ok]
    if len(errors):
        lines += ["## Failed runs", "", "| arm | method | N_c | error | runs |", "|---|---|---|---|---|"]
        for (arm, method, model), g in errors.groupby(["arm", "method", "model"], sort=False):
            first = str(g["error"].iloc[0]).replace("|", "\\|")
            lines.append(f"| {arm} | {method} | {model} | {first[:160]} | {len(g)} |")
        lines.append("")
    load1 = os.getloadavg()
    lines += [
        "## Machine",
        "",
        f"{datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M} UTC, {platform.machine()}, "
        f"{os.cpu_count()} cores, backend `{backend}`, lwa4 {lwa4.__version__}, {wall:.0f} s wall for the suite; "
        f"load average {load0[0]:.1f} at the start, {load1[0]:.1f} at the end (a shared machine: the times are "
        "upper bounds).",
        "",
    ]
    text = "\n".join(lines)
    old = open(a.out).read() if os.path.exists(a.out) else ""
    kept = re.search(re.escape(SCALING_BEGIN) + ".*?" + re.escape(SCALING_END), old, re.S)
    if kept:
        text += "\n" + kept.group(0) + "\n"
    with open(a.out, "w") as f:
        f.write(text)


if __name__ == "__main__":
    sys.exit(main())
