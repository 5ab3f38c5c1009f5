"""lti from Python against scipy.signal (an independent implementation)."""

import numpy as np
from scipy import signal

import flexinv


def test_zeros_poles_and_dc_gain_match_scipy():
    num, den = [2.0, -3.0, 5.0], [1.0, 4.0, 9.0, 10.0]
    g = flexinv.TransferFunction.from_coefficients(np.array(num), np.array(den))
    z, p, k = signal.tf2zpk(num, den)
    assert np.allclose(np.sort_complex(g.zeros()), np.sort_complex(z), rtol=1e-12)
    assert np.allclose(np.sort_complex(g.poles()), np.sort_complex(p), rtol=1e-12)
    assert abs(g.dc_gain() - 0.5) < 1e-15
    h = flexinv.TransferFunction.from_zpk(z.astype(complex), p.astype(complex), k)
    assert np.allclose(h.num, num, rtol=1e-12) and np.allclose(h.den, den, rtol=1e-12)


def test_state_space_zeros_are_the_transfer_function_zeros():
    rng = np.random.default_rng(3)
    A = rng.standard_normal((5, 5)) - 3 * np.eye(5)
    B, C, D = rng.standard_normal((5, 1)), rng.standard_normal((1, 5)), np.zeros((1, 1))
    z_ref = np.sort_complex(signal.ss2zpk(A, B, C, D)[0])
    z = np.sort_complex(flexinv.StateSpace(A, B, C, D).zeros())
    assert z.size == z_ref.size and np.allclose(z, z_ref, rtol=1e-8)


def test_forced_response_equals_lsim_on_a_piecewise_linear_input():
    rng = np.random.default_rng(5)
    A = rng.standard_normal((4, 4)) - 2 * np.eye(4)
    B, C, D = rng.standard_normal((4, 1)), rng.standard_normal((1, 4)), np.zeros((1, 1))
    t = np.linspace(0, 5, 501)
    u = np.sin(3 * t) + 0.3 * t
    x0 = rng.standard_normal(4)
    r = flexinv.forced_response(flexinv.StateSpace(A, B, C, D), t, u, x0)
    _, y, x = signal.lsim((A, B, C, D), u, t, X0=x0)
    # both are exact for a linearly interpolated input: only rounding differs
    assert np.max(np.abs(r.y[0] - y)) < 1e-10 * max(1, np.max(np.abs(y)))
    assert np.max(np.abs(r.x.T - x)) < 1e-10 * max(1, np.max(np.abs(x)))
