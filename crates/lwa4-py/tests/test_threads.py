"""Batch calls release the GIL; concurrent Python threads cannot break a Robot."""

from __future__ import annotations

import threading

import numpy as np

import lwa4
from gil_window import ticks_during


def test_batch_releases_the_gil():
    """While a batch runs in a worker thread, the main thread keeps running Python.

    The worker timestamps the start and end of one long ``mass_matrix_batch``; the main
    thread timestamps every iteration of a pure-Python loop. If the call held the GIL, no
    iteration could fall strictly inside the call's window.
    """
    r = lwa4.Robot.lwa4()
    qs = np.random.default_rng(0).uniform(-3, 3, (100_000, 7))
    start, end, ticks = ticks_during(lambda: r.mass_matrix_batch(qs))
    inside = len(ticks)
    assert end - start > 0.02, "the batch was too short to tell"
    assert inside > 100, f"only {inside} main-thread iterations during a {end - start:.3f} s batch: GIL held?"


def test_concurrent_calls_and_setters_on_one_robot():
    """Eight threads hammer one Robot with per-call, batch and setter calls; every result
    equals the single-threaded one, and nothing raises."""
    r = lwa4.Robot.lwa4()
    ref = lwa4.Robot.lwa4()
    rng = np.random.default_rng(1)
    qs = rng.uniform(-3, 3, (64, 7))
    want_m = ref.mass_matrix_batch(qs)
    want_j = ref.jacobian_batch(qs)
    errors: list[BaseException] = []

    def reader(seed: int):
        try:
            for i in range(300):
                k = (seed * 31 + i) % len(qs)
                np.testing.assert_array_equal(r.mass_matrix(qs[k]), want_m[k])
                np.testing.assert_array_equal(r.jacobian(qs[k]), want_j[k])
                if i % 50 == 0:
                    np.testing.assert_array_equal(r.mass_matrix_batch(qs), want_m)
        except BaseException as e:  # noqa: BLE001 - reported below
            errors.append(e)

    def writer():
        try:
            for i in range(300):
                # Neither changes M or J: gravity and limits do not enter them.
                r.gravity_vector = (0.0, 0.0, -9.81 - 0.001 * (i % 3))
                r.set_limits(i % 7, velocity=1.0 + i)
        except BaseException as e:  # noqa: BLE001
            errors.append(e)

    threads = [threading.Thread(target=reader, args=(s,)) for s in range(6)]
    threads += [threading.Thread(target=writer) for _ in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors, errors[0]


def test_setter_during_a_batch_leaves_the_batch_on_its_model():
    r = lwa4.Robot.lwa4()
    qs = np.random.default_rng(2).uniform(-3, 3, (100_000, 7))
    want = lwa4.Robot.lwa4().gravity_batch(qs)
    out: list[np.ndarray] = []
    t = threading.Thread(target=lambda: out.append(r.gravity_batch(qs)))
    t.start()
    r.gravity_vector = (0.0, 0.0, -1.0)
    t.join()
    # The batch either started before the setter (old gravity) or after (new): never mixed.
    got = out[0]
    new = lwa4.Robot.lwa4()
    new.gravity_vector = (0.0, 0.0, -1.0)
    assert np.array_equal(got, want) or np.array_equal(got, new.gravity_batch(qs))
    np.testing.assert_array_equal(r.gravity_vector, [0.0, 0.0, -1.0])
