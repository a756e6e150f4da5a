"""Manipulability √det(J Jᵀ) of several runs on one axis: singularity avoidance keeps it
up where free motion lets it fall near full stretch (thesis Fig. 6.15)."""

from __future__ import annotations

import matplotlib.pyplot as plt

from _common import parse, runs, save

args = parse(__doc__, ["free_motion", "singularity"])
results = runs(args)
fig, ax = plt.subplots(figsize=(8, 3.5))
for run in results:
    m = run.metrics
    ax.plot(run.t, run.manipulability, label=f"{run.scenario.name} (min {m['manipulability_min']:.4f})")
ax.set_xlabel("t (s)")
ax.set_ylabel("w = √det(J Jᵀ) (m³)")
ax.set_title("Manipulability")
ax.grid(True, alpha=0.3)
ax.legend()
save(fig, args, "manipulability")
