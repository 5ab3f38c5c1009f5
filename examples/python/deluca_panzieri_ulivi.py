"""De Luca, Panzieri & Ulivi, "Stable inversion control for flexible link
manipulators": FLEXARM tracking a 7th-order rest-to-rest tip path
(scenarios/deluca-panzieri-ulivi.json) by the three methods, the nominal
torque of eq. (6), and CVODE runs of the nonlinear model under eq. (20), with
the headline figures of flexinv-manipulator-inversion.

    python examples/python/deluca_panzieri_ulivi.py [scenario.json] [method ...]
"""

import json
import math
import sys
from pathlib import Path

import numpy as np

import flexinv

SCENARIO = Path(__file__).resolve().parents[2] / "scenarios" / "deluca-panzieri-ulivi.json"
DEG = 180.0 / math.pi


def arms_of(s, where):
    """The nominal lumped arm and the perturbed one (frequencies and h scaled)."""
    arm = flexinv.load_lumped_model(str(where.parent / s["model"]))
    p = arm.parameters
    pert = s["perturbation"]
    p.frequency_hz = p.frequency_hz * pert["frequency_scale"]
    p.h = p.h * pert["h_scale"]
    return arm, flexinv.LumpedArm(p)


def settings_of(name, spec):
    st = {"regulation": flexinv.RegulationSettings, "fft": flexinv.FftSettings, "ilc": flexinv.IlcSettings}[name]()
    for key, value in spec.items():
        if key == "filter":
            value = flexinv.LearningFilter.LOW_PASS if value == "low_pass" else flexinv.LearningFilter.MODEL_INVERSE
        setattr(st, key, value)
    return st


def headline(path=SCENARIO, methods=("regulation", "fft", "ilc")):
    path = Path(path)
    s = json.loads(path.read_text())
    arm, perturbed = arms_of(s, path)
    dyn = flexinv.DeformationDynamics(arm)
    n, nq = arm.joints(), arm.dofs()
    y0 = np.array(s["path"]["start_deg"], float) / DEG
    y1 = np.array(s["path"]["end_deg"], float) / DEG
    T, delta = s["path"]["T"], s["delta"]
    tip = flexinv.TipPath.rest_to_rest(y0, y1, T, s["path"]["transition_order"])
    t0, t1 = -delta, T + delta
    fp, fd = np.diag(s["feedback"]["F_P"]).astype(float), np.diag(s["feedback"]["F_D"]).astype(float)
    measure = (flexinv.JointMeasure.COLLOCATED if s["feedback"]["measure"] == "collocated"
               else flexinv.JointMeasure.COORDINATES)
    cs = flexinv.CvodeSettings()
    cs.rtol, cs.atol = s["simulation"]["rtol"], s["simulation"]["atol"]
    dt = s["simulation"]["output_step"]
    times = flexinv.uniform_grid(t0, t1, round((t1 - t0) / dt) + 1)
    times_rest = flexinv.uniform_grid(0.0, t1, round(t1 / dt) + 1)

    def max_error_deg(run, nom):
        yd = np.column_stack([tip(t)[0] for t in run.t])
        return (np.max(np.abs(run.y - yd), axis=1) * DEG).tolist()

    out = {}
    for name in methods:
        if name not in s["methods"]:
            continue
        st = settings_of(name, s["methods"][name])
        if name == "regulation":
            r = flexinv.invert_regulation(dyn, tip, T, st)
        elif name == "fft":
            r = flexinv.invert_fft(dyn, tip, t0, t1, st)
        else:
            r = flexinv.invert_ilc(dyn, tip, t0, t1, st)
        nom = flexinv.NominalTrajectory(dyn, tip, r)        # θ_d (eq. (7)) and τ_d (eq. (6))
        x = nom.state(t0)                                    # the preloaded state
        run = flexinv.simulate_pd(arm, nom, fp, fd, measure, t0, x[:nq], x[nq:], times, cs)
        q_rest = np.zeros(nq)
        q_rest[:n] = tip(0.0)[0]
        rest = flexinv.simulate_pd(arm, nom, fp, fd, measure, 0.0, q_rest, np.zeros(nq), times_rest, cs,
                                   feedforward_from=0.0)
        pert = flexinv.simulate_pd(perturbed, nom, fp, fd, measure, t0, x[:nq], x[nq:], times, cs)
        out[name] = {
            "iterations": r.iterations,
            "stop_reason": r.status.name.lower(),
            "final_residual": r.final_residual,
            "max_tracking_error_deg": max_error_deg(run, nom),
            "max_tracking_error_deg_from_rest": max_error_deg(rest, nom),
            "max_tracking_error_deg_perturbed": max_error_deg(pert, nom),
            "peak_torque": np.max(np.abs(run.u), axis=1).tolist(),
        }
    return out


if __name__ == "__main__":
    args = sys.argv[1:]
    scenario = args.pop(0) if args and args[0].endswith(".json") else SCENARIO
    for method, figures in headline(scenario, tuple(args) or ("regulation", "fft", "ilc")).items():
        print(method)
        for k, v in figures.items():
            print(f"  {k:34s} {v}")
