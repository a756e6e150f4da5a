"""lwa4.sweep on Ray (a local instance, 2 CPUs): the table equals the local backend's bit
for bit whatever the batching, and a worker killed mid-sweep costs only its batch, which
Ray retries."""

from __future__ import annotations

import os

import pytest
import ray

import lwa4
from test_sweep import SPEC, assert_same_table


@pytest.fixture(scope="module")
def local_ray():
    ray.init(num_cpus=2, include_dashboard=False, logging_level="error")
    yield
    ray.shutdown()


SMALL = {**SPEC, "samples": 4}  # 8 runs


def test_ray_equals_local_bit_for_bit(local_ray):
    local = lwa4.sweep(SMALL, frame=False)
    for batch in (None, 3):
        on_ray = lwa4.sweep(SMALL, backend="ray", batch_size=batch, frame=False)
        assert_same_table(local, on_ray)
    t = lwa4.sweep(SMALL, backend="ray")
    assert list(t["index"]) == list(range(8)) and t["error"].isna().all()


def test_a_killed_worker_costs_only_its_runs(local_ray, tmp_path):
    marker = str(tmp_path / "killed")

    def dies_once(spec_json, indices):
        # The batch holding run 4 kills its worker process the first time it runs.
        if 4 in indices and not os.path.exists(marker):
            open(marker, "w").close()
            os.kill(os.getpid(), 9)
        return lwa4.sweep_batch(spec_json, indices)

    local = lwa4.sweep(SMALL, frame=False)
    on_ray = lwa4.sweep(SMALL, backend="ray", batch_size=2, max_retries=2, runner=dies_once, frame=False)
    assert os.path.exists(marker), "the worker was not killed"
    assert_same_table(local, on_ray)
    # Without retries the lost batch is an error, not a silently short table.
    os.remove(marker)
    with pytest.raises(ray.exceptions.RayError):
        lwa4.sweep(SMALL, backend="ray", batch_size=2, max_retries=0, runner=dies_once)
