"""The subtask's objective: uᵀ J Jᵀ u (thesis eq. 5.34) for the impact runs against free
motion, and each run's own objective f(q, t) where it has one (thesis Figs. 6.20, 6.24)."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from _common import parse, runs, save

args = parse(__doc__, ["free_motion", "impact_max", "impact_min"])
results = runs(args)
fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
for run in results:
    a1.plot(run.t, run.impact_index, label=f"{run.scenario.name} (mean {run.metrics['impact_index_mean']:.4f})")
    if np.any(np.isfinite(run.objective)):
        a2.plot(run.t, run.objective, label=f"{run.scenario.name}: {run.info['objective_label']}")
a1.set_ylabel("uᵀ J Jᵀ u (m²)")
a1.set_title("Task-compatibility index along u = (1, 0, 0)")
a2.set_ylabel("f(q, t)")
a2.set_xlabel("t (s)")
a2.set_title("Objective value")
for a in (a1, a2):
    a.grid(True, alpha=0.3)
    a.legend(fontsize=8)
save(fig, args, "objective")
