"""The measurement of the GIL-release tests (test_threads, test_sim): a call runs in a
worker thread while the main thread timestamps a pure-Python loop. If the call held the
GIL, no iteration could fall strictly inside the call's window."""

from __future__ import annotations

import threading
import time


def ticks_during(call, pause: float = 0.0) -> tuple[float, float, list[float]]:
    """Runs ``call()`` in a worker thread; returns its ``(start, end)`` times and the main
    thread's loop timestamps strictly inside them (the loop sleeps ``pause`` s a turn)."""
    window: list[float] = []

    def work():
        window.append(time.perf_counter())
        call()
        window.append(time.perf_counter())

    ticks: list[float] = []
    t = threading.Thread(target=work)
    t.start()
    while t.is_alive():
        ticks.append(time.perf_counter())
        if pause:
            time.sleep(pause)
    t.join()
    start, end = window
    return start, end, [x for x in ticks if start < x < end]
