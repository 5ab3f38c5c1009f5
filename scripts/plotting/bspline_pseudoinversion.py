"""Figures of flexinv-bspline-pseudoinversion, like Jetto, Orsini & Romagnoli Figs. 1-6.

fig1_desired_output.png    desired transient y_d(t)                                  (Fig. 1)
fig2_output.png            y_t(t): UA dashed, CA solid, y_d red dashed over T_t      (Fig. 2)
fig3_output_zoom.png       the same over [0, 3]                                       (Fig. 3)
fig4_effort.png            u_t(t): UA dashed, CA solid, u_hat red dashed, bounds     (Fig. 4)
fig5_reference.png         r_t(t): UA dashed, CA solid                                (Fig. 5)
fig6_effort_zoom.png       CA u_t and u_hat over [0, 6], control points as circles    (Fig. 6)
fig7_setpoints.png         set-point switching of Remark 1 (if setpoints.csv exists)
fig8_actual_bound.png      CA u_t over [0, 6]: u_hat bounded (paper) vs u(t_k) bounded too (if u_cas exists)
"""
import pathlib

import matplotlib.pyplot as plt
import numpy as np


def _load(path: pathlib.Path):
    with path.open() as f:
        header = f.readline().strip().split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    # columns are "name [unit]": key by the name
    return {name.split(" [")[0]: data[:, i] for i, name in enumerate(header)}


def _save(fig, ax, out_dir, name, xlabel, ylabel, title):
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=10)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out_dir / name, dpi=120)
    plt.close(fig)


def plot(out_dir: pathlib.Path, summary: dict) -> None:
    d = _load(out_dir / "transient.csv")
    cp = _load(out_dir / "control_points.csv")
    t = d["t"]
    lo, hi = summary.get("u_bounds", [None, None])
    tag = f"l = {summary['control_points']}, d = {summary['degree']}"

    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    ax.plot(t, d["y_d"], "r-", label="y_d")
    ax.set_xlim(0, 1)
    _save(fig, ax, out_dir, "fig1_desired_output.png", "t [s]", "y_d [m]", "Desired output trajectory (Fig. 1)")

    for name, xmax, title in (("fig2_output.png", t[-1], "Actual output over T_t (Fig. 2)"),
                              ("fig3_output_zoom.png", 3.0, "Zoom over [0, 3] (Fig. 3)")):
        fig, ax = plt.subplots(figsize=(6.4, 4.0))
        m = t <= xmax
        ax.plot(t[m], d["y_ua"][m], "k--", label="UA")
        ax.plot(t[m], d["y_ca"][m], "b-", label="CA")
        ax.plot(t[m], d["y_d"][m], "r--", label="y_d")
        _save(fig, ax, out_dir, name, "t [s]", "y_t [m]", f"{title}, {tag}")

    fig, axes = plt.subplots(2, 1, figsize=(6.4, 6.0), sharex=True)
    axes[0].plot(t, d["u_ua"], "k--", label="UA u_t")
    axes[0].set_ylabel("u_t (UA)")
    axes[0].grid(True, alpha=0.3)
    axes[0].legend(fontsize=8)
    axes[0].set_title(f"Control effort (Fig. 4), {tag}", fontsize=10)
    axes[1].plot(t, d["u_ca"], "b-", label="CA u_t")
    axes[1].plot(t, d["uhat_ca"], "r--", label="CA u_hat")
    if lo is not None:
        for v in (lo, hi):
            axes[1].axhline(v, color="grey", linestyle=":", linewidth=1.0)
    axes[1].set_xlabel("t [s]")
    axes[1].set_ylabel("u_t (CA)")
    axes[1].grid(True, alpha=0.3)
    axes[1].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out_dir / "fig4_effort.png", dpi=120)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    ax.plot(t, d["r_ua"], "k--", label="UA")
    ax.plot(t, d["r_ca"], "b-", label="CA")
    _save(fig, ax, out_dir, "fig5_reference.png", "t [s]", "r_t", f"Reference input (Fig. 5), {tag}")

    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    m = t <= 6.0
    ax.plot(t[m], d["u_ca"][m], "b-", label="CA u_t")
    ax.plot(t[m], d["uhat_ca"][m], "r-", label="u_hat")
    mc = cp["t"] <= 6.0
    ax.plot(cp["t"][mc], cp["c_u_ca"][mc], "ro", markerfacecolor="none", markersize=4, label="control points")
    if lo is not None:
        for v in (lo, hi):
            ax.axhline(v, color="grey", linestyle=":", linewidth=1.0)
    _save(fig, ax, out_dir, "fig6_effort_zoom.png", "t [s]", "u", f"CA effort and its B-spline image (Fig. 6), {tag}")

    if "u_cas" in d:
        fig, ax = plt.subplots(figsize=(6.4, 4.0))
        ax.plot(t[m], d["u_ca"][m], "b-", label="u_t, u_hat bounded (paper, eq. (35))")
        ax.plot(t[m], d["u_cas"][m], "g-", label="u_t, u(t_k) bounded too")
        if lo is not None:
            for v in (lo, hi):
                ax.axhline(v, color="grey", linestyle=":", linewidth=1.0)
        _save(fig, ax, out_dir, "fig8_actual_bound.png", "t [s]", "u",
              f"Actual effort under the two CA formulations, {tag}")

    sp = out_dir / "setpoints.csv"
    if sp.exists():
        s = _load(sp)
        fig, axes = plt.subplots(2, 1, figsize=(6.4, 6.0), sharex=True)
        axes[0].plot(s["t"], s["y"], "b-", label="y")
        axes[0].plot(s["t"], s["y_d"], "r--", label="y_d")
        axes[0].set_ylabel("y [m]")
        axes[0].legend(fontsize=8)
        axes[0].grid(True, alpha=0.3)
        axes[0].set_title("Set-point switching, CA (Remark 1)", fontsize=10)
        axes[1].plot(s["t"], s["u"], "b-", label="u")
        if lo is not None:
            for v in (lo, hi):
                axes[1].axhline(v, color="grey", linestyle=":", linewidth=1.0)
        axes[1].set_xlabel("t [s]")
        axes[1].set_ylabel("u")
        axes[1].legend(fontsize=8)
        axes[1].grid(True, alpha=0.3)
        fig.tight_layout()
        fig.savefig(out_dir / "fig7_setpoints.png", dpi=120)
        plt.close(fig)
