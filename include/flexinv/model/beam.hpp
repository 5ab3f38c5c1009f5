#pragma once
/// \file model/beam.hpp
/// Assumed modes of a uniform Euler–Bernoulli link clamped at the hub: the
/// clamped-free modes of Piazzi & Visioli, eq. (3) (roots of
/// cos(kh) cosh(kh) = −1), and the clamped-with-tip-mass modes (payload M_p,
/// rotary inertia J_p at x = h).
///
/// Conventions (read these before using the numbers):
/// - Mode indices are 0-based: mode i = 0 is the paper's first mode (k_1 h ≈ 1.8751).
/// - Shape: φ_i(x) = W_i(k_i x) / N_i with W(u) = cosh u − cos u − s_i (sinh u − sin u),
///   which is the paper's eq. (3) with c_i > 0 (φ_i''(0) > 0). It is evaluated in
///   the e^{−u} / e^{u−k h} form below, so high modes lose no digits to the
///   cancellation of sinh and cosh.
/// - Normalization, mass-weighted and divided by γ:
///       ∫_0^h φ_i φ_j dx + (M_p/γ) φ_i(h) φ_j(h) + (J_p/γ) φ_i'(h) φ_j'(h) = δ_ij,
///   which is ∫φ_i² = 1 of Piazzi & Visioli for the clamped-free beam (M_p = J_p = 0).
///   With it, ∫ EI φ_i'' φ_j'' dx = γ ω_i² δ_ij.
/// - ω_i = (k_i h)² √(EI / (γ h⁴)) (rad/s).
///
/// Tip-mass boundary conditions at x = h (from the Lagrangian with kinetic energy
/// ½M_p ẇ(h)² + ½J_p ẇ'(h)²): EI w''' = −M_p ω² w and EI w'' = J_p ω² w'. With
/// μ = M_p/(γh), η = J_p/(γh³), β = kh the frequency equation, divided by cosh β, is
///   cos β + sech β + μβ (cos β tanh β − sin β) − ηβ³ (sin β + cos β tanh β)
///     + μηβ⁴ (sech β − cos β) = 0.

#include "flexinv/common.hpp"
#include "flexinv/error.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <vector>

namespace flexinv::model {

/// Physical parameters of a uniform link clamped at the hub. Invariant (checked by
/// validate()): length, linear_density, flexural_rigidity > 0; tip_mass,
/// tip_inertia >= 0; all finite.
struct BeamParameters {
  double length = 1.0;             ///< h (m)
  double linear_density = 1.0;     ///< γ, mass per unit length (kg/m)
  double flexural_rigidity = 1.0;  ///< EI (N·m²)
  double tip_mass = 0.0;           ///< M_p, point mass at x = h (kg); 0 = clamped-free
  double tip_inertia = 0.0;        ///< J_p, rotary inertia at x = h (kg·m²)

  /// Throws InvalidArgument naming the first bad parameter.
  void validate() const {
    flexinv::detail::require_positive("beam length h (m)", length);
    flexinv::detail::require_positive("beam linear density gamma (kg/m)", linear_density);
    flexinv::detail::require_positive("beam flexural rigidity EI (N m^2)", flexural_rigidity);
    flexinv::detail::require_finite("beam tip mass M_p (kg)", tip_mass);
    flexinv::detail::require(tip_mass >= 0, "beam tip mass M_p (kg) must be >= 0 (got ", tip_mass, ")");
    flexinv::detail::require_finite("beam tip inertia J_p (kg m^2)", tip_inertia);
    flexinv::detail::require(tip_inertia >= 0, "beam tip inertia J_p (kg m^2) must be >= 0 (got ",
                    tip_inertia, ")");
  }
  /// μ = M_p / (γ h), the payload-to-link mass ratio.
  double mass_ratio() const { return tip_mass / (linear_density * length); }
  /// η = J_p / (γ h³), the dimensionless tip rotary inertia.
  double inertia_ratio() const {
    return tip_inertia / (linear_density * length * length * length);
  }
};

namespace detail {

/// Scaled frequency equation f(β; μ, η) (see the file comment) and df/dβ.
/// μ = η = 0 gives cos β + sech β, the clamped-free equation cos β cosh β = −1.
inline void beam_characteristic(double b, double mu, double eta, double& f, double& df) {
  const double c = std::cos(b), s = std::sin(b);
  const double e = std::exp(-b);
  const double sech = 2 * e / (1 + e * e);
  const double th = (1 - e * e) / (1 + e * e);
  const double dsech = -sech * th, dth = sech * sech;
  const double b2 = b * b, b3 = b2 * b, b4 = b3 * b;
  f = c + sech + mu * b * (c * th - s) - eta * b3 * (s + c * th) + mu * eta * b4 * (sech - c);
  df = -s + dsech + mu * (c * th - s) + mu * b * (-s * th + c * dth - c) -
       3 * eta * b2 * (s + c * th) - eta * b3 * (c - s * th + c * dth) +
       4 * mu * eta * b3 * (sech - c) + mu * eta * b4 * (dsech + s);
}

/// Root of f in the bracket [lo, hi] (f(lo), f(hi) of opposite signs), by Newton
/// steps kept inside the bracket (bisection when a step leaves it).
inline double beam_bracketed_root(double lo, double hi, double start, double mu, double eta) {
  double flo, dlo, fhi, dhi;
  beam_characteristic(lo, mu, eta, flo, dlo);
  beam_characteristic(hi, mu, eta, fhi, dhi);
  if (flo == 0) return lo;
  if (fhi == 0) return hi;
  const bool rising = fhi > 0;
  double x = start;
  for (int it = 0; it < 200; ++it) {
    double f, df;
    beam_characteristic(x, mu, eta, f, df);
    if (f == 0) return x;
    if ((f > 0) == rising) hi = x; else lo = x;
    double next = (df != 0) ? x - f / df : 0.5 * (lo + hi);
    if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
    const double step = std::abs(next - x);
    x = next;
    if (step <= 2 * std::numeric_limits<double>::epsilon() * std::abs(x) || hi - lo <= 0)
      return x;
    if (hi - lo <= 4 * std::numeric_limits<double>::epsilon() * std::abs(x)) return 0.5 * (lo + hi);
  }
  return x;
}

}  // namespace detail

/// Root β_i = k_i h of cos β cosh β = −1, i = 0, 1, ... (1.8751, 4.6941, 7.8548, ...).
/// Newton on the cancellation-free form cos β + sech β = 0 from (2i+1)π/2, kept
/// inside [iπ, (i+1)π], which holds exactly one root. Accurate to a few ulps for any i.
inline double clamped_free_root(int i) {
  flexinv::detail::require(i >= 0, "clamped_free_root: mode index i must be >= 0 (got ", i, ")");
  const double pi = std::numbers::pi;
  return detail::beam_bracketed_root(i * pi, (i + 1) * pi, (2 * i + 1) * pi / 2, 0.0, 0.0);
}

/// The first n roots β = kh of the tip-mass frequency equation (file comment) for
/// μ = M_p/(γh) >= 0 and η = J_p/(γh³) >= 0, in increasing order; found by a sign
/// scan (f(0) = 2) with step π/32 and refined by safeguarded Newton.
inline std::vector<double> tip_mass_roots(int n, double mu, double eta) {
  flexinv::detail::require(n >= 1, "tip_mass_roots: number of modes n must be >= 1 (got ", n, ")");
  flexinv::detail::require(std::isfinite(mu) && mu >= 0, "tip_mass_roots: mu = M_p/(gamma h) must be >= 0 (got ",
                  mu, ")");
  flexinv::detail::require(std::isfinite(eta) && eta >= 0,
                  "tip_mass_roots: eta = J_p/(gamma h^3) must be >= 0 (got ", eta, ")");
  std::vector<double> roots;
  roots.reserve(static_cast<std::size_t>(n));
  const double pi = std::numbers::pi;
  double a = 0, fa = 2;
  double step = 1e-6;  // geometric near 0 (a heavy payload pushes β_1 towards 0), then π/32
  while (static_cast<int>(roots.size()) < n) {
    const double b = a + step;
    double fb, db;
    detail::beam_characteristic(b, mu, eta, fb, db);
    if (fb == 0) {
      roots.push_back(b);  // exact zero on the grid: the sign flips across it
      fa = -fa;
    } else if ((fa > 0) != (fb > 0)) {
      roots.push_back(detail::beam_bracketed_root(a, b, 0.5 * (a + b), mu, eta));
      fa = fb;
    } else {
      fa = fb;
    }
    a = b;
    step = std::min(2 * step, pi / 32);
  }
  return roots;
}

/// The first n assumed modes of a uniform link clamped at the hub, free or with a
/// tip mass at x = h. Invariant: parameters valid, modes() >= 1, roots increasing;
/// shapes normalized as stated in the file comment (0-based mode indices).
class BeamModes {
 public:
  /// Modes of the beam `p` (clamped-free when M_p = J_p = 0); throws InvalidArgument
  /// on bad parameters or n < 1.
  BeamModes(const BeamParameters& p, int n) : p_(p) {
    p_.validate();
    flexinv::detail::require(n >= 1, "BeamModes: number of modes n must be >= 1 (got ", n,
                    "); a rigid link has no modes, do not build BeamModes for it");
    flexinv::detail::require(n <= 100000, "BeamModes: number of modes n must be <= 100000 (got ", n, ")");
    const double mu = p_.mass_ratio(), eta = p_.inertia_ratio();
    std::vector<double> roots;
    if (mu == 0 && eta == 0) {
      for (int i = 0; i < n; ++i) roots.push_back(clamped_free_root(i));
    } else {
      roots = tip_mass_roots(n, mu, eta);
    }
    modes_.reserve(roots.size());
    for (double b : roots) modes_.push_back(make_mode(b, mu, eta));
  }

  /// Clamped-free modes (Piazzi & Visioli, eq. (3)) of a link h, γ, EI.
  static BeamModes clamped_free(double h, double gamma, double EI, int n) {
    return BeamModes(BeamParameters{h, gamma, EI, 0.0, 0.0}, n);
  }

  /// Number of modes.
  int modes() const { return static_cast<int>(modes_.size()); }
  /// The beam's parameters.
  const BeamParameters& parameters() const { return p_; }

  /// β_i = k_i h (dimensionless root of the frequency equation).
  double root(int i) const { return mode(i).beta; }
  /// k_i (1/m).
  double wavenumber(int i) const { return mode(i).beta / p_.length; }
  /// ω_i = (k_i h)² √(EI/(γ h⁴)) (rad/s).
  double frequency(int i) const {
    const double h2 = p_.length * p_.length;
    return mode(i).beta * mode(i).beta / h2 * std::sqrt(p_.flexural_rigidity / p_.linear_density);
  }
  /// All ω_i (rad/s).
  VectorXd frequencies() const {
    VectorXd w(modes());
    for (int i = 0; i < modes(); ++i) w(i) = frequency(i);
    return w;
  }

  /// φ_i(x), x in [0, h] (1/√m).
  double phi(int i, double x) const { return eval(i, x, 0); }
  /// φ_i'(x) = dφ_i/dx.
  double dphi(int i, double x) const { return eval(i, x, 1); }
  /// φ_i''(x).
  double ddphi(int i, double x) const { return eval(i, x, 2); }
  /// φ_i'''(x).
  double dddphi(int i, double x) const { return eval(i, x, 3); }

  /// φ_i(h), the tip deflection of mode i (±2/√h alternating for the clamped-free beam).
  double tip_phi(int i) const { return mode(i).w[0] / mode(i).norm; }
  /// φ_i'(h), the tip slope of mode i.
  double tip_dphi(int i) const { return wavenumber(i) * mode(i).w[1] / mode(i).norm; }
  /// Φ(h) = [φ_0(h) ... φ_{n−1}(h)].
  VectorXd tip_values() const {
    VectorXd v(modes());
    for (int i = 0; i < modes(); ++i) v(i) = tip_phi(i);
    return v;
  }
  /// [φ_0'(h) ... φ_{n−1}'(h)].
  VectorXd tip_slopes() const {
    VectorXd v(modes());
    for (int i = 0; i < modes(); ++i) v(i) = tip_dphi(i);
    return v;
  }

  /// ∫_0^h φ_i dx, closed form from W'''' = W: (W'''(β) + 2 s) / (k N).
  double integral_phi(int i) const {
    const Mode& m = mode(i);
    return (m.w[3] + 2 * m.s) / (wavenumber(i) * m.norm);
  }
  /// ∫_0^h x φ_i dx, closed form: (β W'''(β) − W''(β) + 2) / (k² N).
  double integral_x_phi(int i) const {
    const Mode& m = mode(i);
    const double k = wavenumber(i);
    return (m.beta * m.w[3] - m.w[2] + 2) / (k * k * m.norm);
  }
  /// ∫_0^h φ_i φ_j dx = δ_ij − (M_p/γ) φ_i(h) φ_j(h) − (J_p/γ) φ_i'(h) φ_j'(h).
  double integral_phi_phi(int i, int j) const {
    const double g = p_.linear_density;
    return (i == j ? 1.0 : 0.0) - p_.tip_mass / g * tip_phi(i) * tip_phi(j) -
           p_.tip_inertia / g * tip_dphi(i) * tip_dphi(j);
  }
  /// ∫_0^h EI φ_i'' φ_j'' dx = γ ω_i² δ_ij (modal stiffness).
  double modal_stiffness(int i, int j) const {
    return i == j ? p_.linear_density * frequency(i) * frequency(i) : 0.0;
  }

 private:
  struct Mode {
    double beta;   // k h
    double s;      // W = cosh − cos − s (sinh − sin)
    double rho;    // (1 − s) e^β / 2: coefficient of e^{u−β}
    double q;      // (1 + s) / 2: coefficient of e^{−u}
    double norm;   // N: φ = W / N
    double w[4];   // W, W', W'', W''' at u = β (derivatives in u)
  };

  const Mode& mode(int i) const {
    flexinv::detail::require(i >= 0 && i < modes(), "BeamModes: mode index i must be in [0, ", modes(),
                    ") (got ", i, "); indices are 0-based");
    return modes_[static_cast<std::size_t>(i)];
  }

  // W^(d)(u) for d = 0..3 in the cancellation-free form
  //   cosh u − s sinh u = ρ e^{u−β} + q e^{−u}.
  static double w_of(const Mode& m, double u, int d) {
    const double ep = std::exp(u - m.beta), em = std::exp(-u);
    const double c = std::cos(u), sn = std::sin(u);
    switch (d) {
      case 0: return m.rho * ep + m.q * em - c + m.s * sn;
      case 1: return m.rho * ep - m.q * em + sn + m.s * c;
      case 2: return m.rho * ep + m.q * em + c - m.s * sn;
      default: return m.rho * ep - m.q * em - sn - m.s * c;
    }
  }

  Mode make_mode(double b, double mu, double eta) const {
    Mode m{};
    m.beta = b;
    const double c = std::cos(b), sn = std::sin(b);
    const double e1 = std::exp(-b), e2 = e1 * e1;
    // s from the shear condition W'''(β) = −μβ W(β), scaled by 2e^{−β}; its
    // denominator is positive for β > 0.
    const double den = (1 + e2 + 2 * c * e1) + mu * b * (1 - e2 - 2 * sn * e1);
    m.s = ((1 - e2 - 2 * sn * e1) + mu * b * (1 + e2 - 2 * c * e1)) / den;
    m.rho = (e1 + c + sn + mu * b * (c - sn - e1)) / den;
    m.q = 0.5 * (1 + m.s);
    for (int d = 0; d < 4; ++d) m.w[d] = w_of(m, b, d);
    // ∫_0^β W² du from W'''' = W and W(0) = W'(0) = 0:
    //   ¼ [3 W W''' − W' W'' + β (W² − 2 W' W''' + W''²)] at u = β.
    const double W = m.w[0], W1 = m.w[1], W2 = m.w[2], W3 = m.w[3];
    const double iww = 0.25 * (3 * W * W3 - W1 * W2 + b * (W * W - 2 * W1 * W3 + W2 * W2));
    const double h = p_.length;
    const double n2 = h / b * (iww + mu * b * W * W + eta * b * b * b * W1 * W1);
    m.norm = std::sqrt(n2);
    return m;
  }

  double eval(int i, double x, int d) const {
    const Mode& m = mode(i);
    const double h = p_.length;
    flexinv::detail::require(std::isfinite(x) && x >= -1e-12 * h && x <= h * (1 + 1e-12),
                    "BeamModes: position x must be in [0, h] = [0, ", h, "] (got ", x, ")");
    x = std::min(std::max(x, 0.0), h);
    const double k = m.beta / h;
    return std::pow(k, d) * w_of(m, k * x, d) / m.norm;
  }

  BeamParameters p_;
  std::vector<Mode> modes_;
};

}  // namespace flexinv::model
