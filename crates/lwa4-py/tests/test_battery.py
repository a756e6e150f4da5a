"""The standing bad-input battery (issue 10): every case in its own process.

Each case is a short Python program run by a fresh interpreter under a memory cap
(``RLIMIT_AS``, :data:`MEMORY_CAP`) and a wall-clock timeout (:data:`TIMEOUT`), in its own
process group (killed whole on timeout), so that a crash (SIGSEGV, an abort on a failed
allocation, a stack overflow), a hang or a runaway allocation fails that one case instead
of killing or stalling the test run. A case passes when its program exits 0, which it does
only when the call under test gave what the house rule demands:

- ``typed(fn, *classes, match=...)``: ``fn()`` raises one of ``classes`` (an
  ``lwa4.Error`` subclass, ``MemoryError``, ``TypeError``, ...), its message matching;
- ``finite(fn, *classes)``: ``fn()`` returns only finite numbers (arrays, floats, tuples,
  dicts, searched through) or raises one of ``classes``;
- ``cli(*args, ...)``: the ``lwa4`` binary exits 2 with a one-line ``error: ...`` on
  stderr (not ``internal error``), or the code and output the case asks for.

Anything else — another exception, a wrong result, a NaN, exit code 0 for a failure, a
signal — exits non-zero, and the harness fails the case with the program's output.

The cases are every bad input listed in issue 10 and some neighbours. A case that is known
to fail may be marked ``xfail(strict=True)`` with the reason (``Case.xfail``): the day it
passes, strict xfail fails and says to remove the mark. None is marked today.

The programs run concurrently (:data:`WORKERS` at a time) by a module fixture, each test
then reports its own case. The CLI is the debug ``lwa4`` binary, built by cargo here as in
``test_overrides.py``.
"""

from __future__ import annotations

import concurrent.futures
import os
import resource
import signal
import subprocess
import sys
import textwrap
import time
from dataclasses import dataclass
from pathlib import Path

import pytest


#: Address-space cap of every case, bytes (Python + numpy + lwa4 need ~1 GiB of it).
MEMORY_CAP = 4 << 30
#: Wall-clock limit of every case, s (the slowest passing case takes ~5 s at load 10).
TIMEOUT = 30.0
#: Cases run at once.
WORKERS = 4

#: What every case program starts with: the checks it may call (see the module docs).
PRELUDE = r'''
import math, os, re, signal, subprocess, sys, tempfile, time, json
import numpy as np
import lwa4

q0 = np.asarray(lwa4.LWA4_Q0)
Z = np.zeros(7)
BIN = os.environ["LWA4_BIN"]

def _done(code, text):
    print(text[:2000])
    sys.stdout.flush()
    os._exit(code)

def _numbers(x):
    if isinstance(x, (float, int, np.floating, np.integer)) and not isinstance(x, bool):
        yield float(x)
    elif isinstance(x, np.ndarray):
        if x.dtype.kind in "fc":
            yield from x.ravel().tolist()
    elif isinstance(x, (tuple, list)):
        for v in x:
            yield from _numbers(v)
    elif isinstance(x, dict):
        for v in x.values():
            yield from _numbers(v)

def typed(fn, *classes, match=None):
    try:
        r = fn()
    except classes as e:
        if match is not None and not re.search(match, str(e)):
            _done(5, f"WRONG MESSAGE {type(e).__name__}: {e}")
        _done(0, f"TYPED {type(e).__name__}: {e}")
    except BaseException as e:
        _done(3, f"UNTYPED {type(e).__name__}: {e}")
    _done(4, f"RETURNED (expected {[c.__name__ for c in classes]}): {r!r}")

def finite(fn, *classes):
    try:
        r = fn()
    except classes as e:
        _done(0, f"TYPED {type(e).__name__}: {e}")
    except BaseException as e:
        _done(3, f"UNTYPED {type(e).__name__}: {e}")
    bad = [v for v in _numbers(r) if not math.isfinite(v)]
    if bad:
        _done(6, f"NON-FINITE RESULT {bad[:5]} in {r!r}")
    _done(0, f"FINITE {r!r}")

def run_cli(*args, stdout=None, timeout=25, cwd=None):
    out = subprocess.run([BIN, *args], stdout=stdout if stdout is not None else subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True, timeout=timeout, cwd=cwd)
    return out

def cli(*args, stdout=None, code=2, cwd=None):
    out = run_cli(*args, stdout=stdout, cwd=cwd)
    lines = [l for l in out.stderr.splitlines() if l.strip() and not l.startswith("warning:")]
    if out.returncode != code:
        _done(7, f"EXIT {out.returncode} (expected {code}); stderr: {out.stderr[-1500:]}")
    if code == 2 and (len(lines) != 1 or not lines[0].startswith("error: ") or "internal error" in lines[0]):
        _done(8, f"NOT ONE ERROR LINE: {out.stderr[-1500:]}")
    _done(0, f"EXIT {out.returncode}: {out.stderr.strip()[:500]}")

def scenario_file(tmp, data, name="s.json"):
    p = os.path.join(tmp, name)
    with open(p, "w") as f:
        json.dump(data, f)
    return p

def free_dict(**sim):
    d = lwa4.scenario("free_motion").to_dict()
    d["sim"].update(sim)
    return d

def _fnv1a(data):
    h = 0xCBF29CE484222325
    for c in data:
        h = ((h ^ c) * 0x100000001B3) & 0xFFFFFFFFFFFFFFFF
    return h

def _cbor_bytes_at(b, k):
    """(start, length) of the CBOR byte string whose header is at b[k]."""
    info = b[k] & 0x1F
    if info < 24:
        return k + 1, info
    size = {24: 1, 25: 2, 26: 4, 27: 8}[info]
    return k + 1 + size, int.from_bytes(b[k + 1:k + 1 + size], "big")

def payload(b):
    """The `data` byte string of the envelope of Robot/Run bytes (lwa4-py/src/pickle.rs)."""
    start, n = _cbor_bytes_at(b, b.index(b"ddata") + 5)
    return b[start:start + n]

def reseal(b, data):
    """`b` with its data replaced by `data` (same length) and the checksum recomputed."""
    start, n = _cbor_bytes_at(b, b.index(b"ddata") + 5)
    assert len(data) == n
    k = b.index(b"hchecksum") + 9
    assert b[k] == 0x1B, b[k]  # an 8-byte unsigned integer
    return b[:k + 1] + _fnv1a(data).to_bytes(8, "big") + b[k + 9:start] + data + b[start + n:]

def flipped(b, i, mask):
    """`b` with byte `i` xor-ed with `mask`."""
    return b[:i] + bytes([b[i] ^ mask]) + b[i + 1:]

def every_change_refused(from_bytes, b, indices, changes):
    """Exits 9 at the first of `changes(i)` (for every i in `indices`) that `from_bytes`
    decodes instead of refusing it as an lwa4.InputError."""
    for i in indices:
        for bad in changes(i):
            try:
                from_bytes(bad)
            except lwa4.InputError:
                continue
            _done(9, f"byte {i}: {bad[:i + 1][-8:]!r} decoded")

DEEP_URDF = '<robot name="r"><link name="a">' + '<foo>' * 12000 + '</foo>' * 12000 + '</link></robot>'
'''


@dataclass(frozen=True)
class Case:
    """One bad input: its id, the program (after the prelude) and, when the case is known
    to fail, the xfail reason."""

    id: str
    code: str
    xfail: str | None = None
    strict: bool = True


CASES = [
    # ------------------------------------------------------------- crashes
    Case("deep_xml_from_urdf_string", "typed(lambda: lwa4.Robot.from_urdf_string(DEEP_URDF), lwa4.UrdfError)"),
    Case(
        "deep_xml_scenario_cli",
        """
        with tempfile.TemporaryDirectory() as tmp:
            open(os.path.join(tmp, "deep.urdf"), "w").write(DEEP_URDF)
            d = free_dict(duration=0.1)
            d["robot"] = {"type": "urdf", "path": "deep.urdf"}
            cli("run", scenario_file(tmp, d), "--json")
        """,
    ),
    Case(
        "deeper_xml_scenario_cli",
        """
        with tempfile.TemporaryDirectory() as tmp:
            open(os.path.join(tmp, "deep.urdf"), "w").write(DEEP_URDF.replace("<foo>" * 12000, "<foo>" * 200000).replace("</foo>" * 12000, "</foo>" * 200000))
            d = free_dict(duration=0.1)
            d["robot"] = {"type": "urdf", "path": "deep.urdf"}
            cli("run", scenario_file(tmp, d), "--json")
        """,
    ),
    Case(
        "huge_batch_memory_error",
        "typed(lambda: lwa4.Robot.lwa4().jacobian_batch(np.broadcast_to(q0, (100_000_000, 7))), MemoryError, lwa4.Error)",
    ),
    Case(
        "huge_recording_reserve",
        "typed(lambda: lwa4.run('free_motion', duration=1e9, dt=10, record_interval=100), MemoryError, lwa4.Error)",
    ),
    # ---------------------------------------------------------------- hangs
    Case(
        "bs23_max_step_below_ulp",
        "typed(lambda: lwa4.run(free_dict(integrator='bs23', max_step=1e-300, duration=0.1)), lwa4.Error)",
    ),
    Case(
        "bs23_max_step_1e-11",
        "typed(lambda: lwa4.run(free_dict(integrator='bs23', max_step=1e-11, duration=0.1)), lwa4.Error)",
    ),
    Case(
        "bs23_zoh_period_1e-11",
        "typed(lambda: lwa4.run(free_dict(integrator='bs23', control={'type': 'zoh', 'period': 1e-11},"
        " duration=0.1)), lwa4.Error)",
    ),
    Case(
        "bs23_max_step_below_ulp_cli",
        """
        with tempfile.TemporaryDirectory() as tmp:
            cli("run", scenario_file(tmp, free_dict(integrator="bs23", max_step=1e-300, duration=0.1)), "--json")
        """,
    ),
    Case(
        "bs23_zoh_period_1e-11_cli",
        """
        with tempfile.TemporaryDirectory() as tmp:
            d = free_dict(integrator="bs23", control={"type": "zoh", "period": 1e-11}, duration=0.1)
            cli("run", scenario_file(tmp, d), "--json")
        """,
    ),
    Case(
        "ctrl_c_python_run",
        """
        p = subprocess.Popen([sys.executable, "-c", "import lwa4; print('go', flush=True); lwa4.run('joint_motion_min', duration=2000)"],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        p.stdout.readline()
        time.sleep(1.0)
        t = time.monotonic()
        p.send_signal(signal.SIGINT)
        try:
            _, err = p.communicate(timeout=5)
        except subprocess.TimeoutExpired:
            p.kill()
            _done(9, "lwa4.run ignored SIGINT for 5 s")
        if "KeyboardInterrupt" not in err:
            _done(10, f"no KeyboardInterrupt (exit {p.returncode}): {err[-500:]}")
        _done(0, f"KeyboardInterrupt after {time.monotonic() - t:.2f} s")
        """,
    ),
    Case(
        "ctrl_c_cli_run_leaves_consistent_output",
        """
        import mcap.reader
        with tempfile.TemporaryDirectory() as tmp:
            out = os.path.join(tmp, "o")
            p = subprocess.Popen([BIN, "run", "joint_motion_min", "--duration", "2000", "--out", out],
                                 stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
            time.sleep(4.0)
            p.send_signal(signal.SIGINT)
            try:
                p.wait(timeout=10)
            except subprocess.TimeoutExpired:
                p.kill()
                _done(9, "lwa4 run ignored SIGINT for 10 s")
            if p.returncode == 0:
                _done(10, "exit 0 after SIGINT")
            m = os.path.join(out, "run.mcap")
            if os.path.exists(m):
                with open(m, "rb") as f:
                    for _ in mcap.reader.make_reader(f).iter_messages():
                        pass
            for name in os.listdir(out) if os.path.isdir(out) else []:
                if name.endswith(".png") and not open(os.path.join(out, name), "rb").read().endswith(b"IEND\\xaeB`\\x82"):
                    _done(11, f"truncated {name}")
            _done(0, f"exit {p.returncode}; left {sorted(os.listdir(out)) if os.path.isdir(out) else 'nothing'}")
        """,
    ),
    Case(
        "two_cli_runs_into_one_out",
        """
        import mcap.reader
        with tempfile.TemporaryDirectory() as tmp:
            out = os.path.join(tmp, "o")
            args = [BIN, "run", "free_motion", "--duration", "0.5", "--out", out]
            ps = [subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE) for _ in range(2)]
            codes = [p.wait(timeout=25) for p in ps]
            with open(os.path.join(out, "run.mcap"), "rb") as f:
                n = sum(1 for _ in mcap.reader.make_reader(f).iter_messages())
            _done(0, f"exits {codes}, {n} messages")
        """,
    ),
    Case("show_to_dev_full", "cli('show', 'free_motion', stdout=open('/dev/full', 'w'))"),
    Case("urdf_to_dev_full", "cli('urdf', stdout=open('/dev/full', 'w'))"),
    Case("run_json_to_dev_full", "cli('run', 'free_motion', '--duration', '0.05', '--json', stdout=open('/dev/full', 'w'))"),
    Case(
        "broken_pipe_is_not_an_error",
        """
        p = subprocess.Popen([BIN, "urdf"], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        p.stdout.read(10)
        p.stdout.close()
        err = p.stderr.read().decode()
        code = p.wait(timeout=20)
        if "panicked" in err or "internal error" in err:
            _done(12, err)
        _done(0, f"exit {code}")
        """,
    ),
    # --------------------------------------------------------- silent NaN/inf
    Case("rnea_huge_velocity", "typed(lambda: lwa4.Robot.lwa4().rnea(q0, [1e200] * 7, Z), lwa4.NonFiniteError, match='rnea')"),
    Case("bias_huge_velocity", "typed(lambda: lwa4.Robot.lwa4().bias(q0, [1e200] * 7), lwa4.NonFiniteError, match='bias')"),
    Case("coriolis_huge_velocity", "typed(lambda: lwa4.Robot.lwa4().coriolis(q0, [1e200] * 7), lwa4.NonFiniteError)"),
    Case(
        "forward_dynamics_huge_torque",
        "typed(lambda: lwa4.Robot.lwa4().forward_dynamics(q0, Z, [1e308] * 7), lwa4.NonFiniteError, match='forward_dynamics')",
    ),
    Case(
        "kinetic_energy_huge_velocity",
        "typed(lambda: lwa4.Robot.lwa4().kinetic_energy(q0, [1e200] * 7), lwa4.NonFiniteError, match='kinetic_energy')",
    ),
    Case("gravity_dot_huge_velocity", "finite(lambda: lwa4.Robot.lwa4().gravity_dot(q0, [1e307] * 7), lwa4.NonFiniteError)"),
    Case("jacobian_dot_huge_velocity", "finite(lambda: lwa4.Robot.lwa4().jacobian_dot(q0, [1e307] * 7), lwa4.NonFiniteError)"),
    Case("jdot_qd_huge_velocity", "finite(lambda: lwa4.Robot.lwa4().jdot_qd(q0, [1e200] * 7), lwa4.NonFiniteError)"),
    Case(
        "manipulability_gradient_dot_huge_velocity",
        "finite(lambda: lwa4.Robot.lwa4().manipulability_gradient_dot(q0, [1e307] * 7), lwa4.NonFiniteError)",
    ),
    Case(
        "rnea_batch_huge_row",
        "finite(lambda: lwa4.Robot.lwa4().rnea_batch(np.tile(q0, (3, 1)), np.full((3, 7), 1e200), np.zeros((3, 7))),"
        " lwa4.NonFiniteError)",
    ),
    Case(
        "forward_dynamics_batch_huge_row",
        "finite(lambda: lwa4.Robot.lwa4().forward_dynamics_batch(np.tile(q0, (3, 1)), np.zeros((3, 7)),"
        " np.full((3, 7), 1e308)), lwa4.NonFiniteError)",
    ),
    Case(
        "controller_step_huge_velocity",
        """
        r = lwa4.Robot.lwa4()
        c = lwa4.Controller(r, lwa4.ReferenceTrajectory(r))
        finite(lambda: c.step(0.0, q0, [1e200] * 7)[0], lwa4.NonFiniteError)
        """,
    ),
    Case("gravity_vector_huge", "r = lwa4.Robot.lwa4()\ndef f(): r.gravity_vector = [1e308] * 3\ntyped(f, lwa4.ParameterError, match='gravity')"),
    Case("scaled_masses_huge", "typed(lambda: lwa4.Robot.lwa4().with_scaled_masses(1e308), lwa4.ParameterError, match='mass scale')"),
    Case("scenario_mass_scale_huge", "typed(lambda: lwa4.run('free_motion', duration=0.05, mass_scale=1e308), lwa4.Error)"),
    Case(
        "dh_lengths_huge",
        "typed(lambda: lwa4.Robot.from_dh([[1e308, 1e308, 0.5]] * 7), lwa4.ParameterError, match='MAX_LENGTH')",
    ),
    Case(
        "dh_huge_but_bounded_gives_finite",
        "finite(lambda: lwa4.Robot.from_dh([[1e6, 1e6, 0.5]] * 7).jacobian(Z), lwa4.Error)",
    ),
    Case("tool_offset_huge", "r = lwa4.Robot.lwa4()\ndef f(): r.tool_offset = [1e300, 0, 0]\ntyped(f, lwa4.ParameterError)"),
    Case(
        "inertia_mass_huge",
        "typed(lambda: lwa4.Robot.lwa4().set_inertia(3, 1e300, [0, 0, 0], np.eye(3)), lwa4.InertiaError, match='MAX_MASS')",
    ),
    Case(
        "sphere_velocity_huge",
        "typed(lambda: lwa4.Sphere([0.5, 0, 0.5], 0.05, velocity=[1e308, 0, 0]), lwa4.ParameterError, match='velocity')",
    ),
    Case(
        "sphere_circular_omega_huge",
        "typed(lambda: lwa4.Sphere.circular([0, 0, 0.5], [0, 0, 1], [0.5, 0, 0.5], 1e308), lwa4.ParameterError,"
        " match='angular velocity')",
    ),
    Case(
        "sphere_samples_too_close",
        "typed(lambda: lwa4.Sphere.samples([0, 1e-300], [[0, 0, 0], [1, 0, 0]]), lwa4.ParameterError)",
    ),
    Case(
        "sampled_trajectory_times_1e-300_apart",
        "typed(lambda: lwa4.SampledTrajectory([0, 1e-300, 2e-300], [[0, 0, 0], [1, 0, 0], [0, 1, 0]]), lwa4.ParameterError,"
        " match='apart')",
    ),
    Case(
        "sampled_trajectory_huge_times",
        "typed(lambda: lwa4.SampledTrajectory([0, 1e300], [[0, 0, 0], [1, 0, 0]]), lwa4.ParameterError)",
    ),
    Case("sphere_position_nan", "typed(lambda: lwa4.Sphere([0.5, 0, 0.5], 0.05).position(float('nan')), lwa4.NonFiniteError)"),
    Case(
        "sphere_velocity_nan",
        "typed(lambda: lwa4.Sphere([0.5, 0, 0.5], 0.05, velocity=[1, 0, 0]).velocity(float('inf')), lwa4.NonFiniteError)",
    ),
    Case(
        "sphere_position_overflows",
        "typed(lambda: lwa4.Sphere([0.5, 0, 0.5], 0.05, velocity=[1e6, 0, 0]).position(1e303), lwa4.NonFiniteError)",
    ),
    Case(
        "trajectory_sample_nan",
        "r = lwa4.Robot.lwa4()\ntyped(lambda: lwa4.ReferenceTrajectory(r).sample(float('nan')), lwa4.NonFiniteError)",
    ),
    Case(
        "trajectory_sample_many_huge_time",
        "r = lwa4.Robot.lwa4()\nfinite(lambda: lwa4.ReferenceTrajectory(r).sample_many([0.0, 1e300, -1e300]), lwa4.NonFiniteError)",
    ),
    Case("run_duration_1e-13", "typed(lambda: lwa4.run('free_motion', duration=1e-13), lwa4.ScenarioError, match='at least one step')"),
    Case("run_duration_1e-13_cli", "cli('run', 'free_motion', '--duration', '1e-13', '--json')"),
    Case(
        "run_one_step_metrics_finite",
        """
        run = lwa4.run('free_motion', duration=1e-3)
        optional = {"objective_mean", "min_clearance_m", "min_clearance_time_s", "stage_times_s"}  # None: nothing to report
        nulls = [k for k, v in run.metrics.items() if v is None and k not in optional]
        nulls += [k for k, v in run.metrics.items() if isinstance(v, float) and not math.isfinite(v)]
        if nulls:
            _done(13, f"null metrics {nulls}")
        _done(0, "metrics all set")
        """,
    ),
    Case("run_duration_huge", "typed(lambda: lwa4.run('free_motion', duration=1e300, dt=1e295, record_interval=1e295), lwa4.ScenarioError)"),
    # ------------------------------------------------------------------ smaller
    Case(
        "run_many_invalid_item_names_index",
        "typed(lambda: lwa4.run_many(['free_motion', 'free_motion', 'nope'], duration=0.05), lwa4.ScenarioError,"
        " match=r'^item 2: unknown scenario')",
    ),
    Case(
        "run_many_bad_value_names_index",
        "typed(lambda: lwa4.run_many(['free_motion', 5]), lwa4.InputError, match=r'^item 1: scenario: expected')",
    ),
    Case(
        "run_many_failure_keeps_finished_runs",
        """
        bad = lwa4.scenario("free_motion").replace(q0=np.zeros(7))
        try:
            lwa4.run_many(["free_motion", bad, "singularity"], duration=0.05)
        except lwa4.SingularError as e:
            kinds = [type(r).__name__ for r in e.results]
            if kinds != ["Run", "NoneType", "Run"] or list(e.errors) != [1] or not str(e).startswith("item 1:"):
                _done(14, f"results {kinds}, errors {e.errors}, message {e}")
            if not isinstance(e.errors[1], lwa4.SingularError) or e.results[2].q.shape[0] < 2:
                _done(15, f"errors {e.errors!r}")
            _done(0, f"kept {kinds}")
        _done(16, "no error")
        """,
    ),
    Case("inertia_triangle_inequality", "typed(lambda: lwa4.Robot.lwa4().set_inertia(3, 1.0, [0, 0, 0], np.diag([1, 1, 5])), lwa4.InertiaError)"),
    Case(
        "from_dh_joint_types_str",
        "typed(lambda: lwa4.Robot.from_dh([[0.3, 0, 1.57]] * 3, joint_types='revolute'), TypeError,"
        " match=\"joint_types: expected a list of 'revolute' or 'prismatic'\")",
    ),
    Case(
        "controller_robot_str",
        "r = lwa4.Robot.lwa4()\ntyped(lambda: lwa4.Controller('lwa4', lwa4.ReferenceTrajectory(r)), TypeError,"
        " match='robot: expected an lwa4.Robot, got str')",
    ),
    Case(
        "controller_trajectory_list",
        "typed(lambda: lwa4.Controller(lwa4.Robot.lwa4(), [0, 0, 0]), TypeError, match='trajectory: expected an lwa4.Trajectory')",
    ),
    Case(
        "from_urdf_none",
        "typed(lambda: lwa4.Robot.from_urdf(None), TypeError, match='path: expected the path of a URDF file')",
    ),
    Case(
        "from_urdf_with_report_none",
        "typed(lambda: lwa4.Robot.from_urdf_with_report(None), TypeError, match='path: expected the path of a URDF file')",
    ),
    Case(
        "urdf_info_none",
        "typed(lambda: lwa4.urdf_info(None), TypeError, match='path: expected the path of a URDF file')",
    ),
    Case(
        "save_with_1mb_description",
        """
        run = lwa4.run("free_motion", duration=0.05, description="x " * 500_000)
        t = time.monotonic()
        with tempfile.TemporaryDirectory() as tmp:
            run.save(os.path.join(tmp, "o"))
        dt = time.monotonic() - t
        if dt > 15:
            _done(17, f"Run.save took {dt:.1f} s")
        _done(0, f"Run.save took {dt:.2f} s")
        """,
    ),
    # ------------------------------------------------------------ parsers (CLI and py)
    Case("urdf_garbage", "typed(lambda: lwa4.Robot.from_urdf_string('<robot><link'), lwa4.UrdfError)"),
    Case("urdf_empty", "typed(lambda: lwa4.Robot.from_urdf_string(''), lwa4.UrdfError)"),
    Case("scenario_json_garbage", "typed(lambda: lwa4.Scenario.from_json('{\"sim\": [1, 2'), lwa4.ScenarioError)"),
    Case("scenario_toml_garbage", "typed(lambda: lwa4.Scenario.from_toml('[sim\\ndt = '), lwa4.ScenarioError)"),
    Case(
        "scenario_file_garbage_cli",
        """
        with tempfile.TemporaryDirectory() as tmp:
            p = os.path.join(tmp, "s.json")
            open(p, "w").write("{\\"sim\\": nope}")
            cli("run", p)
        """,
    ),
    # ---------------------------------------------- pickles: Robot and Run bytes (issue 14)
    Case("robot_bytes_garbage", "typed(lambda: lwa4.Robot.from_bytes(b'\\x00garbage'), lwa4.InputError, match='not the bytes')"),
    Case("robot_bytes_not_bytes", "typed(lambda: lwa4.Robot.from_bytes([1, 2]), TypeError)"),
    Case("run_bytes_of_a_robot", "typed(lambda: lwa4.Run.from_bytes(lwa4.Robot.lwa4().to_bytes()), lwa4.InputError, match='not of lwa4.Run')"),
    Case(
        "robot_bytes_every_cut_and_flip",
        """
        for r in (lwa4.Robot.lwa4(), lwa4.Robot.lwa4().with_scaled_masses(2.0)):
            b = r.to_bytes()
            every_change_refused(lwa4.Robot.from_bytes, b, range(len(b)),
                                 lambda i: (b[:i], flipped(b, i, 0xFF), flipped(b, i, 1)))
        _done(0, f"every cut and flip of {len(b)} bytes refused")
        """,
    ),
    Case(
        "pickle_loads_of_a_changed_robot",
        """
        import pickle
        p = pickle.dumps(lwa4.Robot.lwa4())
        k = p.index(b"lwa4.Robot") + 40
        typed(lambda: pickle.loads(p[:k] + bytes([p[k] ^ 4]) + p[k + 1:]), lwa4.InputError)
        """,
    ),
    Case(
        "robot_state_unphysical_with_its_checksum",
        # The state changed on purpose and the checksum recomputed: the model's own check
        # speaks (a negative mass: InertiaError), not a panic, not a wrong model.
        """
        b = lwa4.Robot.lwa4().to_bytes()
        data = bytearray(payload(b))
        k = data.index(b"dmass") + 5          # the first link's mass: a CBOR float follows
        assert data[k] in (0xF9, 0xFA, 0xFB), data[k]
        data[k + 1] |= 0x80                   # its sign bit
        typed(lambda: lwa4.Robot.from_bytes(reseal(b, bytes(data))), lwa4.InertiaError, match="from_bytes")
        """,
    ),
    Case(
        "robot_state_non_unit_axis_with_its_checksum",
        """
        b = lwa4.Robot.lwa4().to_bytes()
        data = bytearray(payload(b))
        k = data.index(b"daxis") + 5          # a 3-array of floats: 0x83, then the first
        assert data[k] == 0x83, data[k]
        data[k + 1:k + 4] = bytes([0xF9, 0x40, 0x00])  # 2.0 as a CBOR half float
        typed(lambda: lwa4.Robot.from_bytes(reseal(b, bytes(data))), lwa4.ParameterError, match="unit")
        """,
    ),
    Case(
        "run_bytes_every_flip",
        """
        run = lwa4.run("obstacle_moving", duration=0.03)
        b = run.to_bytes()
        every_change_refused(lwa4.Run.from_bytes, b, range(0, len(b), max(1, len(b) // 3000)),
                             lambda i: (flipped(b, i, 0x10),))
        _done(0, f"flips across {len(b)} bytes refused")
        """,
    ),
    Case(
        "run_series_of_wrong_shape_with_its_checksum",
        """
        b = lwa4.run("obstacle_moving", duration=0.03).to_bytes()
        data = bytearray(payload(b))
        k = data.index(b"ewidth") + 6         # q's width (7, one byte)
        assert data[k] == 7, data[k]
        data[k] = 6
        typed(lambda: lwa4.Run.from_bytes(reseal(b, bytes(data))), lwa4.InputError, match="q holds 28 values")
        """,
    ),
    Case(
        "run_level_series_of_wrong_shape_with_its_checksum",
        # A stack level's error width that does not divide its data: the writers' own
        # check (lwa4_sim::record::check_series) refuses it, not only save_mcap later.
        """
        b = lwa4.run("pose", duration=0.03).to_bytes()
        data = bytearray(payload(b))
        k = data.index(b"ewidth", data.index(b"flevels")) + 6   # the first level's e width
        assert 1 < data[k] < 24, data[k]
        data[k] += 1
        typed(lambda: lwa4.Run.from_bytes(reseal(b, bytes(data))), lwa4.InputError, match="level")
        """,
    ),
    Case("cli_unknown_scenario", "cli('run', 'nope')"),
    Case("cli_negative_dt", "cli('run', 'free_motion', '--dt', '-1')"),
    Case("cli_nan_duration", "cli('run', 'free_motion', '--duration', 'nan')"),
    # Task stacks (issue 11): lwa4.tasks, Controller(tasks=...), stack scenarios.
    Case("task_bad_axes", "typed(lambda: lwa4.tasks.Position(axes='zx'), lwa4.ParameterError, match='axes')"),
    Case("task_no_axes", "typed(lambda: lwa4.tasks.Position(axes=''), lwa4.ParameterError, match='axes')"),
    Case("task_negative_gain", "typed(lambda: lwa4.tasks.Pose(kp_rot=-1), lwa4.ParameterError, match='kp_rot')"),
    Case("task_nan_gain", "typed(lambda: lwa4.tasks.Posture(kp=float('nan')), lwa4.Error)"),
    Case("task_nan_rpy", "typed(lambda: lwa4.tasks.Orientation(reference=[0, float('nan'), 0]), lwa4.Error)"),
    Case("task_bad_keyframes", "typed(lambda: lwa4.tasks.Orientation(reference={'type': 'keyframes', 'times': [1, 0], 'rpy': [[0, 0, 0], [0, 0, 1]]}), lwa4.ParameterError, match='increasing')"),
    Case("task_samples_too_far", "typed(lambda: lwa4.tasks.Orientation(reference={'type': 'samples', 'times': list(range(9)), 'rpy': [[0, 0, 0.8 * i] for i in range(9)]}), lwa4.ParameterError, match='342')"),
    Case("task_unknown_reference", "typed(lambda: lwa4.tasks.Position(reference={'type': 'spiral'}), lwa4.ScenarioError, match='spiral')"),
    Case("task_from_bad_dict", "typed(lambda: lwa4.tasks.Task.from_dict({'type': 'pose', 'bogus': 1}), lwa4.ScenarioError, match='bogus')"),
    Case("task_offset_on_tool", "typed(lambda: lwa4.tasks.Pose(offset=[0, 0, 0.1]), lwa4.InputError, match='link name')"),
    Case("level_empty", "typed(lambda: lwa4.tasks.Level([]), lwa4.ParameterError, match='at least one task')"),
    Case("level_not_a_task", "typed(lambda: lwa4.tasks.Level([1]), lwa4.InputError, match='tasks\\[0\\]')"),
    Case("level_bad_pinv", "typed(lambda: lwa4.tasks.Level([lwa4.tasks.Posture()], pinv='magic'), lwa4.ParameterError, match='magic')"),
    Case("level_negative_weight", "typed(lambda: lwa4.tasks.Level([lwa4.tasks.Posture()], weight=-1), lwa4.ParameterError, match='weight')"),
    Case("stack_unknown_link", "typed(lambda: lwa4.Controller(lwa4.Robot.lwa4(), tasks=[lwa4.tasks.Position('elbow')]), lwa4.UnknownLinkError, match='elbow')"),
    Case("stack_tasks_not_a_list", "typed(lambda: lwa4.Controller(lwa4.Robot.lwa4(), tasks=lwa4.tasks.Pose()), lwa4.InputError, match='list')"),
    Case("stack_and_trajectory", "typed(lambda: lwa4.Controller(lwa4.Robot.lwa4(), lwa4.ReferenceTrajectory(lwa4.Robot.lwa4()), tasks=[lwa4.tasks.Pose()]), lwa4.ParameterError, match='trajectory')"),
    Case("stack_with_kp", "typed(lambda: lwa4.Controller(lwa4.Robot.lwa4(), tasks=[lwa4.tasks.Pose()], kp=5), lwa4.ParameterError, match='gains.kp')"),
    Case("stack_bad_mode", "typed(lambda: lwa4.Controller(lwa4.Robot.lwa4(), tasks=[lwa4.tasks.Pose()], mode='lexical'), lwa4.ParameterError, match='lexical')"),
    Case("stack_posture_wrong_length", "typed(lambda: lwa4.Controller(lwa4.Robot.lwa4(), tasks=[lwa4.tasks.Posture([0, 0])]), lwa4.DimensionError)"),
    Case("stack_q0_wrong_length", "typed(lambda: lwa4.Controller(lwa4.Robot.lwa4(), tasks=[lwa4.tasks.Pose()], q0=[0, 0]), lwa4.DimensionError, match='q0')"),
    Case("controller_neither", "typed(lambda: lwa4.Controller(lwa4.Robot.lwa4()), TypeError, match='tasks')"),
    Case("stack_step_huge_velocity", "finite(lambda: lwa4.Controller(lwa4.Robot.lwa4(), tasks=[lwa4.tasks.Pose(), lwa4.tasks.Posture()]).step(0.0, q0, [1e200] * 7), lwa4.NonFiniteError)"),
    Case("stack_step_nan", "typed(lambda: lwa4.Controller(lwa4.Robot.lwa4(), tasks=[lwa4.tasks.Pose()]).step(0.0, q0, [float('nan')] * 7), lwa4.NonFiniteError)"),
    Case("stack_scenario_bad_task", "typed(lambda: lwa4.Scenario.from_dict({'name': 'x', 'controller': {'tasks': [{'type': 'pose', 'kpp': 1}]}}), lwa4.ScenarioError, match='kpp')"),
    Case("stack_scenario_mode_alone", "typed(lambda: lwa4.run({'name': 'x', 'controller': {'mode': 'weighted'}, 'sim': {'duration': 0.01}}), lwa4.Error, match='controller.mode')"),
    Case("stack_level_bad_item", "typed(lambda: lwa4.Controller(lwa4.Robot.lwa4(), tasks=[3]), lwa4.InputError, match='tasks\\[0\\]')"),
    Case("stack_with_clearance", "typed(lambda: lwa4.Controller(lwa4.Robot.lwa4(), tasks=[lwa4.tasks.Pose()], clearance=[lwa4.Sphere([0.3, 0, 0.5])]), lwa4.ParameterError, match='clearance')"),
    Case("stack_with_pinv", "typed(lambda: lwa4.Controller(lwa4.Robot.lwa4(), tasks=[lwa4.tasks.Pose()], pinv='damped'), lwa4.ParameterError, match='per level')"),
    Case("thesis_with_mode", "typed(lambda: lwa4.Controller(lwa4.Robot.lwa4(), lwa4.ReferenceTrajectory(lwa4.Robot.lwa4()), mode='weighted'), lwa4.ParameterError, match='task stack only')"),
    Case("thesis_with_q0", "typed(lambda: lwa4.Controller(lwa4.Robot.lwa4(), lwa4.ReferenceTrajectory(lwa4.Robot.lwa4()), q0=q0), lwa4.ParameterError, match='q0')"),
    Case("task_nan_offset", "typed(lambda: lwa4.tasks.Pose('link_7', offset=[0, float('nan'), 0]), lwa4.NonFiniteError)"),
    Case("task_bad_frame_type", "typed(lambda: lwa4.tasks.Position(frame=3), lwa4.ScenarioError)"),
    Case("level_dict_bad", "typed(lambda: lwa4.tasks.Level.from_dict({'tasks': [], 'weight': 1}), lwa4.ParameterError, match='at least one task')"),
    Case(
        "cli_run_bad_stack_file",
        """
with tempfile.TemporaryDirectory() as tmp:
    p = scenario_file(tmp, {"name": "x", "controller": {"tasks": [{"type": "position", "frame": "nowhere"}]}, "sim": {"duration": 0.01}})
    cli('run', p, '--no-plots', '--no-mcap', '--out', tmp)
""",
    ),
    Case("cli_run_stack_nan_dt", "cli('run', 'priorities', '--dt', 'nan')"),
]


def _limit() -> None:
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY_CAP, MEMORY_CAP))


@dataclass
class Outcome:
    code: int | None  # None: timed out
    output: str
    seconds: float


def run_case(case: Case, exe: Path) -> Outcome:
    """Runs `case` in a new interpreter, capped and timed (see the module docs)."""
    program = PRELUDE + "\n" + textwrap.dedent(case.code) + "\n_done(0, 'fell through')\n"
    env = dict(os.environ, LWA4_BIN=str(exe), RAYON_NUM_THREADS="2", PYTHONFAULTHANDLER="1")
    t = time.monotonic()
    p = subprocess.Popen(
        [sys.executable, "-c", program],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        env=env,
        preexec_fn=_limit,
        start_new_session=True,
    )
    try:
        out, _ = p.communicate(timeout=TIMEOUT)
        code: int | None = p.returncode
    except subprocess.TimeoutExpired:
        os.killpg(p.pid, signal.SIGKILL)
        out, _ = p.communicate()
        code = None
    return Outcome(code, out, time.monotonic() - t)


@pytest.fixture(scope="module")
def outcomes(request, lwa4_bin) -> dict[str, Outcome]:
    """Runs every selected case of this module, WORKERS at a time."""
    wanted = {
        item.callspec.params["case"].id
        for item in request.session.items
        if item.module is request.module and hasattr(item, "callspec") and "case" in item.callspec.params
    }
    cases = [c for c in CASES if c.id in wanted]
    with concurrent.futures.ThreadPoolExecutor(WORKERS) as pool:
        results = pool.map(lambda c: (c.id, run_case(c, lwa4_bin)), cases)
        return dict(results)


def _param(case: Case):
    marks = [pytest.mark.xfail(reason=case.xfail, strict=case.strict)] if case.xfail else []
    return pytest.param(case, id=case.id, marks=marks)


@pytest.mark.parametrize("case", [_param(c) for c in CASES])
def test_bad_input(case: Case, outcomes: dict[str, Outcome]) -> None:
    o = outcomes[case.id]
    if o.code is None:
        pytest.fail(f"{case.id}: hung (killed after {TIMEOUT:.0f} s); output:\n{o.output[-2000:]}")
    if o.code < 0:
        pytest.fail(f"{case.id}: killed by {signal.Signals(-o.code).name}; output:\n{o.output[-2000:]}")
    assert o.code == 0, f"{case.id}: exit {o.code} after {o.seconds:.1f} s:\n{o.output[-2000:]}"


def test_the_battery_covers_issue_10() -> None:
    """The case list keeps at least the issue's cases (ids are unique)."""
    ids = [c.id for c in CASES]
    assert len(ids) == len(set(ids))
    assert len(ids) >= 60, len(ids)
