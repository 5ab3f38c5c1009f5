#!/usr/bin/env python3
"""Side-by-side: flexinv's generic box-constrained solver vs the QP solvers
DAQP, PIQP and ProxSuite on the SAME H, g and bounds: the constrained
approach (CA) of Jetto, Orsini & Romagnoli, section V (d = 3, t_s' = 0.01 s,
|u| <= 4) at l = 120, 240, 480 control points.

Usage:  bench/compare_qp.py [--bench build/release/bench/bench_pseudo] [--repeats 20] [--ells 120 240 480]

It runs the C++ benchmark BM_BoxSolveGeneric (solve_box_lsq_normal given
G = D^T D, g = D^T b and the bounds; its factorization included, no
refinement on D, since the peers see no D) with FLEXINV_EXPORT_QP set, so the
benchmark writes each problem as

    8 bytes magic b"FXQP1\\0\\0\\0", int64 n, G (n*n float64, column-major),
    g (n), lo (n), hi (n), x_cpp (n), then [b^T b, KKT residual, status]

Every peer solves  min 1/2 x^T G x - g^T x  s.t.  lo <= x <= hi  (unbounded
entries as +-1e20 where a peer wants finite numbers; the fixed entries lo = hi
are given to DAQP as equalities and eliminated, inside the timed call, for the
interior-point peers PIQP and ProxSuite, which call a fixed unknown infeasible). Times are the median CPU time of --repeats solves in this process,
setup (matrix copies, factorization) included, one BLAS thread; the C++ time
is Google Benchmark's median CPU time of the same problem. Accuracy: the KKT
residual of each answer on the same G and g (projected gradient, max norm,
relative to max(|g|_inf, max diag(G) |x|_inf)), and the distance between the
answers.
"""
import argparse
import json
import os
import pathlib
import subprocess
import sys
import tempfile
import time

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import numpy as np  # noqa: E402
import scipy.sparse as sp  # noqa: E402


def load(path):
    raw = pathlib.Path(path).read_bytes()
    assert raw[:5] == b"FXQP1", "not an FXQP1 file"
    n = int(np.frombuffer(raw[8:16], dtype=np.int64)[0])
    v = np.frombuffer(raw[16:], dtype=np.float64)
    o = 0
    G = v[o:o + n * n].reshape((n, n)).T.copy(); o += n * n
    g = v[o:o + n].copy(); o += n
    lo = v[o:o + n].copy(); o += n
    hi = v[o:o + n].copy(); o += n
    x = v[o:o + n].copy(); o += n
    btb, kkt, status = v[o:o + 3]
    return G, g, lo, hi, x, btb, kkt, int(status)


def kkt_rel(G, g, lo, hi, x):
    """Projected-gradient KKT residual of x on min 1/2 x'Gx - g'x, lo <= x <= hi, relative."""
    x = np.clip(x, lo, hi)  # what a user would do with a slightly infeasible answer
    w = g - G @ x  # -gradient
    free = (x > lo) & (x < hi)
    r = np.zeros_like(x)
    r[free] = np.abs(w[free])
    atlo = (x <= lo) & (lo < hi)
    athi = (x >= hi) & (lo < hi)
    r[atlo] = np.maximum(w[atlo], 0)
    r[athi] = np.maximum(-w[athi], 0)
    scale = max(np.max(np.abs(g)), np.max(np.diag(G)) * np.max(np.abs(x)), 1e-300)
    return np.max(r) / scale


def objective(G, g, btb, x):
    """||D x - b||^2 from the normal equations."""
    return float(x @ (G @ x) - 2 * g @ x + btb)


def snapped(lo, hi, x, rel=1e-9):
    """x with entries within rel * (1 + |bound|) of a bound put on it (interior-point answers)."""
    x = np.clip(x, lo, hi)
    with np.errstate(invalid="ignore"):
        x = np.where(np.isfinite(lo) & (np.abs(x - lo) <= rel * (1 + np.abs(lo))), lo, x)
        return np.where(np.isfinite(hi) & (np.abs(x - hi) <= rel * (1 + np.abs(hi))), hi, x)


def finite_bounds(lo, hi, big=1e20):
    return np.where(np.isinf(lo), -big, lo), np.where(np.isinf(hi), big, hi)


def run_daqp(G, g, lo, hi):
    import daqp
    from ctypes import c_double, c_int
    n = len(g)
    l, u = finite_bounds(lo, hi)
    H = np.ascontiguousarray(G, dtype=c_double)
    f = np.ascontiguousarray(-g, dtype=c_double)
    A = np.zeros((0, n), dtype=c_double)
    sense = np.zeros(n, dtype=c_int)
    sense[lo == hi] = 5  # equality (ACTIVE + IMMUTABLE)
    x, fval, exitflag, info = daqp.solve(H, f, A, np.ascontiguousarray(u, dtype=c_double),
                                        np.ascontiguousarray(l, dtype=c_double), sense)
    return np.asarray(x), exitflag


def eliminate_fixed(G, g, lo, hi):
    """The same QP on the unknowns that are not fixed (lo = hi): interior-point
    peers report a fixed unknown as primal infeasible."""
    fx = lo == hi
    keep = ~fx
    return keep, G[np.ix_(keep, keep)], g[keep] - G[np.ix_(keep, fx)] @ lo[fx], lo[keep], hi[keep]


def with_fixed(keep, lo, xr):
    x = lo.copy()
    x[keep] = xr
    return x


def run_piqp(G, g, lo, hi):
    keep, G, gr, lor, hir = eliminate_fixed(G, g, lo, hi)
    x, st = _run_piqp(G, gr, lor, hir)
    return with_fixed(keep, lo, x), st


def run_proxsuite(G, g, lo, hi):
    keep, G, gr, lor, hir = eliminate_fixed(G, g, lo, hi)
    x, st = _run_proxsuite(G, gr, lor, hir)
    return with_fixed(keep, lo, x), st


def _run_piqp(G, g, lo, hi):
    import piqp
    n = len(g)
    solver = piqp.DenseSolver()
    solver.settings.verbose = False
    solver.settings.eps_abs = 1e-10
    solver.settings.eps_rel = 1e-12
    solver.settings.max_iter = 1000
    solver.setup(np.asfortranarray(G), -g, x_l=lo, x_u=hi)  # PIQP takes infinite bounds
    status = solver.solve()
    return np.asarray(solver.result.x), str(status)


def _run_proxsuite(G, g, lo, hi):
    import proxsuite
    n = len(g)
    l, u = finite_bounds(lo, hi)
    qp = proxsuite.proxqp.dense.QP(n, 0, 0, True)  # box constraints only
    qp.settings.eps_abs = 1e-12
    qp.settings.eps_rel = 0
    qp.settings.verbose = False
    qp.init(G, -g, None, None, None, None, None, l, u)
    qp.solve()
    return np.asarray(qp.results.x), str(qp.results.info.status)


def timed(fn, args, repeats):
    times, out = [], None
    for _ in range(repeats):
        c0 = time.process_time()
        out = fn(*args)
        times.append(time.process_time() - c0)
    return out, float(np.median(times))


def main():
    root = pathlib.Path(__file__).resolve().parents[1]
    ap = argparse.ArgumentParser()
    ap.add_argument("--bench", default=str(root / "build/release/bench/bench_pseudo"))
    ap.add_argument("--repeats", type=int, default=20)
    ap.add_argument("--ells", type=int, nargs="+", default=[120, 240, 480])
    args = ap.parse_args()

    with tempfile.TemporaryDirectory() as tmp:
        env = dict(os.environ, FLEXINV_EXPORT_QP=tmp)
        filt = "BM_BoxSolveGeneric/(" + "|".join(str(e) for e in args.ells) + ")/3$"
        out = subprocess.run([args.bench, f"--benchmark_filter={filt}", "--benchmark_repetitions=10",
                              "--benchmark_report_aggregates_only=true", "--benchmark_format=json"],
                             env=env, check=True, capture_output=True, text=True)
        bench = {b["name"]: b for b in json.loads(out.stdout)["benchmarks"]}
        problems = {ell: load(os.path.join(tmp, f"ca_qp_{ell}.bin")) for ell in args.ells}

    print(f"load average now: {os.getloadavg()[0]:.1f} on {os.cpu_count()} CPUs (the machine is shared: "
          f"CPU times are quoted, wall times suffer more)")
    peers = [("DAQP", run_daqp), ("PIQP", run_piqp), ("ProxSuite", run_proxsuite)]
    for ell, (G, g, lo, hi, x_cpp, btb, kkt, status) in problems.items():
        name = f"BM_BoxSolveGeneric/{ell}/3_median"
        r = bench[name]
        scale = {"ms": 1e-3, "us": 1e-6, "ns": 1e-9, "s": 1.0}[r["time_unit"]]
        t_cpp = r["cpu_time"] * scale
        n = len(g)
        nb = int(np.sum(np.isfinite(lo) | np.isfinite(hi)))
        print(f"\nl = {ell}: n = {n} unknowns, {nb} bounded ({int(np.sum(lo == hi))} fixed); "
              f"flexinv generic solve {t_cpp * 1e3:.3f} ms CPU (median of 10), status {status}, "
              f"KKT rel {kkt_rel(G, g, lo, hi, x_cpp):.1e}, "
              f"{int(np.sum((x_cpp <= lo) | (x_cpp >= hi)))} bounds active")
        xs = {"flexinv": x_cpp}
        obj_cpp = objective(G, g, btb, x_cpp)
        for pname, fn in peers:
            try:
                (x, st), t = timed(fn, (G, g, lo, hi), args.repeats)
            except Exception as e:  # a peer that fails is reported, not fatal
                print(f"  {pname:9s}: failed: {e}")
                continue
            xs[pname] = x
            d = np.max(np.abs(x - x_cpp)) / max(np.max(np.abs(x_cpp)), 1e-300)
            feas = max(np.max(lo - x), np.max(x - hi), 0.0)
            verdict = "flexinv faster" if t > t_cpp else f"{pname} faster"
            excess = (objective(G, g, btb, np.clip(x, lo, hi)) - obj_cpp) / obj_cpp
            print(f"  {pname:9s}: {t * 1e3:8.3f} ms CPU (median of {args.repeats}), ratio peer/flexinv "
                  f"{t / t_cpp:6.2f} ({verdict}); status {st}; KKT rel {kkt_rel(G, g, lo, hi, x):.1e} "
                  f"(snapped to bounds within 1e-9: {kkt_rel(G, g, lo, hi, snapped(lo, hi, x)):.1e}); "
                  f"objective excess {excess:+.1e}; max bound violation {feas:.1e}; "
                  f"max|x - x_flexinv|/max|x_flexinv| = {d:.1e}")
        names = list(xs)
        if len(names) > 2:
            pairs = [f"{a}-{b} {np.max(np.abs(xs[a] - xs[b])) / np.max(np.abs(xs[b])):.1e}"
                     for i, a in enumerate(names) for b in names[i + 1:]]
            print("  pairwise relative distances: " + ", ".join(pairs))
    return 0


if __name__ == "__main__":
    sys.exit(main())
