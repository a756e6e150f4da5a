"""pytest hooks and shared fixtures: the table of largest errors against the oracles,
printed at the end; the ``lwa4`` binary for the CLI tests (``lwa4_bin``); SIGINT
delivered to the processes the Ctrl-C tests start, however the suite was launched.

Every oracle comparison calls ``pin_models.record(model, quantity, err)``; the summary lists
the largest relative error per (model, quantity), so a report can quote measured numbers
rather than the tolerance.
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[3]

# A shell without job control starts a background job with SIGINT ignored, and an ignored
# signal stays ignored across exec: every Python and `lwa4` process the Ctrl-C tests start
# would then never see the interrupt they send (test_robust.py, the battery's ctrl_c
# cases). A handler of our own is reset to the default in a child, so one here is enough.
if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)


@pytest.fixture(scope="session")
def lwa4_bin() -> Path:
    """The debug ``lwa4`` binary of this checkout, built once per test run (cargo is
    needed; ``CARGO_TARGET_DIR`` is honoured), for the tests that drive the CLI."""
    cargo = shutil.which("cargo")
    assert cargo is not None, "cargo is needed to build the lwa4 binary for this test"
    subprocess.run([cargo, "build", "--quiet", "--bin", "lwa4"], cwd=ROOT, check=True)
    target = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    exe = target / "debug" / ("lwa4.exe" if os.name == "nt" else "lwa4")
    assert exe.is_file(), exe
    return exe


def pytest_terminal_summary(terminalreporter):
    import sys

    # Only if the oracle tests ran (importing pinocchio here would fail where it is missing).
    pin_models = sys.modules.get("pin_models")
    if pin_models is None or not pin_models.MAX_ERR:
        return
    errs = pin_models.MAX_ERR
    tr = terminalreporter
    tr.section("largest relative errors against the oracles")
    models = sorted({m for m, _ in errs})
    quantities = sorted({q for _, q in errs}, key=lambda q: (q.startswith("fd "), q))
    width = max(len(q) for q in quantities)
    tr.write_line(f"{'quantity':<{width}}  " + "  ".join(f"{m:>12}" for m in models))
    for q in quantities:
        cells = [f"{errs[(m, q)]:>12.2e}" if (m, q) in errs else f"{'-':>12}" for m in models]
        tr.write_line(f"{q:<{width}}  " + "  ".join(cells))
