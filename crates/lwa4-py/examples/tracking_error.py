"""Tracking error e = x_d − x per axis, mm (thesis Figs. 6.4, 6.9, ...), one panel per run."""

from __future__ import annotations

from _common import panels, parse

args = parse(__doc__, ["free_motion", "singularity"])
lines = lambda run: ((1e3 * run.e[:, i], f"e_{axis}") for i, axis in enumerate("xyz"))  # noqa: E731
caption = lambda run: f"max |e| = {1e3 * run.metrics['max_abs_error_m']['norm']:.3f} mm"  # noqa: E731
panels(args, "tracking_error", "error (mm)", lines, caption, fontsize=8)
