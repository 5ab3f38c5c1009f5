"""De Luca, Panzieri & Ulivi from Python: the nominal torque driven through the
nonlinear arm by scipy's solve_ivp (an integrator and a right-hand side of its
own, from B(q), c(q, q̇), D, K, G) against flexinv's CVODE run and the tip
path; N-link arms from beams; the app's summary.json on FLEXARM."""

import importlib.util
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import flexinv
from conftest import ROOT, rel


def load_example(name):
    spec = importlib.util.spec_from_file_location(name, ROOT / "examples" / "python" / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def solve_ivp_open_loop(arm, nom, t0, x0, times):
    n = arm.dofs()
    K, D, G = arm.stiffness(), arm.damping(), arm.input_map()

    def rhs(t, x):
        q, qd = x[:n], x[n:]
        tau = nom.torque(np.array([t]))[:, 0]
        qdd = np.linalg.solve(arm.inertia(q), G @ tau - arm.bias(q, qd) - D @ qd - K @ q)
        return np.concatenate([qd, qdd])

    sol = solve_ivp(rhs, (t0, times[-1]), x0, method="DOP853", t_eval=times, rtol=1e-11, atol=1e-13)
    assert sol.success, sol.message
    return sol.y[:n]


def check_open_loop(arm, tip, t0, t1, result):
    dyn = flexinv.DeformationDynamics(arm)
    nom = flexinv.NominalTrajectory(dyn, tip, result)
    x0 = nom.state(t0)
    nq = arm.dofs()
    times = np.linspace(t0, t1, 301)
    q_ref = solve_ivp_open_loop(arm, nom, t0, x0, times)
    y_ref = arm.output_map() @ q_ref
    cs = flexinv.CvodeSettings()
    cs.rtol, cs.atol = 1e-11, 1e-13
    run = flexinv.simulate_open_loop(arm, nom, t0, x0[:nq], x0[nq:], times, cs)
    yd = np.column_stack([tip(t)[0] for t in times])
    return np.max(np.abs(run.y - y_ref)), np.max(np.abs(y_ref - yd))


def test_flexarm_fft_torque_through_solve_ivp_follows_the_tip_path():
    arm = flexinv.flexarm()
    tip = flexinv.TipPath.rest_to_rest(np.zeros(2), np.radians([45.0, 90.0]), 2.0, 3)
    dyn = flexinv.DeformationDynamics(arm)
    r = flexinv.invert_fft(dyn, tip, -0.5, 2.5)
    assert r.status == flexinv.DeformationStatus.CONVERGED, r.message
    cvode_vs_scipy, tracking = check_open_loop(arm, tip, -0.5, 2.5, r)
    assert cvode_vs_scipy < 1e-8, cvode_vs_scipy
    # open loop, no feedback: the exact inversion keeps the tip on its path (rad);
    # the window's wrap error (δ_rest mismatch at ±Δ) is the floor, far below a degree
    assert tracking < 1e-5, tracking


def test_three_link_arm_from_beams_by_ilc():
    links = [flexinv.LinkParameters(0.5, 1.0, 0, hub_inertia=0.01),
             flexinv.LinkParameters(0.6, 0.8, 2, flexural_rigidity=40.0, damping_ratio=0.02, hub_mass=0.3),
             flexinv.LinkParameters(0.4, 0.4, 1, flexural_rigidity=15.0, damping_ratio=0.02, hub_mass=0.2)]
    arm = flexinv.Manipulator(flexinv.ManipulatorParameters(links, payload_mass=0.1))
    assert (arm.joints(), arm.deformations()) == (3, 3)
    T = 2.0
    tip = flexinv.TipPath.rest_to_rest(np.zeros(3), np.radians([20.0, -15.0, 10.0]), T, 3)
    dyn = flexinv.DeformationDynamics(arm)
    lin = dyn.linearize(dyn.joint_angles(tip(T)[0], dyn.rest_deformation(tip(T)[0])))
    delta = max(2.0, 12.0 / lin.min_decay) if lin.min_decay > 0 else 8.0
    st = flexinv.IlcSettings()
    st.tolerance = 1e-7
    r = flexinv.invert_ilc(dyn, tip, -delta, T + delta, st)
    assert r.status == flexinv.DeformationStatus.CONVERGED, r.message
    cvode_vs_scipy, tracking = check_open_loop(arm, tip, -delta, T + delta, r)
    assert cvode_vs_scipy < 1e-7, cvode_vs_scipy
    assert tracking < 1e-5, tracking


def test_errors_arrive_as_python_exceptions():
    with pytest.raises(flexinv.InvalidArgument, match="length"):
        flexinv.Manipulator(flexinv.ManipulatorParameters([flexinv.LinkParameters(-1.0, 1.0)]))


def test_headline_figures_equal_the_app_summary(app_summary):
    app = app_summary("flexinv-manipulator-inversion", "deluca-panzieri-ulivi.json")
    py = load_example("deluca_panzieri_ulivi").headline()
    for method, figures in py.items():
        a = app["methods"][method]
        assert figures["iterations"] == a["iterations"]
        assert figures["stop_reason"] == a["stop_reason"]
        assert rel(figures["final_residual"], a["final_residual"]) <= 1e-12
        for key in ("max_tracking_error_deg", "max_tracking_error_deg_from_rest",
                    "max_tracking_error_deg_perturbed", "peak_torque"):
            for x, y in zip(figures[key], a[key]):
                assert rel(x, y) <= 1e-12, (method, key, x, y)
