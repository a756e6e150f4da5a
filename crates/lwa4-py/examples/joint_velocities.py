"""Joint velocities q̇_i, rad/s (thesis Figs. 6.5, 6.11, ...), one panel per run."""

from __future__ import annotations

from _common import panels, parse

args = parse(__doc__, ["free_motion", "joint_motion_min"])
panels(
    args,
    "joint_velocities",
    "q̇ (rad/s)",
    lambda run: ((run.qd[:, i], f"q̇{i + 1}") for i in range(run.qd.shape[1])),
    lambda run: f"max ‖q̇‖ = {run.metrics['max_joint_speed']['overall']:.3f} rad/s",
    fontsize=7,
    ncol=4,
)
