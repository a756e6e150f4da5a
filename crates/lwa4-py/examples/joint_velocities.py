"""Joint velocities q̇_i, rad/s (thesis Figs. 6.5, 6.11, ...), one panel per run."""

from __future__ import annotations

from _common import joints, panels, parse

args = parse(__doc__, ["free_motion", "joint_motion_min"])
caption = lambda run: f"max ‖q̇‖ = {run.metrics['max_joint_speed']['overall']:.3f} rad/s"  # noqa: E731
panels(args, "joint_velocities", "q̇ (rad/s)", lambda run: joints(run.qd, "q̇"), caption, fontsize=7, ncol=4)
