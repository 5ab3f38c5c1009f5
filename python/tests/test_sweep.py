"""The Dask sweep: a LocalCluster of 2 worker processes gives the serial run's
percentiles (and runs) exactly, with the same seeds; shards merge exactly."""

import numpy as np
import pytest

import flexinv
from flexinv import sweep as fs
from conftest import SCENARIOS

SCENARIO = str(SCENARIOS / "compare-piazzi-visioli.json")
RUNS = 240


@pytest.fixture(scope="module")
def serial():
    return fs.sweep_serial(SCENARIO, runs=RUNS)


def test_serial_sweep_is_a_function_of_the_seed(serial):
    assert len(serial.data) == RUNS and serial.data.total_runs == RUNS
    # run k's plant parameters are (seed, k) only: a shard draws the same
    sc = flexinv.read_compare_scenario(SCENARIO)
    for k in (0, 7, RUNS - 1):
        kf, kd = flexinv.sweep_parameters(sc.sweep, k)
        assert (serial.data.frequency_scale[k], serial.data.damping_scale[k]) == (kf, kd)
    assert "exact_inversion" in serial.data.methods and "zv" in serial.data.methods


def test_percentiles_are_numpys_linear_rule(serial):
    # an independent computation of the same percentiles (finite entries; inf sorts last)
    settle = serial.data.settle_time
    for j, name in enumerate(serial.data.methods):
        col = settle[:, j]
        col = col[~np.isnan(col)]
        p = serial.percentiles[name]["settle_time_s"]
        assert p["p50"] == pytest.approx(np.percentile(col, 50), rel=1e-15, abs=0) or np.isinf(p["p50"])
        assert p["max"] == np.max(col)


def test_dask_local_cluster_of_two_workers_equals_the_serial_run(serial):
    pytest.importorskip("dask.distributed")
    result = fs.sweep(SCENARIO, runs=RUNS, n_workers=2, threads_per_worker=1, shards=6)
    assert result.workers == 2 and result.tasks == 6
    assert fs.same_percentiles(result, serial)
    assert np.array_equal(result.data.settle_time, serial.data.settle_time, equal_nan=True)
    assert np.array_equal(result.data.residual_vibration, serial.data.residual_vibration, equal_nan=True)
    assert list(result.data.run_index) == list(range(RUNS))


def test_shards_run_in_threads_equal_the_serial_run(serial):
    # the GIL is released in run_sweep: threads of one process run the shards concurrently
    from concurrent.futures import ThreadPoolExecutor
    with ThreadPoolExecutor(2) as pool:
        parts = list(pool.map(lambda i: fs.run_shard(SCENARIO, i, 4, RUNS), range(4)))
    merged = flexinv.merge_sweeps(parts)
    assert fs.same_percentiles(fs.SweepResult(merged, fs.summarize(merged), 0.0), serial)


def test_missing_shard_is_named():
    parts = [fs.run_shard(SCENARIO, i, 3, 30) for i in (0, 2)]
    with pytest.raises(flexinv.InvalidArgument):
        flexinv.merge_sweeps(parts)
