// Exact modal response of a proper plant with simple poles to a piecewise
// polynomial command, and the settle / residual measurement of the comparison.

#include "flexinv/compare/modal_response.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace flexinv::compare {

namespace {

using C = std::complex<double>;
constexpr double kTwoPi = 6.283185307179586;

/// I_j(h) = ∫_0^h e^{p(h−σ)} σ^j dσ for j = 0..deg: series for |ph| ≤ 0.5
/// (no cancellation), the recurrence I_j = (j I_{j−1} − h^j)/p otherwise.
void integrals(C p, double h, int deg, C* I) {
  const C ph = p * h;
  if (std::abs(ph) <= 0.5) {
    double fact_j = 1;  // j!
    for (int j = 0; j <= deg; ++j) {
      if (j > 0) fact_j *= j;
      // Σ_k (ph)^k / (k + j + 1)!
      double denom = 1;
      for (int i = 2; i <= j + 1; ++i) denom *= i;
      C term = 1.0 / denom, sum = 0;
      for (int k = 0; k < 40; ++k) {
        sum += term;
        term *= ph / double(k + j + 2);
        if (std::abs(term) < 1e-18 * std::abs(sum)) break;
      }
      I[j] = std::pow(h, j + 1) * fact_j * sum;
    }
    return;
  }
  I[0] = (std::exp(ph) - 1.0) / p;
  double hj = 1;
  for (int j = 1; j <= deg; ++j) {
    hj *= h;
    I[j] = (double(j) * I[j - 1] - hj) / p;
  }
}

/// Value of the piece polynomial c (ascending, local time) at tau.
double horner(const MatrixXd& c, double tau) {
  double v = 0;
  for (Eigen::Index j = c.rows() - 1; j >= 0; --j) v = v * tau + c(j, 0);
  return v;
}

/// The modes' states ξ(τ) inside a piece from its start state.
struct PieceEval {
  const ModalPlant& g;
  void advance(const std::vector<C>& x0, const MatrixXd& c, double tau, std::vector<C>& out) const {
    const int deg = int(c.rows()) - 1;
    C I[16];
    out.resize(x0.size());
    for (std::size_t k = 0; k < x0.size(); ++k) {
      const C p = g.poles()[k];
      integrals(p, tau, deg, I);
      C s = std::exp(p * tau) * x0[k];
      for (int j = 0; j <= deg; ++j) s += c(j, 0) * I[j];
      out[k] = s;
    }
  }
  double output(const std::vector<C>& x, double u) const {
    double y = g.direct() * u;
    for (std::size_t k = 0; k < x.size(); ++k) y += g.weights()[k] * std::real(g.residues()[k] * x[k]);
    return y;
  }
};

void check_command(const lti::PiecewisePolynomial<double>& u) {
  detail::require(u.pieces() > 0, "measure: the command has no pieces");
  detail::require<DimensionError>(u.channels() == 1, "measure: the command must have one channel (got ",
                                  u.channels(), ")");
  for (Eigen::Index k = 0; k < u.pieces(); ++k)
    detail::require(u.coefficients(k).rows() <= 16, "measure: piece ", k, " has degree ",
                    u.coefficients(k).rows() - 1, "; at most 15 is supported");
}

}  // namespace

ModalPlant::ModalPlant(const inversion::ZpkPlant<double>& g) {
  g.validate();
  const Eigen::Index m = g.zeros.size(), n = g.poles.size();
  detail::require<NotApplicable>(m <= n, "ModalPlant: improper plant (", m, " zeros, ", n,
                                 " poles) has no modal realization");
  for (Eigen::Index i = 0; i < n; ++i)
    for (Eigen::Index j = 0; j < i; ++j)
      detail::require<NotApplicable>(std::abs(g.poles[i] - g.poles[j]) > 1e-9 * std::max(1.0, std::abs(g.poles[i])),
                                     "ModalPlant: repeated pole ", g.poles[i],
                                     "; the modal measurement needs simple poles");
  direct_ = m == n ? g.gain : 0.0;
  for (Eigen::Index i = 0; i < n; ++i) {
    const C p = g.poles[i];
    if (std::imag(p) < 0) continue;
    C r(g.gain);
    for (Eigen::Index j = 0; j < m; ++j) r *= p - g.zeros[j];
    for (Eigen::Index j = 0; j < n; ++j)
      if (j != i) r /= p - g.poles[j];
    poles_.push_back(p);
    residues_.push_back(r);
    weights_.push_back(std::imag(p) == 0 ? 1.0 : 2.0);
  }
}

double ModalPlant::dc_gain() const {
  double g = direct_;
  for (std::size_t k = 0; k < poles_.size(); ++k) {
    detail::require(std::abs(poles_[k]) > 0, "ModalPlant::dc_gain: a pole lies at s = 0");
    g -= weights_[k] * std::real(residues_[k] / poles_[k]);
  }
  return g;
}

bool ModalPlant::stable() const {
  return std::all_of(poles_.begin(), poles_.end(), [](C p) { return std::real(p) < 0; });
}

VectorXd modal_response(const ModalPlant& g, const lti::PiecewisePolynomial<double>& u, const VectorXd& times) {
  check_command(u);
  const double t0 = u.breakpoint(0);
  VectorXd y(times.size());
  std::vector<C> x(g.poles().size(), C(0)), tmp;
  const PieceEval ev{g};
  Eigen::Index piece = 0;
  for (Eigen::Index i = 0; i < times.size(); ++i) {
    const double t = times[i];
    detail::require(t >= t0 && (i == 0 || t >= times[i - 1]), "modal_response: times must be sorted and >= ",
                    t0, " (entry ", i, " is ", t, ")");
    while (piece + 1 < u.pieces() && u.breakpoint(piece + 1) <= t) {
      ev.advance(x, u.coefficients(piece), u.breakpoint(piece + 1) - u.breakpoint(piece), tmp);
      x.swap(tmp);
      ++piece;
    }
    const double tau = t - u.breakpoint(piece);
    ev.advance(x, u.coefficients(piece), tau, tmp);
    y[i] = ev.output(tmp, horner(u.coefficients(piece), tau));
  }
  return y;
}

ResponsePeak response_peak(const ModalPlant& g, const lti::PiecewisePolynomial<double>& u, double step,
                           double tail) {
  check_command(u);
  detail::require(std::isfinite(step) && step > 0, "response_peak: step must be > 0 (got ", step, ")");
  detail::require(std::isfinite(tail) && tail >= 0, "response_peak: tail must be >= 0 (got ", tail, ")");
  const double t0 = u.breakpoint(0), t1 = u.breakpoint(u.pieces() - 1) + tail;
  const Eigen::Index n = std::max<Eigen::Index>(2, Eigen::Index(std::ceil((t1 - t0) / step)) + 1);
  const VectorXd ts = VectorXd::LinSpaced(n, t0, t1);
  const VectorXd y = modal_response(g, u, ts);
  ResponsePeak r;
  r.samples = long(n);
  Eigen::Index i = 0;
  r.value = y.cwiseAbs().maxCoeff(&i);
  r.time = ts[i];
  double a = ts[std::max<Eigen::Index>(0, i - 1)], b = ts[std::min(n - 1, i + 1)];
  auto f = [&](double t) {
    VectorXd one(1);
    one[0] = t;
    ++r.samples;
    return std::abs(modal_response(g, u, one)[0]);
  };
  const double gr = 0.6180339887498949;
  for (int it = 0; it < 50 && b - a > 1e-12 * std::max(1.0, std::abs(b)); ++it) {
    const double c1 = b - gr * (b - a), c2 = a + gr * (b - a);
    if (f(c1) > f(c2)) b = c2;
    else a = c1;
  }
  const double tm = (a + b) / 2, vm = f(tm);
  if (vm > r.value) {
    r.value = vm;
    r.time = tm;
  }
  return r;
}

Measurement measure(const ModalPlant& g, const lti::PiecewisePolynomial<double>& u, double move,
                    const MeasureSettings& st) {
  check_command(u);
  detail::require(std::isfinite(move) && move != 0, "measure: move must be finite and nonzero (got ", move, ")");
  detail::require(st.settle_band > 0 && st.settle_band < 1, "measure: settle_band must be in (0, 1) (got ",
                  st.settle_band, ")");
  detail::require<NotApplicable>(g.stable(), "measure: the plant has a pole with Re p >= 0: no bounded "
                                 "residual vibration exists; give a stable true plant");
  const Eigen::Index K = u.pieces();
  detail::require(u.coefficients(K - 1).rows() == 1,
                  "measure: the last piece of the command must be constant (the command must come to rest)");
  const std::size_t nm = g.poles().size();
  const double amove = std::abs(move), band = st.settle_band * amove;
  const PieceEval ev{g};
  Measurement r;
  Eigen::Index first = 0;
  while (first < K - 1 && u.coefficients(first).cwiseAbs().maxCoeff() == 0) ++first;
  r.move_start = u.breakpoint(first);
  r.command_end = u.breakpoint(K - 1);
  const double uf = u.coefficients(K - 1)(0, 0);
  r.y_final = g.dc_gain() * uf;

  // forward pass: the modes' states at every breakpoint (cached integrals for equal widths)
  std::vector<std::vector<C>> states(std::size_t(K), std::vector<C>(nm, C(0)));
  {
    double hprev = -1;
    int dprev = -1;
    std::vector<std::array<C, 17>> cache(nm);  // [0] = e^{ph}, [1 + j] = I_j(h)
    for (Eigen::Index k = first; k + 1 < K; ++k) {
      const double h = u.breakpoint(k + 1) - u.breakpoint(k);
      const MatrixXd& c = u.coefficients(k);
      const int deg = int(c.rows()) - 1;
      // widths that differ only by the rounding of the breakpoints (uniform cells) share one
      // exponential: the error is |p|·8ε·|t| per piece, far below the commands' own accuracy
      const double round = 8 * std::numeric_limits<double>::epsilon() *
                           std::max(std::abs(u.breakpoint(k)), std::abs(u.breakpoint(k + 1)));
      if (std::abs(h - hprev) > round || deg > dprev) {
        for (std::size_t m = 0; m < nm; ++m) {
          cache[m][0] = std::exp(g.poles()[m] * h);
          integrals(g.poles()[m], h, deg, &cache[m][1]);
        }
        hprev = h;
        dprev = deg;
      }
      for (std::size_t m = 0; m < nm; ++m) {
        C s = cache[m][0] * states[std::size_t(k)][m];
        for (int j = 0; j <= deg; ++j) s += c(j, 0) * cache[m][1 + j];
        states[std::size_t(k + 1)][m] = s;
      }
    }
  }

  // free response after the command: y − y_final = Σ Re(c_k e^{p_k s})
  std::vector<C> amp(nm);
  for (std::size_t m = 0; m < nm; ++m)
    amp[m] = g.weights()[m] * g.residues()[m] * (states[std::size_t(K - 1)][m] + uf / g.poles()[m]);
  auto free_resp = [&](double s) {
    double v = 0;
    for (std::size_t m = 0; m < nm; ++m) v += std::real(amp[m] * std::exp(g.poles()[m] * s));
    return v;
  };
  auto envelope = [&](double s) {
    double e = 0;
    for (std::size_t m = 0; m < nm; ++m) e += std::abs(amp[m]) * std::exp(std::real(g.poles()[m]) * s);
    return e;
  };
  auto step_at = [&](double s) {
    double d = st.max_step > 0 ? st.max_step : std::numeric_limits<double>::infinity();
    for (std::size_t m = 0; m < nm; ++m)
      if (std::abs(amp[m]) * std::exp(std::real(g.poles()[m]) * s) > st.significance * amove)
        d = std::min(d, kTwoPi / (60 * std::abs(g.poles()[m])));
    return std::isfinite(d) ? d : 1e-2;
  };
  double s = 0, best = std::abs(free_resp(0)), s_best = 0, s_out = -1, d_out = 0;
  if (best > band) s_out = 0;
  {
    std::vector<C> z(nm), e(nm);
    for (std::size_t m = 0; m < nm; ++m) e[m] = amp[m];
    double prev = free_resp(0), prev2 = prev;
    for (;;) {
      const double d = step_at(s);
      for (std::size_t m = 0; m < nm; ++m) {
        z[m] = std::exp(g.poles()[m] * d);
        e[m] = amp[m] * std::exp(g.poles()[m] * s);  // re-anchor each chunk (no drift)
      }
      for (int i = 0; i < 256; ++i) {
        double v = 0;
        for (std::size_t m = 0; m < nm; ++m) {
          e[m] *= z[m];
          v += std::real(e[m]);
        }
        s += d;
        ++r.samples;
        if (std::abs(v) > band) {
          s_out = s;
          d_out = d;
        }
        if (std::abs(prev) >= best && std::abs(prev) >= std::abs(v) && std::abs(prev) >= std::abs(prev2)) {
          // a local peak of |f| at s − d: golden-section refinement on [s − 2d, s]
          double a = std::max(0.0, s - 2 * d), b = s;
          const double gr = 0.6180339887498949;
          for (int it = 0; it < 60; ++it) {
            const double c1 = b - gr * (b - a), c2 = a + gr * (b - a);
            if (std::abs(free_resp(c1)) > std::abs(free_resp(c2))) b = c2;
            else a = c1;
          }
          const double sp = (a + b) / 2, vp = std::abs(free_resp(sp));
          if (vp > best) { best = vp; s_best = sp; }
          if (std::abs(prev) > best) { best = std::abs(prev); s_best = s - d; }
        }
        prev2 = prev;
        prev = v;
      }
      const double env = envelope(s);
      if (env < band && env <= best) break;
      if (s > st.horizon) {
        r.settled = false;
        break;
      }
    }
  }
  r.residual_vibration = best / amove;
  r.residual_time = r.command_end + s_best;
  if (!r.settled) {
    r.settle_time = std::numeric_limits<double>::infinity();
    return r;
  }
  auto bisect = [&](auto f, double a, double b) {  // f(a) out of band, f(b) inside
    for (int it = 0; it < 80 && b - a > 1e-10; ++it) {
      const double mid = (a + b) / 2;
      (std::abs(f(mid)) > band ? a : b) = mid;
    }
    return (a + b) / 2;
  };
  if (s_out >= 0) {
    // the last sample outside the band and the next one (inside): bisect the crossing
    r.settle_time = r.command_end + bisect(free_resp, s_out, s_out + (d_out > 0 ? d_out : step_at(s_out))) - r.move_start;
    return r;
  }
  // inside the band for all t >= command_end: scan the command backwards
  // step: 1/60 of the period of the fastest mode that can move y by 1e-3 of the band (its
  // contribution |w r x| at some breakpoint); a mode below that cannot take y across the band
  double dcmd = std::numeric_limits<double>::infinity(), dslow = 0;
  for (std::size_t m = 0; m < nm; ++m) {
    const double dm = kTwoPi / (60 * std::abs(g.poles()[m]));
    dslow = std::max(dslow, dm);
    double contrib = 0;
    for (Eigen::Index k = first; k < K; ++k)
      contrib = std::max(contrib, g.weights()[m] * std::abs(g.residues()[m] * states[std::size_t(k)][m]));
    if (contrib > 1e-3 * band) dcmd = std::min(dcmd, dm);
  }
  if (!std::isfinite(dcmd)) dcmd = dslow;
  if (st.max_step > 0) dcmd = std::min(dcmd, st.max_step);
  std::vector<C> x;
  for (Eigen::Index k = K - 2; k >= first; --k) {
    const MatrixXd& c = u.coefficients(k);
    const double h = u.breakpoint(k + 1) - u.breakpoint(k);
    const int n = std::max(1, int(std::ceil(h / dcmd)));
    auto f = [&](double tau) {
      ev.advance(states[std::size_t(k)], c, tau, x);
      return ev.output(x, horner(c, tau)) - r.y_final;
    };
    for (int i = n - 1; i >= 0; --i) {
      const double tau = h * double(i) / n;
      ++r.samples;
      if (std::abs(f(tau)) > band) {
        r.settle_time = u.breakpoint(k) + bisect(f, tau, h * double(i + 1) / n) - r.move_start;
        return r;
      }
    }
  }
  r.settle_time = 0;  // never outside the band
  return r;
}

}  // namespace flexinv::compare
