"""Tracking error e = x_d − x per axis, mm (thesis Figs. 6.4, 6.9, ...), one panel per run."""

from __future__ import annotations

import matplotlib.pyplot as plt

from _common import parse, runs, save, title

args = parse(__doc__, ["free_motion", "singularity"])
results = runs(args)
fig, axes = plt.subplots(len(results), 1, figsize=(8, 2.8 * len(results)), sharex=True, squeeze=False)
for ax, run in zip(axes[:, 0], results):
    for i, axis in enumerate("xyz"):
        ax.plot(run.t, 1e3 * run.e[:, i], label=f"e_{axis}")
    ax.set_ylabel("error (mm)")
    ax.set_title(f"{title(run)}: max |e| = {1e3 * run.metrics['max_abs_error_m']['norm']:.3f} mm", fontsize=9)
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper right", fontsize=8)
axes[-1, 0].set_xlabel("t (s)")
save(fig, args, "tracking_error")
