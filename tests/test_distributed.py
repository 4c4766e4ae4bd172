"""Dask helpers: chunking, in-process default without Dask, LocalCluster equality, errors."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import halfcar_env as hc
from halfcar_env.util.distributed import (
    DistributedError,
    chunk_bounds,
    chunked_map,
    dask_client,
    map_tasks,
    total_threads,
)

REPO = Path(__file__).resolve().parents[1]


def _objectives(X: np.ndarray, speed: float) -> np.ndarray:
    road = hc.Road.iso8608("ABC", segment_length=20.0, seed=3)
    return hc.evaluate_designs(X, road, speed)


def _fail_on_two(x: int) -> int:
    if x == 2:
        raise ValueError("task two failed")
    return x * 10


@pytest.mark.parametrize("n,k", [(200, 3), (5, 8), (1, 1), (17, 4)])
def test_chunk_bounds_cover_the_range_in_order(n: int, k: int) -> None:
    b = chunk_bounds(n, k)
    assert len(b) == min(n, k)
    assert b[0][0] == 0 and b[-1][1] == n
    assert all(lo < hi for lo, hi in b) and all(b[i][1] == b[i + 1][0] for i in range(len(b) - 1))
    sizes = [hi - lo for lo, hi in b]
    assert max(sizes) - min(sizes) <= 1


def test_chunk_bounds_rejects_nonsense() -> None:
    with pytest.raises(ValueError):
        chunk_bounds(10, 0)
    with pytest.raises(ValueError):
        chunk_bounds(-1, 2)


@pytest.mark.slow
def test_in_process_default_imports_no_dask() -> None:
    code = (
        "import sys, numpy as np\n"
        "from halfcar_env.util.distributed import chunked_map, map_tasks, dask_client\n"
        "with dask_client() as c: assert c is None\n"
        "assert chunked_map(np.square, np.arange(4.0)).tolist() == [0, 1, 4, 9]\n"
        "assert map_tasks(abs, [-1, 2]) == [1, 2]\n"
        "assert 'distributed' not in sys.modules and 'dask' not in sys.modules, 'dask imported'\n"
    )
    r = subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr


@pytest.mark.slow
def test_local_cluster_matches_in_process_bit_for_bit() -> None:
    rng = np.random.default_rng(11)
    X = hc.DESIGN_LOWER + rng.random((37, 6)) * (hc.DESIGN_UPPER - hc.DESIGN_LOWER)
    expected = chunked_map(_objectives, X, 24.4)
    with dask_client(workers=2, processes=False) as client:
        assert total_threads(client) == 2
        for k in (1, 3, 5):
            np.testing.assert_array_equal(chunked_map(_objectives, X, 24.4, client=client, n_chunks=k), expected)
        results = []
        assert map_tasks(abs, [-3, 1, -2], client=client, on_result=lambda i, r: results.append(i)) == [3, 1, 2]
        assert sorted(results) == [0, 1, 2]
        with pytest.raises(ValueError, match="task two failed"):
            map_tasks(_fail_on_two, [1, 2, 3], client=client)


@pytest.mark.slow
def test_bad_cluster_requests() -> None:
    with pytest.raises(ValueError, match="not both"):
        with dask_client(workers=2, scheduler="tcp://127.0.0.1:1"):
            pass
    with pytest.raises(ValueError, match="workers must be an int >= 1"):
        with dask_client(workers=0):
            pass
    with pytest.raises(DistributedError, match="cannot connect"):
        with dask_client(scheduler="tcp://127.0.0.1:1", timeout=1.0):
            pass


def test_existing_scheduler_address() -> None:
    from distributed import LocalCluster

    X = hc.DESIGN_LOWER + np.random.default_rng(2).random((9, 6)) * (hc.DESIGN_UPPER - hc.DESIGN_LOWER)
    with LocalCluster(n_workers=1, threads_per_worker=2, processes=False, dashboard_address=None) as cluster:
        with dask_client(scheduler=cluster.scheduler_address, timeout=10) as client:
            assert total_threads(client) == 2
            np.testing.assert_array_equal(chunked_map(_objectives, X, 20.0, client=client), _objectives(X, 20.0))
        assert len(cluster.scheduler.workers) == 1  # joining never shuts an existing cluster down
