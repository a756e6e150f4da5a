"""Joint velocities q̇_i, rad/s (thesis Figs. 6.5, 6.11, ...), one panel per run."""

from __future__ import annotations

import matplotlib.pyplot as plt

from _common import parse, runs, save, title

args = parse(__doc__, ["free_motion", "joint_motion_min"])
results = runs(args)
fig, axes = plt.subplots(len(results), 1, figsize=(8, 2.8 * len(results)), sharex=True, squeeze=False)
for ax, run in zip(axes[:, 0], results):
    for i in range(run.qd.shape[1]):
        ax.plot(run.t, run.qd[:, i], label=f"q̇{i + 1}")
    speed = run.metrics["max_joint_speed"]["overall"]
    ax.set_title(f"{title(run)}: max ‖q̇‖ = {speed:.3f} rad/s", fontsize=9)
    ax.set_ylabel("q̇ (rad/s)")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper right", fontsize=7, ncol=4)
axes[-1, 0].set_xlabel("t (s)")
save(fig, args, "joint_velocities")
