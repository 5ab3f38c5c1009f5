"""A robustness sweep (perturbed true plants × every method of flexinv-compare)
fanned out over Dask: a LocalCluster by default, or a real cluster.

    python examples/python/sweep_dask.py [runs] [scheduler-address]

With an address (e.g. tcp://10.0.0.5:8786, from `dask scheduler` on one host
and `dask worker tcp://10.0.0.5:8786 --nthreads 1` on each worker host; every
host needs flexinv installed and the scenario at the same path), the same
call runs there. The percentiles equal the serial run's exactly.
"""

import sys
from pathlib import Path

from flexinv import sweep as fs

SCENARIO = str(Path(__file__).resolve().parents[2] / "scenarios" / "compare-piazzi-visioli.json")

if __name__ == "__main__":
    runs = int(sys.argv[1]) if len(sys.argv) > 1 else 400
    address = sys.argv[2] if len(sys.argv) > 2 else None
    result = fs.sweep(SCENARIO, runs=runs, address=address, n_workers=2)
    print(f"{runs} runs in {result.tasks} tasks on {result.workers} workers: {result.wall_time_s:.2f} s")
    for method, p in result.percentiles.items():
        st, rv = p["settle_time_s"], p["residual_vibration"]
        print(f"  {method:16s} settle p50 {st['p50']:.4f} s  p95 {st['p95']:.4f} s   "
              f"residual p95 {rv['p95']:.3e}")
    serial = fs.sweep_serial(SCENARIO, runs=runs)
    print("same percentiles as the serial run:", fs.same_percentiles(result, serial))
