#!/usr/bin/env python3
"""Side-by-side: flexinv's box-constrained LSQ vs scipy.optimize.lsq_linear
(methods 'bvls' and 'trf') on the SAME problem, the constrained approach (CA)
of Jetto, Orsini & Romagnoli, section V (l = 120, d = 3, t_s' = 0.01, |u| <= 4).

Usage:  bench/compare_scipy.py [--bench build/release/bench/bench_pseudo] [--repeats 5]

It runs the C++ benchmark (BM_BoxSolve and BM_Pipeline) with FLEXINV_EXPORT_LSQ
set, so the benchmark writes the CA problem and its own solution to a file:

    8 bytes magic b"FXLSQ1\\0\\0", int64 m, int64 n,
    D (m*n float64, column-major), b (m), lo (n), hi (n),
    x_cpp (n), then [wall time of one C++ solve (s), KKT residual, iterations]

then solves the problem with scipy, times it (best of --repeats), and prints
the ratio of wall times and the relative difference of the solutions.
Needs numpy and scipy (.venv: scripts/deps --python).
"""
import argparse
import json
import os
import pathlib
import subprocess
import sys
import tempfile
import time

# one BLAS thread, like the C++ side, so CPU times compare
for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import numpy as np  # noqa: E402
from scipy.optimize import lsq_linear  # noqa: E402


def load(path):
    raw = pathlib.Path(path).read_bytes()
    assert raw[:6] == b"FXLSQ1", "not an FXLSQ1 file"
    m, n = np.frombuffer(raw[8:24], dtype=np.int64)
    v = np.frombuffer(raw[24:], dtype=np.float64)
    o = 0
    D = v[o:o + m * n].reshape((n, m)).T.copy(); o += m * n
    b = v[o:o + m].copy(); o += m
    lo = v[o:o + n].copy(); o += n
    hi = v[o:o + n].copy(); o += n
    x = v[o:o + n].copy(); o += n
    t_cpp, kkt, its = v[o:o + 3]
    return D, b, lo, hi, x, t_cpp, kkt, int(its)


def scipy_solve(D, b, lo, hi, method, repeats):
    # lsq_linear needs lo < hi strictly: fixed unknowns (lo == hi) are eliminated.
    fixed = lo == hi
    bb = b - D[:, fixed] @ lo[fixed]
    Df = D[:, ~fixed]
    best, best_cpu, res = np.inf, np.inf, None
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        res = lsq_linear(Df, bb, bounds=(lo[~fixed], hi[~fixed]), method=method, tol=1e-12,
                         lsmr_tol="auto", max_iter=None if method == "bvls" else 10000)
        best = min(best, time.perf_counter() - t0)
        best_cpu = min(best_cpu, time.process_time() - c0)
    x = lo.copy()
    x[~fixed] = res.x
    return x, best, best_cpu, res


def main():
    root = pathlib.Path(__file__).resolve().parents[1]
    ap = argparse.ArgumentParser()
    ap.add_argument("--bench", default=str(root / "build/release/bench/bench_pseudo"))
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()

    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "ca_problem.bin")
        env = dict(os.environ, FLEXINV_EXPORT_LSQ=path)
        out = subprocess.run([args.bench, "--benchmark_filter=BM_(BoxSolve|Pipeline|BuildDesign|BuildRhs)/120/3$",
                              "--benchmark_format=json"], env=env, check=True, capture_output=True, text=True)
        bench = {b["name"]: b for b in json.loads(out.stdout)["benchmarks"]}
        D, b, lo, hi, x_cpp, t_cpp_once, kkt, its = load(path)

    def sec(name, key="real_time"):
        r = bench[name]
        scale = {"ms": 1e-3, "us": 1e-6, "ns": 1e-9, "s": 1.0}[r["time_unit"]]
        return r[key] * scale

    t_solve, c_solve = sec("BM_BoxSolve/120/3"), sec("BM_BoxSolve/120/3", "cpu_time")
    t_pipe, c_pipe = sec("BM_Pipeline/120/3"), sec("BM_Pipeline/120/3", "cpu_time")
    t_design, t_rhs = sec("BM_BuildDesign/120/3"), sec("BM_BuildRhs/120/3")
    print(f"load average now: {os.getloadavg()[0]:.1f} on {os.cpu_count()} CPUs (wall times suffer under load; CPU times less)")
    print(f"CA problem: D is {D.shape[0]} x {D.shape[1]}, {int(np.sum(lo == hi))} fixed unknowns, "
          f"{int(np.sum(np.isfinite(lo) & (lo < hi)))} bounded")
    print(f"flexinv box LSQ: {t_solve * 1e3:.3f} ms wall, {c_solve * 1e3:.3f} ms CPU per solve (Google Benchmark), "
          f"{its} active-set changes, KKT residual {kkt:.2e}")
    print(f"flexinv build D, D^T D: {t_design * 1e3:.3f} ms; b, D^T b: {t_rhs * 1e3:.3f} ms")
    print(f"flexinv whole CA pipeline (D, D^T D, b, solve): {t_pipe * 1e3:.3f} ms wall, {c_pipe * 1e3:.3f} ms CPU")
    obj_cpp = np.sum((D @ x_cpp - b) ** 2)
    rows = []
    for method in ("bvls", "trf"):
        x, t, tc, res = scipy_solve(D, b, lo, hi, method, args.repeats)
        rel = np.max(np.abs(x - x_cpp)) / np.max(np.abs(x_cpp))
        obj = np.sum((D @ x - b) ** 2)
        rows.append((method, t, tc, rel))
        print(f"scipy lsq_linear {method:4s}: {t * 1e3:9.2f} ms wall, {tc * 1e3:9.2f} ms CPU; ratio scipy/flexinv "
              f"solve {t / t_solve:7.1f}x wall, {tc / c_solve:7.1f}x CPU (pipeline {t / t_pipe:6.1f}x wall); "
              f"max|x - x_cpp|/max|x_cpp| = {rel:.2e}; objective {obj:.15e} (flexinv {obj_cpp:.15e}); "
              f"status {res.status}, nit {res.nit}")
    fastest = min(rows, key=lambda r: r[1])
    print(f"fastest scipy method: {fastest[0]}, {fastest[1] / t_solve:.1f}x (wall) / "
          f"{fastest[2] / c_solve:.1f}x (CPU) slower than the flexinv solve; relative solution difference "
          f"{fastest[3]:.2e}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
