"""Joint torques T1…Tn, N·m (thesis Figs. 6.6, 6.12, ...), one panel per run."""

from __future__ import annotations

import matplotlib.pyplot as plt

from _common import parse, runs, save, title

args = parse(__doc__, ["free_motion", "impact_max"])
results = runs(args)
fig, axes = plt.subplots(len(results), 1, figsize=(8, 2.8 * len(results)), sharex=True, squeeze=False)
for ax, run in zip(axes[:, 0], results):
    for i in range(run.tau.shape[1]):
        ax.plot(run.t, run.tau[:, i], label=f"T{i + 1}")
    peak = run.metrics["max_abs_torque"]["overall"]
    ax.set_title(f"{title(run)}: max |τ| = {peak:.2f} N·m", fontsize=9)
    ax.set_ylabel("τ (N·m)")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper right", fontsize=7, ncol=4)
axes[-1, 0].set_xlabel("t (s)")
save(fig, args, "torques")
