"""Arm snapshots once per second from two views (x–z and y–z), with the obstacles, the
desired path and the tool trace (thesis Figs. 6.28, 6.32): the stick figure runs through
the recorded link-frame origins O0…O7 and the tool point."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from _common import parse, runs, save, title

args = parse(__doc__, ["obstacle_two"])
for run in runs(args):
    fig, axes = plt.subplots(1, 2, figsize=(10, 5))
    every = max(1, int(round(1.0 / (run.t[1] - run.t[0])))) if len(run) > 1 else 1
    picks = range(0, len(run), every)
    colors = plt.cm.viridis(np.linspace(0, 1, len(picks)))
    for ax, (h, v, hl) in zip(axes, [(0, 2, "x (m)"), (1, 2, "y (m)")]):
        for c, i in zip(colors, picks):
            pts = np.vstack([run.frames[i, :, :3], run.x[i]])
            ax.plot(pts[:, h], pts[:, v], "-o", color=c, ms=2, lw=1.2)
        ax.plot(run.x_d[:, h], run.x_d[:, v], "k--", lw=0.8, label="desired path")
        ax.plot(run.x[:, h], run.x[:, v], "r-", lw=0.8, label="tool")
        for k in range(run.obstacles.shape[1]):
            centre = run.obstacles[:, k]
            r = max(float(run.obstacle_radii[k]), 0.01)
            ax.add_patch(plt.Circle((centre[-1, h], centre[-1, v]), r, color="tab:red", alpha=0.4))
            ax.plot(centre[:, h], centre[:, v], ":", color="tab:red", lw=0.8)
        ax.set_xlabel(hl)
        ax.set_ylabel("z (m)")
        ax.set_aspect("equal")
        ax.grid(True, alpha=0.3)
    axes[0].legend(fontsize=8, loc="lower left")
    clear = run.metrics["min_clearance_m"]
    extra = f", min clearance {clear:.3f} m" if clear is not None else ""
    fig.suptitle(f"{title(run)}{extra}", fontsize=9)
    save(fig, args, f"snapshot_{run.scenario.name}")
