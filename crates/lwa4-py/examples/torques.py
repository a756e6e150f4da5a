"""Joint torques T1…Tn, N·m (thesis Figs. 6.6, 6.12, ...), one panel per run."""

from __future__ import annotations

from _common import joints, panels, parse

args = parse(__doc__, ["free_motion", "impact_max"])
caption = lambda run: f"max |τ| = {run.metrics['max_abs_torque']['overall']:.2f} N·m"  # noqa: E731
panels(args, "torques", "τ (N·m)", lambda run: joints(run.tau, "T"), caption, fontsize=7, ncol=4)
