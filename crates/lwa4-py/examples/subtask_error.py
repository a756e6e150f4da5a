"""Subtask error ‖ė_N‖ = ‖P (g − q̇)‖ (thesis eq. 5.13), rad/s, of several runs."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from _common import parse, runs, save

args = parse(__doc__, ["joint_motion_min", "singularity", "impact_max"])
results = runs(args)
fig, ax = plt.subplots(figsize=(8, 3.5))
for run in results:
    ax.semilogy(run.t, np.maximum(np.linalg.norm(run.e_n, axis=1), 1e-12), label=run.scenario.name)
ax.set_xlabel("t (s)")
ax.set_ylabel("‖ė_N‖ (rad/s)")
ax.set_title("Subtask error")
ax.grid(True, which="both", alpha=0.3)
ax.legend()
save(fig, args, "subtask_error")
