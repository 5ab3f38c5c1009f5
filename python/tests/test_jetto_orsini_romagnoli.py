"""Jetto, Orsini & Romagnoli from Python: scipy.optimize.lsq_linear as the
oracle of the box solver, scipy.signal.lsim as the closed loop's forward
simulation, and the app's summary.json on the paper scenario."""

import importlib.util

import numpy as np
import pytest
from scipy import optimize, signal

import flexinv
from conftest import ROOT, rel


def load_example(name):
    spec = importlib.util.spec_from_file_location(name, ROOT / "examples" / "python" / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.parametrize("seed", range(5))
def test_box_lsq_equals_scipy_lsq_linear(seed):
    rng = np.random.default_rng(seed)
    m, n = 30, 8
    D = rng.standard_normal((m, n))
    b = 3 * rng.standard_normal(m)
    lo, hi = -0.5 * np.ones(n), 0.5 * np.ones(n)
    lo[0], hi[1] = -np.inf, np.inf
    r = flexinv.solve_box_lsq(D, b, lo, hi)
    assert r.status == flexinv.BoxLsqStatus.OPTIMAL, r.message
    ref = optimize.lsq_linear(D, b, bounds=(lo, hi), method="bvls", tol=1e-14)
    assert np.max(np.abs(r.x - ref.x)) < 1e-10
    assert abs(r.objective - 2 * ref.cost) <= 1e-12 * max(1.0, 2 * ref.cost)
    assert np.any((r.x <= lo) | (r.x >= hi)), "the planted problem must have active bounds"


def test_box_lsq_rejects_crossed_bounds_with_the_cpp_error():
    with pytest.raises(flexinv.Infeasible):
        flexinv.solve_box_lsq(np.eye(2), np.ones(2), np.array([1.0, 0.0]), np.array([0.0, 1.0]))


@pytest.fixture(scope="module")
def paper():
    ex = load_example("jetto_orsini_romagnoli")
    import json
    s = json.loads(ex.SCENARIO.read_text())
    loop = ex.closed_loop_of(s)
    inv = flexinv.PseudoInverter(loop, ex.settings_of(s))
    d = s["desired"]
    desired = flexinv.DesiredPath.s_curve(d["a"], d["b"], 0.0, d["y_final"])
    return ex, s, loop, inv, desired


def test_ca_through_scipy_lsim_stays_in_the_bounds_and_tracks(paper):
    ex, s, loop, inv, desired = paper
    ca = inv.solve(flexinv.Approach.CONSTRAINED, desired)
    assert ca.box.status == flexinv.BoxLsqStatus.OPTIMAL
    t = np.linspace(0, s["transient_time"], 15001)
    r = ca.reference(t)
    # r is a cubic spline; lsim's linear hold on a 1 ms grid is accurate to ~1e-7 of the figures below
    _, yu, _ = signal.lsim((loop.A, loop.B, loop.C, loop.D), r, t)
    trace = flexinv.simulate_closed_loop(loop, ca, t)
    assert np.max(np.abs(yu[:, 0] - trace.y)) < 1e-5
    assert np.max(np.abs(yu[:, 1] - trace.u)) < 1e-3 * np.max(np.abs(trace.u))
    u_min, u_max = s["bounds"]["u_min"], s["bounds"]["u_max"]
    assert np.all(ca.c_u >= u_min - 1e-12) and np.all(ca.c_u <= u_max + 1e-12)
    # settles to the set point: y within 2 % of the move after the paper's 6 s
    assert np.max(np.abs(yu[t >= 6, 0] - 1.0)) < 0.02


def test_staged_and_dense_factorizations_agree_and_simulate_alike(paper):
    # the time-staged factorization (no O(l^3) step) against the dense one on the
    # paper problem at l = 240: the same control points, checked again by lsim
    ex, s, loop, _, desired = paper
    out = {}
    for fac in (flexinv.PseudoFactorization.DENSE, flexinv.PseudoFactorization.STAGED):
        st = ex.settings_of(s)
        st.control_points = 240
        st.factorization = fac
        ca = flexinv.PseudoInverter(loop, st).solve(flexinv.Approach.CONSTRAINED, desired)
        assert ca.box.status == flexinv.BoxLsqStatus.OPTIMAL
        out[fac] = ca
    a, b = out[flexinv.PseudoFactorization.DENSE], out[flexinv.PseudoFactorization.STAGED]
    assert np.max(np.abs(a.c_u - b.c_u)) <= 1e-9 * np.max(np.abs(a.c_u))
    assert np.max(np.abs(a.c_r - b.c_r)) <= 1e-9 * np.max(np.abs(a.c_r))
    t = np.linspace(0, s["transient_time"], 15001)
    _, yu, _ = signal.lsim((loop.A, loop.B, loop.C, loop.D), b.reference(t), t)
    assert np.max(np.abs(yu[t >= 6, 0] - 1.0)) < 0.02


def test_built_once_solved_many(paper):
    ex, s, loop, inv, desired = paper
    first = inv.solve(flexinv.Approach.CONSTRAINED, desired)
    other = inv.solve(flexinv.Approach.CONSTRAINED, flexinv.DesiredPath.s_curve(0.0, 0.5, 0.0, 0.5))
    again = inv.solve(flexinv.Approach.CONSTRAINED, desired)
    assert np.array_equal(first.c_r, again.c_r) and not np.allclose(first.c_r, other.c_r)
    # a Python callable as y_d gives the same transition as the C++ S-curve
    py = flexinv.DesiredPath.from_callable(lambda t: float(desired(np.array([t]))[0]), desired.transition_time, 1.0)
    assert np.max(np.abs(inv.solve(flexinv.Approach.CONSTRAINED, py).c_r - first.c_r)) < 1e-12


def test_setpoint_switching_chains_the_states(paper):
    ex, s, loop, inv, desired = paper
    sp = s["setpoints"]
    segs = flexinv.switch_setpoints(inv, flexinv.Approach.CONSTRAINED, sp["times"], sp["values"], 0.0,
                                    s["desired"]["b"])
    assert [g.to_value for g in segs] == sp["values"]
    for a, b in zip(segs, segs[1:]):
        # the next transition starts from the state the previous one left (exact simulation)
        t = np.linspace(0, b.t_start - a.t_start, 3001)
        tr = flexinv.simulate_closed_loop(loop, a.solution, t, a.x_start)
        assert np.max(np.abs(tr.x_end - b.x_start)) <= 1e-9 * max(1.0, np.max(np.abs(b.x_start)))


def test_headline_figures_equal_the_app_summary(app_summary):
    app = app_summary("flexinv-bspline-pseudoinversion", "jetto-orsini-romagnoli.json")
    py = load_example("jetto_orsini_romagnoli").headline()
    assert rel(py["u_steady"], app["u_steady"]) <= 1e-12
    assert rel(py["r_steady"], app["r_steady"]) <= 1e-12
    for approach in ("ua", "ca"):
        for key, value in py[approach].items():
            assert rel(value, app[approach][key]) <= 1e-12, (approach, key, value, app[approach][key])
