"""Figures of flexinv-compare (one problem through every method).

responses.png       tip motion of every method on the true plant (and the
                    hub command below), one plot, the settle band shaded
robustness.png      residual vibration against the true plant's frequency
                    scale (insensitivity curves of every method, 5 % line)
                    and against its damping scale
                    (nonlinear arm: both tip angles and both torques)
sweep.png           distributions of settle time and residual vibration over
                    the Monte Carlo sweep (when DIR/sweep_runs.csv exists)
"""
import math
import pathlib

import matplotlib.pyplot as plt
import numpy as np


def _load(path: pathlib.Path):
    """Header names without their " [unit]" suffix, and the data."""
    with path.open() as f:
        header = [h.split(" [")[0] for h in f.readline().strip().split(",")]
    data = np.genfromtxt(path, delimiter=",", skip_header=1, ndmin=2)
    return header, data


def _methods(summary):
    return list(summary["methods"].keys())


def _style(i):
    return ["-", "--", "-.", ":"][i % 4]


def _responses(out_dir, summary):
    header, data = _load(out_dir / "responses.csv")
    col = {name: data[:, i] for i, name in enumerate(header)}
    t = col["t"]
    y1 = summary["y1"]
    band = summary["settle_band"] * abs(y1)
    units = summary.get("units", {"command": "rad", "output": "m", "input": "rad"})
    closed = "closed_loop" in summary
    rows = 3 if closed else 2
    fig, axes = plt.subplots(rows, 1, figsize=(8, 9 if closed else 7), sharex=True,
                             gridspec_kw={"height_ratios": [3, 2, 2][:rows]})
    ax, bx = axes[0], axes[1]
    ax.axhspan(y1 - band, y1 + band, color="0.9", label=f"settle band ±{summary['settle_band']:g}")
    for i, m in enumerate(_methods(summary)):
        s = summary["methods"][m]
        st = s["settle_time_s"]
        label = f"{m} (settles {st:.2f} s)" if isinstance(st, (int, float)) else f"{m} (not settled)"
        ax.plot(t, col[f"y_true_{m}"], _style(i), linewidth=1.2, label=label)
        bx.plot(t, col[f"u_{m}"], _style(i), linewidth=1.0, label=m)
        if closed:
            axes[2].plot(t, col[f"input_{m}"], _style(i), linewidth=1.0, label=m)
    ax.set_ylabel(f"tip y on the true plant ({units['output']})")
    ax.set_title(f"{summary['scenario']}: every method on the true plant", fontsize=10)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    axes[-1].set_xlabel("t (s)")
    if closed:
        bx.set_ylabel(f"reference r ({units['command']})")
        ub = summary["closed_loop"]["input_bound"]
        for v in (ub, -ub):
            axes[2].axhline(v, color="grey", linestyle=":", linewidth=1.0)
        axes[2].set_ylabel(f"plant input u ({units['input']})")
        axes[2].grid(True, alpha=0.3)
        t_end = max(summary["methods"][m]["move_start_s"] + (summary["methods"][m]["settle_time_s"]
                    if isinstance(summary["methods"][m]["settle_time_s"], (int, float)) else 0)
                    for m in _methods(summary))
        ax.set_xlim(t[0], min(t[-1], 1.15 * t_end + 0.5))
    else:
        bx.set_ylabel(f"command (hub angle, {units['command']})")
    bx.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(out_dir / "responses.png", dpi=120)
    plt.close(fig)


def _robustness(out_dir, summary):
    hf, df = _load(out_dir / "robustness_frequency.csv")
    hg, dg = _load(out_dir / "robustness_frequency_design.csv")
    hd, dd = _load(out_dir / "robustness_damping.csv")
    tol = summary.get("robustness_tolerance", 0.05)
    fig, (cx, ax, bx) = plt.subplots(1, 3, figsize=(16, 4.6))
    for i, m in enumerate(_methods(summary)):
        ins = summary["methods"][m]["robustness"]["insensitivity"]
        ind = summary["methods"][m]["robustness_design"]["insensitivity"]
        cx.plot(dg[:, 0], 100 * np.maximum(dg[:, hg.index(m)], 1e-9), _style(i), linewidth=1.2, label=f"{m} (I = {ind:.3f})")
        ax.plot(df[:, 0], 100 * df[:, hf.index(m)], _style(i), linewidth=1.2, label=f"{m} (I = {ins:.3f})")
        bx.plot(dd[:, 0], 100 * dd[:, hd.index(m)], _style(i), linewidth=1.2, label=m)
    cx.set_xlabel("frequency scale of the design plant")
    cx.set_title("on the design plant (the shapers' own insensitivity)", fontsize=9)
    cx.legend(fontsize=7, ncol=2)
    for a in (cx, ax, bx):
        a.axhline(100 * tol, color="grey", linestyle=":", linewidth=1.0)
        a.set_ylabel("residual vibration (% of the move)")
        a.grid(True, alpha=0.3)
        a.set_yscale("log")
    cx.set_ylim(1e-4, 200)
    ax.set_xlabel("frequency scale of the true plant")
    ax.set_title("on the true plant (I: width of the scale interval around 1 with ≤ 5 %)", fontsize=9)
    bx.set_xlabel("damping scale of the true plant")
    bx.set_xscale("log")
    bx.set_title("damping robustness", fontsize=9)
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    fig.savefig(out_dir / "robustness.png", dpi=120)
    plt.close(fig)


def _sweep(out_dir, summary):
    path = out_dir / "sweep_runs.csv"
    if not path.exists():
        return
    header, data = _load(path)
    methods = _methods(summary)
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11, 4.4))
    st_name = "{}_settle_time" if f"{methods[0]}_settle_time" in header else "{}_settle_time_s"
    st = [data[:, header.index(st_name.format(m))] for m in methods]
    rv = [100 * data[:, header.index(f"{m}_residual_vibration")] for m in methods]
    st = [s[np.isfinite(s)] for s in st]
    rv = [r[np.isfinite(r)] for r in rv]
    ax.boxplot(st, tick_labels=methods, whis=(5, 95), showfliers=False)
    bx.boxplot(rv, tick_labels=methods, whis=(5, 95), showfliers=False)
    n = summary["sweep"]["runs"]
    ax.set_title(f"settle time over {n} runs (box: quartiles, whiskers: p5-p95)", fontsize=9)
    bx.set_title("residual vibration (% of the move)", fontsize=9)
    bx.set_yscale("log")
    for a in (ax, bx):
        a.tick_params(axis="x", rotation=45, labelsize=8)
        a.grid(True, alpha=0.3)
    ax.set_ylabel("settle time (s)")
    fig.tight_layout()
    fig.savefig(out_dir / "sweep.png", dpi=120)
    plt.close(fig)


def _arm_responses(out_dir, summary):
    """Nonlinear arm: both tip angles and both applied torques of every method."""
    header, data = _load(out_dir / "responses.csv")
    col = {name: data[:, i] for i, name in enumerate(header)}
    t = col["t"]
    arm = summary["arm"]
    band = summary["settle_band"]
    tau_max = summary["limits"]["torque"]
    fig, axes = plt.subplots(2, 2, figsize=(13, 8), sharex=True)
    for j in range(2):
        y0, y1 = arm["start"][j], arm["end"][j]
        d = band * abs(y1 - y0)
        ax, bx = axes[0][j], axes[1][j]
        ax.axhspan(math.degrees(y1 - d), math.degrees(y1 + d), color="0.9",
                   label=f"settle band ±{band:g} of the move")
        for i, m in enumerate(_methods(summary)):
            st = summary["methods"][m]["settle_time_s"]
            label = f"{m} (settles {st:.2f} s)" if isinstance(st, (int, float)) else f"{m} (not settled)"
            ax.plot(t, np.degrees(col[f"y{j + 1}_true_{m}"]), _style(i), linewidth=1.1, label=label)
            bx.plot(t, col[f"tau{j + 1}_{m}"], _style(i), linewidth=1.0, label=m)
        for v in (tau_max[j], -tau_max[j]):
            bx.axhline(v, color="grey", linestyle=":", linewidth=1.0)
        ax.set_ylabel(f"tip angle y{j + 1} on the true arm (deg)")
        bx.set_ylabel(f"applied torque tau{j + 1} (N m)")
        bx.set_xlabel("t (s)")
        ax.grid(True, alpha=0.3)
        bx.grid(True, alpha=0.3)
        lo, hi = sorted((math.degrees(y1) - 6 * math.degrees(d), math.degrees(y1) + 6 * math.degrees(d)))
        inset = ax.inset_axes([0.45, 0.08, 0.52, 0.45])
        for i, m in enumerate(_methods(summary)):
            inset.plot(t, np.degrees(col[f"y{j + 1}_true_{m}"]), _style(i), linewidth=0.9)
        inset.axhspan(math.degrees(y1 - d), math.degrees(y1 + d), color="0.9")
        inset.set_ylim(lo, hi)
        inset.set_xlim(1.0, t[-1])
        inset.tick_params(labelsize=7)
        inset.grid(True, alpha=0.3)
    axes[0][0].legend(fontsize=7, ncol=2, loc="upper left")
    axes[0][0].set_title(f"{summary['scenario']}: every method through the PD loop on the true arm", fontsize=10)
    fig.tight_layout()
    fig.savefig(out_dir / "responses.png", dpi=120)
    plt.close(fig)


def _arm_robustness(out_dir, summary):
    hf, df = _load(out_dir / "robustness_frequency.csv")
    hd, dd = _load(out_dir / "robustness_damping.csv")
    tol = summary.get("robustness_tolerance", 0.05)
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(13, 4.8))
    for i, m in enumerate(_methods(summary)):
        ins = summary["methods"][m]["robustness"]["insensitivity"]
        ax.plot(df[:, 0], 100 * np.maximum(df[:, hf.index(m)], 1e-9), _style(i), linewidth=1.2, label=f"{m} (I = {ins:.3f})")
        bx.plot(dd[:, 0], 100 * np.maximum(dd[:, hd.index(m)], 1e-9), _style(i), linewidth=1.2, label=m)
    for a in (ax, bx):
        a.axhline(100 * tol, color="grey", linestyle=":", linewidth=1.0)
        a.set_ylabel("residual vibration (% of the move, worst tip)")
        a.grid(True, alpha=0.3)
        a.set_yscale("log")
    ax.set_xlabel("frequency scale of the true arm's flexible modes (stiffness x scale^2)")
    ax.set_title("insensitivity curves (I: width of the scale interval around 1 with <= 5 %)", fontsize=9)
    ax.legend(fontsize=7, ncol=2)
    bx.set_xlabel("damping-ratio scale of the true arm's modes")
    bx.set_xscale("log")
    bx.set_title("damping robustness", fontsize=9)
    fig.tight_layout()
    fig.savefig(out_dir / "robustness.png", dpi=120)
    plt.close(fig)


def plot(out_dir, summary):
    out_dir = pathlib.Path(out_dir)
    if "arm" in summary:
        _arm_responses(out_dir, summary)
        _arm_robustness(out_dir, summary)
    else:
        _responses(out_dir, summary)
        _robustness(out_dir, summary)
    _sweep(out_dir, summary)
