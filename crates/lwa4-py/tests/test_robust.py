"""Inputs that used to crash, hang or abort the interpreter: each case runs in its own
Python process with a timeout (and, where it matters, a memory limit), so a crash or a
hang fails the test instead of killing the test run.

- a URDF nested 12000 elements deep: ``lwa4.UrdfError`` (was SIGSEGV);
- batch outputs of 33.6 GB, and outputs a memory limit refuses: ``MemoryError`` (was an abort);
- a run whose 7.8 GB recording a memory limit refuses: ``MemoryError`` (was an abort);
- a ``bs23`` max_step of 1e-300 or 1e-11, a zero-order hold of 1e-11 s: ``lwa4.ScenarioError``
  at once (was a hang);
- Ctrl-C (SIGINT) during ``lwa4.run``, ``lwa4.run_many``, a large batch: ``KeyboardInterrupt``
  promptly (was ignored until the call ended).
"""

from __future__ import annotations

import subprocess
import sys
import textwrap

import pytest

PRELUDE = """
import os, resource, signal, sys, threading, time
import numpy as np
import lwa4

def limit_memory(gb):
    b = int(gb * 2**30)
    resource.setrlimit(resource.RLIMIT_AS, (b, b))

def expect(exc, f, *args, **kwargs):
    try:
        f(*args, **kwargs)
    except exc as e:
        print("raised", type(e).__name__, str(e).splitlines()[0] if str(e) else "")
        return e
    raise SystemExit(f"expected {exc.__name__}, nothing raised")

def interrupt_after(seconds):
    started = {}
    def fire():
        started["t"] = time.monotonic()
        os.kill(os.getpid(), signal.SIGINT)
    threading.Timer(seconds, fire).start()
    return started
"""


def run_case(body: str, timeout: float = 60) -> str:
    """Runs PRELUDE + body in a fresh interpreter; fails on a crash, a hang or a non-zero exit."""
    code = PRELUDE + textwrap.dedent(body)
    try:
        p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        pytest.fail(f"hung for {timeout} s:\n{body}")
    assert p.returncode == 0, f"exit {p.returncode}\nstdout: {p.stdout}\nstderr: {p.stderr}"
    return p.stdout


def test_deeply_nested_urdf_is_an_urdf_error():
    out = run_case(
        """
        deep = '<robot name="r"><link name="a">' + '<foo>' * 12000 + '</foo>' * 12000 + '</link></robot>'
        e = expect(lwa4.UrdfError, lwa4.Robot.from_urdf_string, deep)
        assert "nest more than 256" in str(e), e
        """
    )
    assert "raised UrdfError" in out


def test_batch_outputs_too_large_raise_memory_error():
    out = run_case(
        """
        r = lwa4.Robot.lwa4()
        q0 = np.array(lwa4.LWA4_Q0)
        # 33.6 GB of output from a 56-byte view: above the 8 GiB limit, refused before any copy.
        e = expect(MemoryError, r.jacobian_batch, np.broadcast_to(q0, (100_000_000, 7)))
        assert "33600000000 bytes" in str(e), e
        # Below the limit but above what the process may have: the allocation fails, typed.
        limit_memory(2.0)
        expect(MemoryError, r.jacobian_batch, np.broadcast_to(q0, (10_000_000, 7)))
        expect(MemoryError, r.mass_matrix_batch, np.broadcast_to(q0, (10_000_000, 7)))
        # The process is still fine afterwards.
        assert r.jacobian_batch(np.broadcast_to(q0, (3, 7))).shape == (3, 6, 7)
        """
    )
    assert out.count("raised MemoryError") == 3


def test_a_recording_the_memory_limit_refuses_raises_memory_error():
    out = run_case(
        """
        limit_memory(3.0)
        e = expect(MemoryError, lwa4.run, "free_motion", duration=1e9, dt=10, record_interval=100)
        assert "recording of 10000002 samples" in str(e), e
        """
    )
    assert "raised MemoryError" in out


@pytest.mark.parametrize(
    "sim",
    [
        {"integrator": "bs23", "max_step": 1e-300},
        {"integrator": "bs23", "max_step": 1e-11},
        {"integrator": "bs23", "control": {"type": "zoh", "period": 1e-11}},
    ],
)
def test_runs_that_would_never_end_are_rejected(sim):
    out = run_case(
        f"""
        t = time.monotonic()
        e = expect(lwa4.ScenarioError, lwa4.run, {{"name": "x", "sim": {sim!r}}})
        assert "10⁸" in str(e), e
        assert time.monotonic() - t < 5
        """,
        timeout=30,
    )
    assert "raised ScenarioError" in out


@pytest.mark.parametrize(
    "call",
    [
        # Seconds long on an idle machine (a 20-s run ends in 0.1 s) and bounded: free
        # motion's undamped self-motion diverges near t = 75 s and would end the call first.
        'lwa4.run("joint_motion_min", duration=2000)',
        'lwa4.run_many(["free_motion", "singularity"] * 2, duration=2000)',
        "lwa4.Robot.lwa4().mass_matrix_batch(np.broadcast_to(np.array(lwa4.LWA4_Q0), (3_000_000, 7)))",
    ],
)
def test_ctrl_c_interrupts_a_long_call_promptly(call):
    out = run_case(
        f"""
        fired = interrupt_after(0.5)
        t0 = time.monotonic()
        expect(KeyboardInterrupt, lambda: {call})
        late = time.monotonic() - fired["t"]
        print(f"stopped {{late * 1e3:.0f}} ms after SIGINT, {{time.monotonic() - t0:.2f}} s in the call")
        assert late < 0.5, late
        # The module still works after the interruption.
        assert lwa4.run("free_motion", duration=0.05).q.shape[0] == 6
        """,
        timeout=120,
    )
    assert "raised KeyboardInterrupt" in out
