"""Cost of calling flexinv from Python against the same C++ call in Google
Benchmark: the minimum-time search (bench_analytic BM_search_seed000/1:
expansion + certified τ* search on Piazzi & Visioli's Table II plant) and one
CA transition of Jetto, Orsini & Romagnoli on an inverter built once
(bench_pseudo BM_SolveTransition/120/3).

    python bench/python_overhead.py [BUILD_DIR]     (default build/release)

Reports CPU-time medians of 10 repetitions on each side and their ratios.
"""

import json
import subprocess
import sys
import time
from pathlib import Path
from statistics import median

import numpy as np

import flexinv

ROOT = Path(__file__).resolve().parents[1]


def cpu_per_call(f, min_time=0.3):
    """CPU seconds per call of f, timed over ≥ min_time s (one repetition)."""
    n, t = 1, 0.0
    while True:
        t0 = time.process_time()
        for _ in range(n):
            f()
        t = time.process_time() - t0
        if t >= min_time:
            return t / n
        n = max(2 * n, int(n * min_time / max(t, 1e-9)) + 1)


def python_side(reps=10):
    g = flexinv.ZpkPlant.with_dc_gain(np.array([9.31, -6.93], complex),
                                      np.array([-1.16 + 2.99j, -1.16 - 2.99j]), 0.1 / 0.083)
    lim = flexinv.HubLimits(-1e-3, 0.084, 1.0, 2.0)
    ms = flexinv.MinTimeSettings()

    def search():
        flexinv.minimum_time(flexinv.InverseExpansion.from_plant(g), 2, 0.1, lim, ms)

    plant = flexinv.TransferFunction.from_coefficients(
        np.array([-0.295, 0, 98.736, 0, 3331956.636]),
        np.array([1, 0, 19015.243, 0, 25179356.808, 0, 0], float)).to_state_space()
    poles = np.array([-573.2, -3.435 + 60j, -3.435 - 60j, -3.445 + 3.456j, -3.445 - 3.456j, -0.5858, -1])
    loop = flexinv.servo_design(plant, poles).closed_loop
    s = flexinv.PseudoSettings()
    s.control_points, s.degree, s.transient_time, s.sample_step, s.u_min, s.u_max = 120, 3, 15, 0.01, -4, 4
    inv = flexinv.PseudoInverter(loop, s)
    desired = flexinv.DesiredPath.s_curve(0.0, 0.3, 0.0, 1.0)

    def ca():
        inv.solve(flexinv.Approach.CONSTRAINED, desired)

    return {"search": median(cpu_per_call(search) for _ in range(reps)),
            "ca": median(cpu_per_call(ca) for _ in range(reps))}


def cpp_side(build, name, filt):
    exe = build / "bench" / name
    out = subprocess.run([str(exe), f"--benchmark_filter={filt}", "--benchmark_repetitions=10",
                          "--benchmark_report_aggregates_only=true", "--benchmark_format=json"],
                         check=True, capture_output=True, text=True).stdout
    for b in json.loads(out)["benchmarks"]:
        if b.get("aggregate_name") == "median":
            scale = {"ns": 1e-9, "us": 1e-6, "ms": 1e-3, "s": 1.0}[b["time_unit"]]
            return b["cpu_time"] * scale
    raise RuntimeError(f"no median for {filt}")


if __name__ == "__main__":
    build = Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "build" / "release"
    py = python_side()
    cpp = {"search": cpp_side(build, "bench_analytic", "BM_search_seed000/1$"),
           "ca": cpp_side(build, "bench_pseudo", "BM_SolveTransition/120/3$")}
    print(f"{'call':40s} {'C++ CPU':>12s} {'Python CPU':>12s} {'ratio':>7s}")
    for key, label, target in (("search", "minimum-time search (P&V Table II)", 2.0),
                               ("ca", "CA transition solve (JOR, l = 120)", 1.5)):
        r = py[key] / cpp[key]
        print(f"{label:40s} {cpp[key] * 1e6:10.1f}us {py[key] * 1e6:10.1f}us {r:7.3f}  (target <= {target})")
