"""Jetto, Orsini & Romagnoli, "Constrained optimal end-effector positioning
using pseudo-inversion and B-splines": UA and CA on scenarios/
jetto-orsini-romagnoli.json from Python (the inverter is built once and solves
many transitions), with the headline figures of flexinv-bspline-pseudoinversion.

    python examples/python/jetto_orsini_romagnoli.py [scenario.json]
"""

import json
import sys
from pathlib import Path

import numpy as np

import flexinv

SCENARIO = Path(__file__).resolve().parents[2] / "scenarios" / "jetto-orsini-romagnoli.json"


def closed_loop_of(s):
    """Plant (36) balanced, then state feedback + error integrator placing the poles."""
    p = s["plant"]
    raw = flexinv.TransferFunction.from_coefficients(np.array(p["num"], float),
                                                     np.array(p["den"], float)).to_state_space()
    plant = flexinv.balance_plant(raw)
    poles = np.array([complex(*v) for v in s["controller"]["poles"]])
    return flexinv.servo_design(plant, poles).closed_loop


def settings_of(s):
    ps = flexinv.PseudoSettings()
    ps.control_points = s["spline"]["control_points"]
    ps.degree = s["spline"]["degree"]
    ps.transient_time = s["transient_time"]
    ps.sample_step = s["sample_step"]
    ps.q1, ps.q2 = s["q1"], s["q2"]
    ps.u_min, ps.u_max = s["bounds"]["u_min"], s["bounds"]["u_max"]
    return ps


def metrics(sol, trace, desired, rms_end, band):
    """The app's figures of one approach, from the exact simulation on the fine grid."""
    t, y, u = trace.times, trace.y, trace.u
    e = y - desired(t)
    tol = band * max(abs(desired.y_final - desired.y0), 1e-300)
    outside = np.nonzero(np.abs(y - desired.y_final) > tol)[0]
    m = {
        "cost": sol.cost,
        "tracking_cost": sol.tracking_cost,
        "max_abs_u": float(np.max(np.abs(u))),
        "max_tracking_error": float(np.max(np.abs(e))),
        "rms_tracking_error": float(np.sqrt(np.mean(e[t <= rms_end + 1e-12] ** 2))),
        "settling_time": float(t[outside[-1]]) if outside.size else 0.0,
    }
    if sol.c_u.size:
        m["max_abs_uhat"] = float(np.max(np.abs(trace.u_hat)))
        m["max_abs_u_minus_uhat"] = float(np.max(np.abs(u - trace.u_hat)))
    return m


def headline(path=SCENARIO):
    s = json.loads(Path(path).read_text())
    loop = closed_loop_of(s)
    d = s["desired"]
    desired = flexinv.DesiredPath.s_curve(d["a"], d["b"], d.get("y0", 0.0), d["y_final"])
    inverter = flexinv.PseudoInverter(loop, settings_of(s))       # D and DᵀD, once
    ca = inverter.solve(flexinv.Approach.CONSTRAINED, desired)     # |û| ≤ 4 (eq. (35))
    ua = inverter.solve(flexinv.Approach.UNCONSTRAINED, desired)
    ev = s.get("evaluation", {})
    fine, rms_end, band = ev.get("fine_factor", 10), ev.get("rms_until", 3.0), ev.get("settling_band", 0.02)
    n = round(s["transient_time"] / s["sample_step"]) * fine
    grid = flexinv.uniform_grid(0.0, s["transient_time"], n + 1)
    out = {"u_steady": ca.u_ss, "r_steady": ca.r_ss, "ca_status": ca.box.status.name}
    for name, sol in (("ua", ua), ("ca", ca)):
        trace = flexinv.simulate_closed_loop(loop, sol, grid)      # exact response, independent of D
        out[name] = metrics(sol, trace, desired, rms_end, band)
    # set-point switching (Remark 1): the same inverter, solved on line per transition
    sp = s.get("setpoints")
    if sp:
        segs = flexinv.switch_setpoints(inverter, flexinv.Approach.CONSTRAINED, sp["times"], sp["values"],
                                        d.get("y0", 0.0), d["b"])
        out["setpoint_compute_times_s"] = [g.compute_time_s for g in segs]
    return out


if __name__ == "__main__":
    for k, v in headline(sys.argv[1] if len(sys.argv) > 1 else SCENARIO).items():
        print(f"{k:26s} {v}")
