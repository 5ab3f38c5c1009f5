#!/usr/bin/env python3
"""flexinv::ident beside nfoursid and sippy-unipi (N4SID) on the same records (issue 23 item 3).

The records: the three SISO test plants of tests/ident (same zeros, poles, DC gain),
sampled with an exact zero-order hold (scipy.signal.cont2discrete, an independent
path from flexinv's), random steps held 5 samples, N = 3000, h = 0.02 s, 1 % output
noise, SEEDS seeds per plant (argument 2, default 5). They are written to a temporary folder as CSV; flexinv identifies
them through bench_ident (FLEXINV_IDENT_RECORDS, automatic order and relative degree),
the peers with the TRUE order given (an advantage to them) and 20 block rows. Errors
are the largest relative errors of the natural frequencies, damping ratios and zeros
(each true root matched to the closest estimate, continuous model by the exact
inverse ZOH); CPU time by time.process_time (peers, one run) and Google Benchmark's
cpu_time (flexinv, mean of 3 runs). Printed per plant as medians over the seeds,
with ratios peer / flexinv.

Run:  .venv/bin/python bench/ident_peers.py [build/release/bench/bench_ident [seeds]]
"""
import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np
import pandas as pd
import scipy.linalg as sla
import scipy.signal as sig


def mode(wn, zeta):
    p = complex(-zeta * wn, wn * np.sqrt(1 - zeta * zeta))
    return [p, p.conjugate()]


PLANTS = {
    "lightly_damped_nmp": ([20.0], mode(4.0, 0.02) + mode(15.0, 0.01)),
    "close_modes": (mode(10.4, 0.03), mode(10.0, 0.015) + mode(10.8, 0.01)),
    "biproper_nmp": (mode(9.0, 0.03) + [12.0], mode(6.0, 0.02) + [-3.0]),
}
H, N, NOISE = 0.02, 3000, 0.01


def record(z, p, seed):
    z, p = np.array(z, complex), np.array(p, complex)
    k = np.real(np.prod(-p) / np.prod(-z))  # DC gain 1
    A, B, C, D = sig.zpk2ss(z, p, k)
    Ad, Bd, Cd, Dd, _ = sig.cont2discrete((A, B, C, D), H, "zoh")
    rng = np.random.default_rng(seed)
    u = np.repeat(rng.standard_normal(N // 5 + 1), 5)[:N]
    x = np.zeros(A.shape[0])
    y = np.empty(N)
    for i in range(N):
        y[i] = (Cd @ x + Dd[:, 0] * u[i])[0]
        x = Ad @ x + Bd[:, 0] * u[i]
    y += NOISE * np.sqrt(np.mean(y * y)) * rng.standard_normal(N)
    return np.arange(N) * H, u, y


def d2c(A, B, C, D):
    n, m = A.shape[0], B.shape[1]
    M = np.zeros((n + m, n + m))
    M[:n, :n], M[:n, n:], M[n:, n:] = A, B, np.eye(m)
    L = np.real(sla.logm(M)) / H
    return L[:n, :n], L[:n, n:], C, D


def errors(poles, zeros, z_true, p_true):
    ew = ez = eq = 0.0
    for pt in p_true:
        if pt.imag <= 0 and abs(pt.imag) > 0:
            continue
        q = poles[np.argmin(abs(poles - pt))]
        wt, zt = abs(pt), -pt.real / abs(pt)
        ew = max(ew, abs(abs(q) - wt) / wt)
        if abs(pt.imag) > 0:
            ez = max(ez, abs(-q.real / abs(q) - zt) / zt)
    for zt in z_true:
        if len(zeros) == 0:
            return ew, ez, np.inf
        eq = max(eq, np.min(abs(zeros - zt)) / abs(zt))
    return ew, ez, eq


def peer_nfoursid(t, u, y, n):
    from nfoursid.nfoursid import NFourSID
    c0 = time.process_time()
    nfs = NFourSID(pd.DataFrame({"u": u, "y": y}), output_columns=["y"], input_columns=["u"], num_block_rows=20)
    nfs.subspace_identification()
    ss, _ = nfs.system_identification(rank=n)
    cpu = time.process_time() - c0
    return (ss.a, ss.b, ss.c, ss.d), cpu


def peer_sippy(t, u, y, n):
    from sippy_unipi import system_identification
    c0 = time.process_time()
    s = system_identification(y.reshape(1, -1), u.reshape(1, -1), "N4SID", SS_fixed_order=n, tsample=H,
                              SS_f=20, SS_p=20)
    cpu = time.process_time() - c0
    return (np.array(s.A), np.array(s.B), np.array(s.C), np.array(s.D)), cpu


def main():
    bench = sys.argv[1] if len(sys.argv) > 1 else "build/release/bench/bench_ident"
    seeds = int(sys.argv[2]) if len(sys.argv) > 2 else 5
    folder = tempfile.mkdtemp(prefix="flexinv_ident_peers_")
    data = {}
    for k, (plant, (z, p)) in enumerate(PLANTS.items()):
        for q in range(seeds):
            name = f"{plant}__{q}"
            t, u, y = record(z, p, 11 + k + 100 * q)
            pd.DataFrame({"t": t, "u": u, "y": y}).to_csv(os.path.join(folder, name + ".csv"), index=False,
                                                           float_format="%.17g")
            data[name] = (t, u, y)
    out = subprocess.run([bench, "--benchmark_filter=BM_identify_csv", "--benchmark_format=json"],
                         env=dict(os.environ, FLEXINV_IDENT_RECORDS=folder), check=True, capture_output=True,
                         text=True).stdout
    cpu_flexinv = {b["name"].split("/")[1]: b["cpu_time"] / 1e3 for b in json.loads(out)["benchmarks"]}
    rows = []
    for name in data:
        z, p = PLANTS[name.split("__")[0]]
        z_true, p_true = np.array(z, complex), np.array(p, complex)
        res = {}
        with open(os.path.join(folder, name + ".flexinv.txt")) as f:
            roots = [l.split() for l in f]
        poles = np.array([complex(float(a), float(b)) for k, a, b in roots if k == "pole"])
        zeros = np.array([complex(float(a), float(b)) for k, a, b in roots if k == "zero"])
        res["flexinv"] = errors(poles, zeros, z_true, p_true) + (cpu_flexinv[name],)
        t, u, y = data[name]
        for peer, fn in (("nfoursid", peer_nfoursid), ("sippy-unipi", peer_sippy)):
            try:
                (A, B, C, D), cpu = fn(t, u, y, len(p))
                Ac, Bc, Cc, Dc = d2c(A, B, C, D)
                zz, pp, _ = sig.ss2zpk(Ac, Bc, Cc, Dc)
                res[peer] = errors(np.linalg.eigvals(Ac), zz, z_true, p_true) + (cpu,)
            except Exception as e:  # a peer that fails is reported, not hidden
                res[peer] = (np.nan, np.nan, np.nan, np.nan)
                print(f"{peer} on {name}: {e!r}", file=sys.stderr)
        rows.append((name, res))
    merged = {}
    for name, res in rows:
        plant = name.split("__")[0]
        for method, r in res.items():
            merged.setdefault(plant, {}).setdefault(method, []).append(r)
    rows = [(plant, {m: tuple(np.median(np.array(v), axis=0)) for m, v in res.items()})
            for plant, res in merged.items()]
    print(f"medians over {seeds} seeds per plant")
    print(f"{'plant':20s} {'method':12s} {'max dw/w':>10s} {'max dz/z':>10s} {'max dzero':>10s} {'CPU s':>8s}"
          f" {'err ratio w/z/zero vs flexinv':>32s} {'CPU ratio':>9s}")
    for name, res in rows:
        f = res["flexinv"]
        for method, r in res.items():
            ratios = " / ".join(f"{a / b:.3g}" if b > 0 else "-" for a, b in zip(r[:3], f[:3]))
            print(f"{name:20s} {method:12s} {r[0]:10.2e} {r[1]:10.2e} {r[2]:10.2e} {r[3]:8.3f} {ratios:>32s}"
                  f" {r[3] / f[3]:9.2f}")


if __name__ == "__main__":
    main()
