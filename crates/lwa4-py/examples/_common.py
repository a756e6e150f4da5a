"""Shared command line and figure helpers of the example scripts (not an example itself).

Every example runs one or more scenarios with ``lwa4.run_many`` (parallel, GIL released),
draws one thesis-style figure with matplotlib and saves it as a PNG:

    python crates/lwa4-py/examples/manipulability.py               # 20 s runs, out/python/
    python crates/lwa4-py/examples/manipulability.py --duration 5 --out /tmp/figs
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

import matplotlib

if "MPLBACKEND" not in os.environ:
    matplotlib.use("Agg")  # files only; set MPLBACKEND to show windows instead

import matplotlib.pyplot as plt  # noqa: E402

import lwa4  # noqa: E402


def parse(description: str, default_scenarios: list[str]) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=description)
    p.add_argument("scenarios", nargs="*", default=default_scenarios, help=f"scenario names (default: {' '.join(default_scenarios)})")
    p.add_argument("--duration", type=float, default=20.0, help="simulated time, s (default 20, the thesis's runs)")
    p.add_argument("--dt", type=float, default=1e-3, help="integration step, s (default 1 ms)")
    p.add_argument("--out", type=Path, default=Path("out") / "python", help="output directory (default out/python)")
    return p.parse_args()


def runs(args: argparse.Namespace) -> list[lwa4.Run]:
    return lwa4.run_many(args.scenarios, duration=args.duration, dt=args.dt)


def title(run: lwa4.Run) -> str:
    return run.scenario.description or run.scenario.name


def save(fig: plt.Figure, args: argparse.Namespace, name: str) -> Path:
    args.out.mkdir(parents=True, exist_ok=True)
    path = args.out / f"{name}.png"
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    print(path)
    return path


def joints(values, symbol: str):
    """The ``lines`` of a per-joint series ``values`` (N, n): ``(column, f"{symbol}{i + 1}")``."""
    return ((values[:, i], f"{symbol}{i + 1}") for i in range(values.shape[1]))


def panels(args: argparse.Namespace, name: str, ylabel: str, lines, caption, **legend) -> Path:
    """The one-panel-per-run figure (thesis Figs. 6.4–6.6, ...): every ``(y, label)`` of
    ``lines(run)`` against ``run.t``, the panel titled with the run and ``caption(run)``;
    ``legend`` goes to ``ax.legend`` (upper right). Saved as ``name``."""
    results = runs(args)
    fig, axes = plt.subplots(len(results), 1, figsize=(8, 2.8 * len(results)), sharex=True, squeeze=False)
    for ax, run in zip(axes[:, 0], results):
        for y, label in lines(run):
            ax.plot(run.t, y, label=label)
        ax.set_title(f"{title(run)}: {caption(run)}", fontsize=9)
        ax.set_ylabel(ylabel)
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", **legend)
    axes[-1, 0].set_xlabel("t (s)")
    return save(fig, args, name)
