"""Figures of flexinv-optimal-inversion, like Piazzi & Visioli Figs. 2-6.

fig2_desired_tip.png   desired tip motion y(t; tau*)             (Fig. 2)
fig3_hub_position.png  hub position command theta_a(t)           (Fig. 3)
fig4_hub_velocity.png  hub velocity command                      (Fig. 4)
fig5_hub_acceleration.png hub acceleration command               (Fig. 5)
fig6_actual_tip.png    tip motion on the design and true plants  (Fig. 6)
"""
import pathlib

import matplotlib.pyplot as plt
import numpy as np


def _load(out_dir: pathlib.Path):
    path = out_dir / "trajectory.csv"
    with path.open() as f:
        header = f.readline().strip().split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    # columns are "name [unit]": key by the name
    return {name.split(" [")[0]: data[:, i] for i, name in enumerate(header)}


def _figure(out_dir, name, t, series, ylabel, title, summary, hlines=()):
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    for y, label, style in series:
        ax.plot(t, y, style, label=label, linewidth=1.4)
    for value, label in hlines:
        ax.axhline(value, color="grey", linestyle=":", linewidth=1.0)
        ax.annotate(label, (t[0], value), fontsize=8, color="grey", va="bottom")
    for x, label in ((summary["t_s"], "t_s"), (0.0, "0"), (summary["tau_star"], "tau*"), (summary["t_f"], "t_f")):
        ax.axvline(x, color="lightgrey", linewidth=0.8)
    ax.set_xlabel("t (s)")
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=10)
    ax.grid(True, alpha=0.3)
    if len(series) > 1:
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out_dir / name, dpi=120)
    plt.close(fig)


def plot(out_dir: pathlib.Path, summary: dict) -> None:
    d = _load(out_dir)
    t = d["t"]
    tau = summary["tau_star"]
    lim = summary.get("limits", {})
    _figure(out_dir, "fig2_desired_tip.png", t, [(d["y_desired"], "y(t; tau*)", "-")], "tip position (m)",
            f"Desired tip motion law, tau* = {tau:.4f} s (paper Fig. 2)", summary)
    _figure(out_dir, "fig3_hub_position.png", t, [(d["theta"], "theta_a", "-")], "hub position (rad)",
            f"Hub position command, t_s = {summary['t_s']:.3f} s, t_f = {summary['t_f']:.3f} s (paper Fig. 3)",
            summary, [(lim.get("theta_max", np.nan), "theta_n"), (lim.get("theta_min", np.nan), "theta_p"),
                      (summary["theta_f"], "theta_f")])
    _figure(out_dir, "fig4_hub_velocity.png", t, [(d["theta_dot"], "theta_dot", "-")], "hub velocity (rad/s)",
            "Hub velocity command (paper Fig. 4)", summary,
            [(lim.get("theta_dot_max", np.nan), "+max"), (-lim.get("theta_dot_max", np.nan), "-max")])
    _figure(out_dir, "fig5_hub_acceleration.png", t, [(d["theta_ddot"], "theta_ddot", "-")],
            "hub acceleration (rad/s^2)",
            f"Hub acceleration command, active: {summary['active_constraint']} (paper Fig. 5)", summary,
            [(lim.get("theta_ddot_max", np.nan), "+max"), (-lim.get("theta_ddot_max", np.nan), "-max")])
    series = [(d["y_desired"], "desired", "k:"), (d["y_simulated"], "design plant (Table II)", "-")]
    if "y_true" in d:
        series.append((d["y_true"], "true plant (Table I, -0.17 +/- 3.0i)", "-"))
    names = [v["name"] for v in summary.get("true_plant_variants", [])]
    for key in sorted(k for k in d if k.startswith("y_variant_")):
        i = int(key.rsplit("_", 1)[1])
        label = names[i] if i < len(names) else key
        series.append((d[key], label[:60], "--"))
    title = "Actual end-effector motion (paper Fig. 6)"
    if "residual_true" in summary:
        title += f"; residual {summary['residual_true'] * 1e3:.1f} mm"
    _figure(out_dir, "fig6_actual_tip.png", t, series, "tip position (m)", title, summary)
