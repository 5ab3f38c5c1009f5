"""Piazzi & Visioli, "End-point control of a flexible link via optimal dynamic
inversion": the minimum-time exact inversion of scenarios/piazzi-visioli.json
from Python, with the headline figures of flexinv-optimal-inversion.

    python examples/python/piazzi_visioli.py [scenario.json]
"""

import json
import sys
from pathlib import Path

import numpy as np

import flexinv

SCENARIO = Path(__file__).resolve().parents[2] / "scenarios" / "piazzi-visioli.json"


def complex_array(values):
    """Scenario numbers: a real, or [re, im]."""
    return np.array([complex(*v) if isinstance(v, list) else complex(v) for v in values])


def plant_of(spec, y1):
    g = flexinv.ZpkPlant(complex_array(spec["zeros"]), complex_array(spec["poles"]), 1.0)
    return flexinv.ZpkPlant.with_dc_gain(g.zeros, g.poles, y1 / spec["theta_f"])


def headline(path=SCENARIO):
    s = json.loads(Path(path).read_text())
    y1, order = s["y1"], s["order"]
    plant = plant_of(s["plant"], y1)
    lim = flexinv.HubLimits(**s["limits"])
    ms = flexinv.MinTimeSettings()
    for key, value in s["search"].items():
        setattr(ms, key, value)

    e = flexinv.InverseExpansion.from_plant(plant)          # G⁻¹ = P + Σ ρ/(s − z), once per plant
    r = flexinv.minimum_time(e, order, y1, lim, ms)          # τ*, certified
    inv = flexinv.ExactInversion(e, order, y1, r.tau_star)   # θ(t; τ*) of eq. (13)
    ex = [flexinv.certified_extrema(inv, d) for d in range(3)]
    tr = flexinv.truncate(inv, s["eps0"], s["eps1"])         # t_s, t_f
    t_end = max(tr.t_f, r.tau_star) + s["simulation"]["after_t_f"]
    grid = flexinv.uniform_grid(tr.preaction_start, t_end, s["simulation"]["samples"])
    check = flexinv.simulate_tip(plant, inv, tr, grid)       # exact forced response of the plant
    return {
        "tau_star": r.tau_star,
        "active_constraint": r.active_constraint,
        "t_s": tr.preaction_start,
        "t_f": tr.t_f,
        "hub_motion_time": tr.t_f - tr.preaction_start,
        "theta_f": inv.theta_f,
        "peak_theta_dot": max(ex[1].max_lower, -ex[1].min_upper),
        "peak_theta_ddot": max(ex[2].max_lower, -ex[2].min_upper),
        "tip_error_design": check.tip_error,
        "residual_design": check.residual,
    }


if __name__ == "__main__":
    for k, v in headline(sys.argv[1] if len(sys.argv) > 1 else SCENARIO).items():
        print(f"{k:20s} {v}")
