"""Robustness sweeps of ``flexinv-compare`` on Dask (``dask.distributed``).

A sweep measures every method of a comparison scenario (the input shapers and
Piazzi & Visioli's exact inversion) on ``runs`` perturbed true plants. Run
``k`` draws its plant from a counter-based generator of ``(seed, k)``, so the
sweep splits into shards (runs ``k ≡ i (mod shards)``) that compute exactly
what the single run computes; :func:`flexinv.merge_sweeps` joins them and the
percentiles equal the serial run's bit for bit.

:func:`sweep` runs the shards as tasks on a Dask cluster: a ``LocalCluster``
by default, or any running scheduler (``address="tcp://host:8786"``) or an
existing ``distributed.Client``. Each task runs in C++ with the GIL released.
"""

from __future__ import annotations

import functools
import math
import time
from dataclasses import dataclass, field
from typing import Dict, Optional

from . import _flexinv as _fx

__all__ = ["SweepResult", "sweep", "sweep_serial", "run_shard", "summarize"]


@dataclass
class SweepResult:
    """A merged sweep and its percentiles per method."""

    data: "_fx.SweepData"
    percentiles: Dict[str, Dict[str, Dict[str, float]]]
    wall_time_s: float
    tasks: int = 1
    workers: int = 1
    task_wall_times_s: list = field(default_factory=list)


@functools.lru_cache(maxsize=8)
def _prepared(path: str, runs: Optional[int], seed: Optional[int]):
    """The scenario and the commands of its methods, once per worker process."""
    sc = _fx.read_compare_scenario(path)
    spec = sc.sweep
    if runs is not None:
        spec.runs = int(runs)
    if seed is not None:
        spec.seed = int(seed)
    sc.sweep = spec
    if sc.sweep.runs <= 0:
        raise _fx.InvalidArgument(
            f"sweep: {path} has no sweep (sweep.runs = 0); pass runs=N to sweep N perturbed plants")
    commands = _fx.run_comparison(sc).commands()
    return sc, commands


def run_shard(path: str, shard: int, shards: int, runs: Optional[int] = None,
              seed: Optional[int] = None) -> "_fx.SweepData":
    """Runs shard ``shard`` of ``shards`` of the sweep of scenario ``path`` (one task)."""
    sc, commands = _prepared(path, runs, seed)
    return _fx.run_sweep(sc, commands, shard, shards)


def summarize(data: "_fx.SweepData") -> Dict[str, Dict[str, Dict[str, float]]]:
    """Per method, the percentiles of settle time and residual vibration
    (the same figures as the ``sweep`` object of flexinv-compare's summary.json)."""
    out = {}
    settle, resid = data.settle_time, data.residual_vibration
    for j, name in enumerate(data.methods):
        a = _fx.percentiles(settle[:, j].tolist())
        b = _fx.percentiles(resid[:, j].tolist())
        out[name] = {
            "settle_time_s": {"p50": a.p50, "p95": a.p95, "max": a.max,
                              "not_settled": a.infinite, "failed": a.failed},
            "residual_vibration": {"p50": b.p50, "p95": b.p95, "max": b.max, "failed": b.failed},
        }
    return out


def sweep_serial(path: str, runs: Optional[int] = None, seed: Optional[int] = None) -> SweepResult:
    """The whole sweep in this process, as one shard (the reference result)."""
    start = time.perf_counter()
    data = run_shard(path, 0, 1, runs, seed)
    return SweepResult(data, summarize(data), time.perf_counter() - start)


def sweep(path: str, runs: Optional[int] = None, seed: Optional[int] = None, *,
          client=None, address: Optional[str] = None, n_workers: int = 2,
          threads_per_worker: int = 1, shards: Optional[int] = None) -> SweepResult:
    """The sweep of scenario ``path`` fanned out over a Dask cluster.

    client: an existing ``distributed.Client`` (used as is);
    address: a scheduler address such as ``"tcp://10.0.0.5:8786"`` (a real cluster);
    neither: a ``LocalCluster`` of ``n_workers`` processes with ``threads_per_worker``
    threads each, closed on return.
    shards: number of tasks (default: 4 per worker thread, for load balance).
    Every worker needs flexinv installed and the scenario file at the same path.
    The result's percentiles equal :func:`sweep_serial`'s exactly (same seed).
    """
    from dask.distributed import Client, LocalCluster  # imported only when used

    own_cluster = None
    own_client = None
    if client is None:
        if address is not None:
            own_client = client = Client(address)
        else:
            own_cluster = LocalCluster(n_workers=n_workers, threads_per_worker=threads_per_worker,
                                       processes=True, dashboard_address=None)
            own_client = client = Client(own_cluster)
    try:
        threads = sum(client.nthreads().values()) or 1
        n = int(shards) if shards is not None else 4 * threads
        sc, _ = _prepared(path, runs, seed)  # validates here, before any task is sent
        n = max(1, min(n, sc.sweep.runs))
        # warm every worker's cache (scenario + commands) outside the timed part
        client.run(_warm, path, runs, seed)
        start = time.perf_counter()
        futures = [client.submit(_timed_shard, path, i, n, runs, seed, pure=False) for i in range(n)]
        parts = client.gather(futures)
        wall = time.perf_counter() - start
        data = _fx.merge_sweeps([p for p, _ in parts])
        return SweepResult(data, summarize(data), wall, tasks=n, workers=len(client.nthreads()),
                           task_wall_times_s=[t for _, t in parts])
    finally:
        if own_client is not None:
            own_client.close()
        if own_cluster is not None:
            own_cluster.close()


def _warm(path, runs, seed):
    _prepared(path, runs, seed)  # the result stays in the worker


def _timed_shard(path, shard, shards, runs, seed):
    start = time.perf_counter()
    d = run_shard(path, shard, shards, runs, seed)
    return d, time.perf_counter() - start


def same_percentiles(a: SweepResult, b: SweepResult) -> bool:
    """True when every percentile is bit-identical (NaN equal to NaN)."""
    def eq(x, y):
        return (x == y) or (isinstance(x, float) and isinstance(y, float) and math.isnan(x) and math.isnan(y))
    return a.percentiles.keys() == b.percentiles.keys() and all(
        eq(a.percentiles[m][q][k], b.percentiles[m][q][k])
        for m in a.percentiles for q in a.percentiles[m] for k in a.percentiles[m][q])
