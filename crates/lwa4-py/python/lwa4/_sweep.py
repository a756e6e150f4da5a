"""``lwa4.sweep``: run a sweep (``lwa4.Sweep``) locally or on a Ray cluster, as a table.

Every backend runs the same Rust code per index (``Sweep.run``), and every run is a
function of the sweep and its index, so the table is bitwise the same whatever the
backend, the number of workers, the batching or the order (``Sweep.TIMING`` columns, the
wall-clock times, aside).

- ``backend="local"``: one call, the GIL released, rayon on every core of this machine
  (``RAYON_NUM_THREADS`` limits it).
- ``backend="ray"``: the indices are cut into batches (``batch_size``; by default about
  four batches per CPU of the cluster, so scheduling costs little next to the runs), each
  a Ray task that rebuilds the sweep from its JSON and runs its batch in one thread. A
  task whose worker dies is retried by Ray (``max_retries``): a lost worker costs only its
  batch's runs, run again. Connects to ``address`` (``"auto"``, ``"ray://host:10001"``)
  unless Ray is already initialised; without an address a local Ray instance is started.

The result is a pandas ``DataFrame`` (one row per run, in index order: ``index``, one
column per axis, ``Sweep.METRICS``, ``error``: missing — None, or NaN in a pandas string
column — for a run that ran to its end), or with ``frame=False`` a dict of lists
(``pandas`` is then not needed; with ``frame=True`` and no pandas an ``ImportError``
says so).
"""

from __future__ import annotations

import logging
import math
from typing import Any

from lwa4._lwa4 import Sweep


def sweep_batch(spec_json: str, indices: list[int]) -> dict[str, list[Any]]:
    """Runs ``indices`` of the sweep ``spec_json`` (``Sweep.to_json()``) and returns the
    rows as columns: what every backend runs for one batch."""
    return Sweep.from_json(spec_json).run(list(indices), jobs=1)


def _concat(parts: list[dict[str, list[Any]]], columns: list[str]) -> dict[str, list[Any]]:
    out: dict[str, list[Any]] = {c: [] for c in columns}
    for p in parts:
        for c in columns:
            out[c].extend(p[c])
    return out


def _frame(cols: dict[str, list[Any]], frame: bool) -> Any:
    if not frame:
        return cols
    try:
        import pandas as pd  # type: ignore[import-untyped]
    except ImportError as e:  # pragma: no cover - pandas is a test requirement
        raise ImportError(
            "lwa4.sweep returns a pandas DataFrame: install pandas, or pass frame=False for a dict of columns"
        ) from e
    return pd.DataFrame(cols)


def sweep(
    spec: Any,
    backend: str = "local",
    address: str | None = None,
    batch_size: int | None = None,
    max_retries: int = 3,
    frame: bool = True,
    runner: Any = None,
) -> Any:
    """Runs every run of a sweep and returns its table (see the module docs).

    ``spec``: an ``lwa4.Sweep``, its dict, or the path of a ``.json``/``.toml`` sweep file.
    ``backend``: ``"local"`` or ``"ray"``; ``address``: the Ray cluster (``backend="ray"``
    only). ``batch_size``: runs per Ray task. ``max_retries``: Ray's retries of a task
    whose worker died. ``frame``: a pandas DataFrame (default) or a dict of lists.
    ``runner``: the function each Ray task calls, ``(spec_json, indices) -> columns``
    (default ``sweep_batch``; a wrapper may add logging or fault injection).

    >>> import lwa4
    >>> t = lwa4.sweep({"base": "free_motion", "axes": [
    ...     {"path": "controller.gains.kn", "values": [50, 100]},
    ...     {"path": "sim.duration", "values": [0.02]}]})
    >>> list(t["controller.gains.kn"]), list(t["error"])
    ([50, 100], [None, None])
    """
    s = spec if isinstance(spec, Sweep) else Sweep(spec)
    columns = ["index", *s.columns, *Sweep.METRICS, "error"]
    n = len(s)
    if backend == "local":
        if address is not None:
            raise ValueError("address: only the 'ray' backend connects to a cluster")
        return _frame(s.run(), frame)
    if backend != "ray":
        raise ValueError(f"backend: unknown name {backend!r}; expected one of 'local', 'ray'")
    try:
        import ray
    except ImportError as e:
        raise ImportError("backend='ray' needs Ray: pip install 'ray>=2.9'") from e
    if not isinstance(max_retries, int) or max_retries < 0:
        raise ValueError(f"max_retries: expected an int >= 0, got {max_retries!r}")
    if not ray.is_initialized():
        ray.init(address=address, include_dashboard=False, logging_level=logging.WARNING)
    elif address is not None:
        raise ValueError("address: Ray is already initialised (ray.shutdown() first to connect elsewhere)")
    if batch_size is None:
        cpus = max(1, int(ray.cluster_resources().get("CPU", 1)))
        batch_size = max(1, math.ceil(n / (4 * cpus)))
    if not isinstance(batch_size, int) or batch_size < 1:
        raise ValueError(f"batch_size: expected an int >= 1, got {batch_size!r}")
    fn = runner if runner is not None else sweep_batch
    # One CPU per task, and one thread in it (``sweep_batch``: ``jobs=1``).
    task = ray.remote(fn).options(num_cpus=1, max_retries=max_retries)
    text = ray.put(s.to_json())
    batches = [list(range(a, min(a + batch_size, n))) for a in range(0, n, batch_size)]
    parts = ray.get([task.remote(text, b) for b in batches])
    return _frame(_concat(parts, columns), frame)


__all__ = ["sweep", "sweep_batch"]

