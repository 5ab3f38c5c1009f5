"""Figures of flexinv-manipulator-inversion, like De Luca, Panzieri & Ulivi Figs. 2-6.

fig2_outputs.png          desired (dashed) and actual outputs, ILC command      (Fig. 2)
fig3_errors.png           output tracking errors: nominal, perturbed, from rest (Fig. 3)
fig4_torques.png          joint torques, nominal tau_d and applied              (Fig. 4)
fig5_velocities.png       joint velocities and tip deflection rate              (Fig. 5)
fig6_tip_deformation.png  forearm deformation at the tip                        (Fig. 6)
methods_tip_deformation.png  the three methods' tip deformation side by side
"""
import pathlib
import re

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np


def _load(path: pathlib.Path):
    with path.open() as f:
        header = f.readline().strip().split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    # columns are "name [unit]": key by the name
    return {name.split(" [")[0]: data[:, i] for i, name in enumerate(header)}


def _finish(fig, ax, out_dir, name, title, ylabel, summary):
    T = summary.get("motion_time_s", 2.0)
    for a in np.atleast_1d(ax):
        for x in (0.0, T):
            a.axvline(x, color="lightgrey", linewidth=0.8)
        a.grid(True, alpha=0.3)
        a.set_xlabel("t (s)")
        a.legend(fontsize=7)
    np.atleast_1d(ax)[0].set_title(title, fontsize=10)
    np.atleast_1d(ax)[0].set_ylabel(ylabel)
    fig.tight_layout()
    fig.savefig(out_dir / name, dpi=120)
    plt.close(fig)


def plot(out_dir: pathlib.Path, summary: dict) -> None:
    methods = [m for m in ("ilc", "fft", "regulation") if (out_dir / f"{m}.csv").exists()]
    if not methods:
        return
    main = methods[0]
    d = _load(out_dir / f"{main}.csv")
    t = d["t"]
    rest_path = out_dir / f"{main}_from_rest.csv"
    r = _load(rest_path) if rest_path.exists() else None
    # One output per joint: FLEXARM has 2, the N-link scenarios N.
    n = sum(1 for k in d if re.fullmatch(r"y\d+_d", k))
    outs = [(i, f"C{i - 1}") for i in range(1, n + 1)]

    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    for i, style in outs:
        ax.plot(t, d[f"y{i}_d"], style + "--", label=f"y{i} desired")
        ax.plot(t, d[f"y{i}"], style, label=f"y{i} actual (nominal)", linewidth=1.0)
    _finish(fig, ax, out_dir, "fig2_outputs.png", f"Desired and actual outputs ({main})", "deg", summary)

    fig, axs = plt.subplots(n, 1, figsize=(6.4, 2.8 * n), sharex=True)
    for k, a in enumerate(axs):
        i = k + 1
        a.plot(t, d[f"e{i}"], label="nominal, preloaded")
        a.plot(t, d[f"e{i}_perturbed"], label="perturbed model")
        if r is not None:
            a.plot(r["t"], r[f"e{i}"], ":", label="nominal, from rest at 0")
        a.set_ylabel(f"e{i} (deg)")
    _finish(fig, axs, out_dir, "fig3_errors.png", "Output tracking errors under eq. (20)", "e1 (deg)", summary)

    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    for i, style in outs:
        ax.plot(t, d[f"tau{i}_d"], style + "--", label=f"tau{i} nominal (eq. 6)")
        ax.plot(t, d[f"tau{i}"], style, linewidth=1.0, label=f"tau{i} applied")
    _finish(fig, ax, out_dir, "fig4_torques.png", "Joint torques", "N m", summary)

    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    for i, style in outs:
        ax.plot(t, d[f"theta{i}_dot_d"], style, label=f"theta{i} rate computed")
        ax.plot(t, d[f"theta{i}_dot"], style + "--", linewidth=1.0, label=f"theta{i} rate actual")
    ax.plot(t, d["tip_deflection_rate_d"], "C2", label="tip deflection rate computed")
    ax.plot(t, d["tip_deflection_rate"], "C2--", linewidth=1.0, label="tip deflection rate actual")
    _finish(fig, ax, out_dir, "fig5_velocities.png", "Computed and actual (dashed) velocities", "rad/s", summary)

    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    ax.plot(t, d["tip_deflection_d"], label="computed")
    ax.plot(t, d["tip_deflection"], "--", label="simulated (nominal)")
    _finish(fig, ax, out_dir, "fig6_tip_deformation.png", "Forearm deformation at the tip", "deg", summary)

    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    for m in methods:
        dm = _load(out_dir / f"{m}.csv")
        ax.plot(dm["t"], dm["tip_deflection_d"], label=m)
    _finish(fig, ax, out_dir, "methods_tip_deformation.png",
            "Tip deformation by method (regulation is causal: no preload)", "deg", summary)
