"""Wall time of the comparison's robustness sweep on Dask LocalClusters of 1 and
2 worker processes (1 thread each), against the serial run in this process;
checks the percentiles are identical each time.

    python bench/sweep_dask.py [runs=10000] [repeats=3]

Prints wall-time medians and the speed-up of 2 workers over 1. The workers'
one-off preparation (reading the scenario, running the comparison once for the
commands) is done before the timed part and reported separately.
"""

import sys
import time
from pathlib import Path
from statistics import median

from flexinv import sweep as fs

SCENARIO = str(Path(__file__).resolve().parents[1] / "scenarios" / "compare-piazzi-visioli.json")


def main():
    runs = int(sys.argv[1]) if len(sys.argv) > 1 else 10000
    repeats = int(sys.argv[2]) if len(sys.argv) > 2 else 3
    t0 = time.perf_counter()
    fs._prepared(SCENARIO, runs, None)
    prep = time.perf_counter() - t0
    serial = fs.sweep_serial(SCENARIO, runs=runs)
    print(f"{runs} runs; preparation (comparison for the commands) {prep:.2f} s per process")
    print(f"serial, this process          {serial.wall_time_s:8.2f} s")
    from dask.distributed import Client, LocalCluster
    walls = {}
    for workers in (1, 2):
        with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                          dashboard_address=None) as cluster, Client(cluster) as client:
            times = []
            for _ in range(repeats):
                r = fs.sweep(SCENARIO, runs=runs, client=client, shards=8 * workers)
                assert fs.same_percentiles(r, serial), "percentiles differ from the serial run"
                times.append(r.wall_time_s)
            walls[workers] = median(times)
            print(f"LocalCluster {workers} worker(s), {8 * workers} tasks  {walls[workers]:8.2f} s "
                  f"(median of {repeats}: {', '.join(f'{t:.2f}' for t in times)}); percentiles identical")
    print(f"speed-up 2 workers / 1 worker: {walls[1] / walls[2]:.2f}x")


if __name__ == "__main__":
    main()
