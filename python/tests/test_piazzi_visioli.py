"""Piazzi & Visioli from Python, checked through scipy's forward simulation of
the plant, physical properties of τ*, and the app's summary.json."""

import importlib.util
from math import comb

import numpy as np
import pytest
from scipy import signal

import flexinv
from conftest import ROOT, rel


def load_example(name):
    spec = importlib.util.spec_from_file_location(name, ROOT / "examples" / "python" / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def transition(t, order, y1, tau):
    """y1 · p(t/τ), p(s) = s^{l+1} Σ_k C(l+k, k) (1 − s)^k: rest to rest, C^l (independent formula)."""
    s = np.clip(np.asarray(t) / tau, 0.0, 1.0)
    return y1 * s ** (order + 1) * sum(comb(order + k, k) * (1 - s) ** k for k in range(order + 1))


def random_plant(rng):
    """A stable plant with one non-minimum-phase real zero, one minimum-phase zero and a lightly damped pair."""
    wn, zeta = rng.uniform(2, 6), rng.uniform(0.1, 0.4)
    pole = wn * complex(-zeta, np.sqrt(1 - zeta ** 2))
    zeros = np.array([rng.uniform(5, 15), -rng.uniform(4, 12)], complex)
    poles = np.array([pole, pole.conjugate(), -rng.uniform(0.5, 3)])
    return flexinv.ZpkPlant.with_dc_gain(zeros, poles, rng.uniform(0.5, 2))


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_scipy_lsim_of_the_plant_follows_the_transition(seed):
    rng = np.random.default_rng(seed)
    g = random_plant(rng)
    order, y1 = 3, 0.1
    e = flexinv.InverseExpansion.from_plant(g)
    lim = flexinv.HubLimits(-0.05, 0.2, 0.5, 2.0)
    r = flexinv.minimum_time(e, order, y1, lim)
    assert r.status == flexinv.MinTimeResult.Status.SOLVED, r.message
    inv = flexinv.ExactInversion(e, order, y1, r.tau_star)
    tr = flexinv.truncate(inv, 1e-11, 1e-11)
    t = np.arange(tr.preaction_start, tr.t_f + 2.0, 1e-4)
    theta = flexinv.truncated_value(inv, tr, t)
    sys = signal.ZerosPolesGain(g.zeros, g.poles, g.gain)
    _, y, _ = signal.lsim(sys, theta, t - t[0])
    err = np.max(np.abs(y - transition(t, order, y1, r.tau_star)))
    # lsim's linear hold: h²/8 · max|θ''| · ‖g‖₁ ≈ 1e-8; a wrong inversion misses by > 1e-3
    assert err < 1e-7 * y1 / 0.1, err
    # the command respects the limits it was searched for
    ex = [flexinv.certified_extrema(inv, d) for d in range(3)]
    assert ex[0].max_upper <= lim.theta_max + 1e-9 and ex[0].min_lower >= lim.theta_min - 1e-9
    assert max(ex[1].max_upper, -ex[1].min_lower) <= lim.theta_dot_max + 1e-9
    assert max(ex[2].max_upper, -ex[2].min_lower) <= lim.theta_ddot_max + 1e-9


def test_tau_star_is_minimal_the_active_limit_is_reached():
    rng = np.random.default_rng(7)
    g = random_plant(rng)
    e = flexinv.InverseExpansion.from_plant(g)
    lim = flexinv.HubLimits(-0.05, 0.2, 0.5, 2.0)
    r = flexinv.minimum_time(e, 3, 0.1, lim)
    assert r.minimality == flexinv.Minimality.CERTIFIED
    d = {"position": 0, "velocity": 1, "acceleration": 2}[r.active_constraint]
    bound = {1: lim.theta_dot_max, 2: lim.theta_ddot_max}.get(d)
    # dense samples of θ^(d) from the closed form: at τ* the active limit is touched, at τ*(1 − 1e-3) crossed
    # (θ^(d) may have corners at t = 0 and τ, where the regions meet: sample them too)
    t = np.union1d(np.linspace(-5, r.tau_star + 5, 200001), [0.0, r.tau_star, r.tau_star * (1 - 1e-3)])
    at = flexinv.ExactInversion(e, 3, 0.1, r.tau_star).derivative(t, d)
    below = flexinv.ExactInversion(e, 3, 0.1, r.tau_star * (1 - 1e-3)).derivative(t, d)
    if bound is not None:
        assert np.max(np.abs(at)) <= bound * (1 + 1e-9)
        assert np.max(np.abs(at)) >= bound * (1 - 1e-5)
        assert np.max(np.abs(below)) > bound


def test_headline_figures_equal_the_app_summary(app_summary):
    app = app_summary("flexinv-optimal-inversion", "piazzi-visioli.json")
    py = load_example("piazzi_visioli").headline()
    assert py["active_constraint"] == app["active_constraint"]
    for key in ("tau_star", "t_s", "t_f", "hub_motion_time", "theta_f", "peak_theta_dot", "peak_theta_ddot",
                "tip_error_design", "residual_design"):
        assert rel(py[key], app[key]) <= 1e-12, (key, py[key], app[key])
