"""Joint torques T1…Tn, N·m (thesis Figs. 6.6, 6.12, ...), one panel per run."""

from __future__ import annotations

from _common import panels, parse

args = parse(__doc__, ["free_motion", "impact_max"])
panels(
    args,
    "torques",
    "τ (N·m)",
    lambda run: ((run.tau[:, i], f"T{i + 1}") for i in range(run.tau.shape[1])),
    lambda run: f"max |τ| = {run.metrics['max_abs_torque']['overall']:.2f} N·m",
    fontsize=7,
    ncol=4,
)
