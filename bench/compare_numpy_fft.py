#!/usr/bin/env python3
"""Side-by-side: flexinv's FFT inversion (De Luca, Panzieri & Ulivi, method 2,
eqs. (9)-(13)) against a plain numpy implementation of the same periodic
iteration, vectorized across samples, on the SAME FLEXARM problem (scenario
deluca-panzieri-ulivi: 45/90 deg 7th-order path, T = 2 s, window [-0.5, 2.5] s,
N = 2048, eps_delta = 1e-12).

Usage:  bench/compare_numpy_fft.py [--bench build/release/bench/bench_manipulator_inversion]
                                   [--repeats 20] [--samples 2048]

It runs the C++ benchmark BM_fft/<N> (10 repetitions, CPU median) with
FLEXINV_EXPORT_FFT set, so the benchmark writes its delta on the grid
(float64, 2 x N, row-major, after 8 bytes magic b"FXFFT1\\0\\0" and int64 rows,
cols); then solves the problem here, times it (median of --repeats, CPU), and
prints the ratio flexinv / numpy and the largest difference of the two
deformation histories. Needs numpy (.venv: scripts/deps --python).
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

ROOT = pathlib.Path(__file__).resolve().parent.parent


def flexarm():
    m = json.loads((ROOT / "scenarios" / "flexarm.json").read_text())
    p = {k: np.asarray(m[k], dtype=float) for k in ("h", "frequency_hz", "damping_ratio",
                                                     "mode_slope_at_base", "mode_at_tip")}
    p.update({k: float(m[k]) for k in ("J1", "J2", "h3", "l1", "l2")})
    return p


def poly7(a, T, t):
    """Rest-to-rest 7th-order transition 0 -> a over [0, T]: y, y', y''."""
    s = np.clip(t / T, 0.0, 1.0)
    c = np.array([35.0, -84.0, 70.0, -20.0])
    p = np.array([4, 5, 6, 7])
    y = a * sum(ci * s ** pi for ci, pi in zip(c, p))
    yd = a * sum(ci * pi * s ** (pi - 1) for ci, pi in zip(c, p)) / T
    ydd = a * sum(ci * pi * (pi - 1) * s ** (pi - 2) for ci, pi in zip(c, p)) / T ** 2
    inside = (t > 0) & (t < T)
    return y, np.where(inside, yd, 0.0), np.where(inside, ydd, 0.0)


class Flexarm:
    """B(q), dB/dq, K, D, G, Phi of the lumped FLEXARM model (model/lumped.hpp), vectorized."""

    def __init__(self, p):
        self.p = p
        ne = len(p["h"])
        self.ne, self.n = ne, 2 + ne
        w = 2 * np.pi * p["frequency_hz"]
        self.K = np.zeros((self.n, self.n))
        self.K[2:, 2:] = np.diag(w ** 2)
        self.D = np.zeros((self.n, self.n))
        self.D[2:, 2:] = np.diag(2 * p["damping_ratio"] * w)
        self.G = np.zeros((self.n, 2))
        self.G[0, 0] = self.G[1, 1] = 1.0
        self.G[2:, 1] = p["mode_slope_at_base"]
        self.Phi = np.zeros((2, self.n))
        self.Phi[0, 0] = self.Phi[1, 1] = 1.0
        self.Phi[1, 2:] = p["mode_at_tip"] / p["l2"]

    def inertia(self, q):  # q: (S, n) -> (S, n, n) and its partials (n, S, n, n)
        p, ne = self.p, self.ne
        S = q.shape[0]
        c2, s2 = np.cos(q[:, 1]), np.sin(q[:, 1])
        hd = q[:, 2:] @ p["h"]
        B = np.zeros((S, self.n, self.n))
        B[:, 0, 0] = p["J1"] + p["J2"] + 2 * p["h3"] * c2 - 2 * hd * s2
        B[:, 0, 1] = B[:, 1, 0] = p["J2"] + p["h3"] * c2 - hd * s2
        B[:, 1, 1] = p["J2"]
        B[:, 0, 2:] = p["h"][None, :] * c2[:, None]
        B[:, 2:, 0] = B[:, 0, 2:]
        B[:, 2:, 2:] = np.eye(ne)
        dB = np.zeros((self.n, S, self.n, self.n))
        dB[1, :, 0, 0] = -2 * p["h3"] * s2 - 2 * hd * c2
        dB[1, :, 0, 1] = dB[1, :, 1, 0] = -p["h3"] * s2 - hd * c2
        dB[1, :, 0, 2:] = -p["h"][None, :] * s2[:, None]
        dB[1, :, 2:, 0] = dB[1, :, 0, 2:]
        for i in range(ne):
            dB[2 + i, :, 0, 0] = -2 * p["h"][i] * s2
            dB[2 + i, :, 0, 1] = dB[2 + i, :, 1, 0] = -p["h"][i] * s2
        return B, dB

    def force(self, q, qd, qdd):
        """B q'' + c(q, q') + D q' + K q with c from the Christoffel symbols."""
        B, dB = self.inertia(q)
        bdot = np.einsum("ksij,sk->sij", dB, qd)
        c = np.einsum("sij,sj->si", bdot, qd) - 0.5 * np.einsum("si,ksij,sj->sk", qd, dB, qd)
        return np.einsum("sij,sj->si", B, qdd) + c + qd @ self.D.T + q @ self.K.T


def invert_fft(arm, t0, t1, N, y1, T, tol=1e-12, max_it=100):
    n, ne = arm.n, arm.ne
    t = t0 + (t1 - t0) * np.arange(N) / N
    Y = np.stack([poly7(a, T, t) for a in y1], axis=0)  # (2 outputs, 3 orders, N)
    # annihilator A = [-G_d G_t^-1, I], S_delta = [-Phi_t^-1 Phi_d; I]
    Gt_inv = np.linalg.inv(arm.G[:2])
    A = np.hstack([-arm.G[2:] @ Gt_inv, np.eye(ne)])
    Pt_inv = np.linalg.inv(arm.Phi[:, :2])
    Pd = arm.Phi[:, 2:]
    Sd = np.vstack([-Pt_inv @ Pd, np.eye(ne)])
    theta_bar = Pt_inv @ np.array([a for a in y1])  # rest at y(t1): delta = 0 here
    qb = np.concatenate([theta_bar, np.zeros(ne)])
    Bb, _ = arm.inertia(qb[None, :])
    M, C, Kb = A @ Bb[0] @ Sd, A @ arm.D @ Sd, A @ arm.K @ Sd
    w = 2 * np.pi * np.arange(N // 2) / (t1 - t0)
    H = Kb[None] - (w ** 2)[:, None, None] * M[None] + 1j * w[:, None, None] * C[None]
    Hinv = np.linalg.inv(H)

    def grid(X):  # one-sided spectrum (ne, N/2) -> delta, delta', delta'' on the grid
        out = []
        for m in range(3):
            full = np.zeros((ne, N // 2 + 1), complex)
            full[:, :N // 2] = X * (1j * w) ** m
            out.append(np.fft.irfft(full, n=N, axis=1))
        return out

    X = np.zeros((ne, N // 2), complex)
    d = grid(X)
    for it in range(1, max_it + 1):
        qs = []
        for m in range(3):
            th = Pt_inv @ (Y[:, m, :] - Pd @ d[m])
            qs.append(np.vstack([th, d[m]]).T)
        e = arm.force(*qs) @ A.T  # (N, ne)
        f = -(e.T - (M @ d[2] + C @ d[1] + Kb @ d[0]))
        F = np.fft.rfft(f, axis=1)[:, :N // 2]
        Xn = np.einsum("kij,jk->ik", Hinv, F)
        dn = grid(Xn)
        step = np.max(np.abs(dn[0] - d[0]))
        X, d = Xn, dn
        if step <= tol:
            break
    return d[0], it, step


def run_cpp(bench, samples, export):
    env = dict(os.environ, FLEXINV_EXPORT_FFT=export)
    out = subprocess.run([bench, f"--benchmark_filter=BM_fft/{samples}$", "--benchmark_repetitions=10",
                          "--benchmark_report_aggregates_only=true", "--benchmark_format=json"],
                         env=env, check=True, capture_output=True, text=True).stdout
    for b in json.loads(out)["benchmarks"]:
        if b.get("aggregate_name") == "median":
            scale = {"ms": 1e-3, "us": 1e-6, "ns": 1e-9, "s": 1.0}[b["time_unit"]]
            return b["cpu_time"] * scale, b.get("iterations_count", b.get("iterations"))
    raise RuntimeError("no median in the benchmark output")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--bench", default=str(ROOT / "build/release/bench/bench_manipulator_inversion"))
    ap.add_argument("--repeats", type=int, default=20)
    ap.add_argument("--samples", type=int, default=2048)
    a = ap.parse_args()
    arm = Flexarm(flexarm())
    deg = np.pi / 180
    y1, T, D, N = [45 * deg, 90 * deg], 2.0, 0.5, a.samples
    times = []
    for _ in range(a.repeats):
        c0 = time.process_time()
        delta, its, step = invert_fft(arm, -D, T + D, N, y1, T)
        times.append(time.process_time() - c0)
    t_np = float(np.median(times))
    with tempfile.TemporaryDirectory() as tmp:
        export = os.path.join(tmp, "delta.bin")
        t_cpp, _ = run_cpp(a.bench, N, export)
        raw = pathlib.Path(export).read_bytes()
        assert raw[:6] == b"FXFFT1", "not an FXFFT1 file"
        rows, cols = np.frombuffer(raw[8:24], dtype=np.int64)
        delta_cpp = np.frombuffer(raw[24:], dtype=np.float64).reshape(rows, cols)
    diff = float(np.max(np.abs(delta_cpp - delta)))
    print(f"FLEXARM FFT inversion, N = {N}: numpy {its} iterations (last step {step:.1e})")
    print(f"  numpy   CPU median {t_np * 1e3:8.3f} ms  ({a.repeats} runs)")
    print(f"  flexinv CPU median {t_cpp * 1e3:8.3f} ms  (Google Benchmark, 10 repetitions)")
    print(f"  ratio flexinv / numpy = {t_cpp / t_np:.3f}")
    print(f"  max |delta_flexinv - delta_numpy| = {diff:.2e} (peak |delta| = {np.max(np.abs(delta)):.3e})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
