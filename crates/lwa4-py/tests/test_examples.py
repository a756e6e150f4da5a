"""The example scripts (``crates/lwa4-py/examples``) run and write their PNG figures.

Each runs as a user would (``python examples/NAME.py``), with a short ``--duration`` and
``MPLBACKEND=Agg``, in a subprocess.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("matplotlib", reason="matplotlib is in requirements-test.txt")

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
SCRIPTS = sorted(p for p in EXAMPLES.glob("*.py") if not p.name.startswith("_"))


def test_one_example_per_figure_type():
    names = {p.stem for p in SCRIPTS}
    assert names == {"tracking_error", "joint_velocities", "torques", "manipulability", "objective", "subtask_error", "snapshot"}


@pytest.mark.parametrize("script", SCRIPTS, ids=lambda p: p.stem)
def test_example_writes_its_figure(script, tmp_path):
    env = {**os.environ, "MPLBACKEND": "Agg", "MPLCONFIGDIR": str(tmp_path / "mpl")}
    out = tmp_path / "figs"
    done = subprocess.run(
        [sys.executable, str(script), "--duration", "1.5", "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=300,
        env=env,
        cwd=tmp_path,
    )
    assert done.returncode == 0, done.stderr
    written = [Path(line) for line in done.stdout.split()]
    assert written and all(p.exists() and p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for p in written)
    assert {p.parent for p in written} == {out}
