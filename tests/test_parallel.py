"""The one parallel runner: job order kept, the initializer run in every worker, one thread."""

import os

import pytest

from drake_cassie.parallel import WorkerPool, parallel_map

_SETTING = {}


def _remember(value) -> None:
    _SETTING["value"] = value


def _job(x: int) -> tuple:
    import torch
    return x * x, _SETTING.get("value"), os.getpid(), torch.get_num_threads()


@pytest.mark.parametrize("workers", [1, 2])
def test_results_come_back_in_job_order_with_the_initializer_run(workers):
    with WorkerPool(workers, initializer=_remember, initargs=("ready",)) as pool:
        first = pool.map(_job, range(8))
        second = pool.map(_job, range(3))
    assert [r[0] for r in first] == [x * x for x in range(8)]
    assert [r[0] for r in second] == [0, 1, 4]
    assert {r[1] for r in first + second} == {"ready"}
    pids = {r[2] for r in first + second}
    if workers == 2:
        assert os.getpid() not in pids and len(pids) <= 2  # the same workers across calls
        assert {r[3] for r in first} == {1}
    else:
        assert pids == {os.getpid()}


def test_parallel_map_and_bad_worker_counts():
    assert [r[0] for r in parallel_map(_job, [3, 4], workers=2)] == [9, 16]
    assert parallel_map(_job, [], workers=2) == []
    with pytest.raises(ValueError, match="workers must be at least 1; got 0"):
        WorkerPool(0)
