#pragma once
/// \file compare/commands.hpp
/// The commands the comparison feeds to the true plant, each the fastest its
/// own construction allows under the same hub limits: the rigid time-optimal
/// rest-to-rest profile (unshaped), that profile convolved with an input
/// shaper (with the rigid limits raised as far as the shaped command still
/// respects the real ones), and Piazzi & Visioli's minimum-time exact
/// inversion (τ* by certified bisection).

#include "flexinv/common.hpp"
#include "flexinv/inversion/analytic.hpp"
#include "flexinv/compare/modal_response.hpp"
#include "flexinv/inversion/min_time.hpp"
#include "flexinv/inversion/pseudo.hpp"
#include "flexinv/lti/state_space.hpp"
#include "flexinv/lti/piecewise.hpp"
#include "flexinv/shaping/impulses.hpp"

#include <limits>
#include <string>
#include <vector>

namespace flexinv::compare {

using HubLimits = inversion::HubLimits<double>;

/// Peaks of a command u (the hub angle θ for Piazzi & Visioli's plant).
struct CommandPeaks {
  double max_input = 0, min_input = 0;  ///< max and min of u
  double velocity = 0;                  ///< max |u'|
  double acceleration = 0;              ///< max |u''|
  double jerk = 0;                      ///< max |u'''| (between breakpoints)
  bool exact = true;                    ///< false when a piece of degree > 3 was sampled
};

/// Peaks of u over all pieces: exact for pieces of degree ≤ 3 (endpoints and
/// the stationary points of each derivative), 256-point sampling otherwise.
CommandPeaks command_peaks(const lti::PiecewisePolynomial<double>& u);

/// True when the peaks are inside the limits (relative slack rel_tol).
bool within_limits(const CommandPeaks& p, const HubLimits& lim, double rel_tol = 1e-9);

/// A command of the comparison.
struct Command {
  std::string name;                  ///< method name of the output contract
  lti::PiecewisePolynomial<double> u;  ///< the command (last piece constant)
  CommandPeaks peaks;                ///< its peaks (certified for the exact inversion)
  bool limits_respected = false;     ///< peaks within the hub limits
  std::string time_optimality;       ///< how the move was made the fastest its construction allows
  double duration = 0;               ///< command length: last breakpoint − first (s)
  std::vector<double> rigid_scale;   ///< shaped: factors on (v, a[, j]) of the rigid profile used
  /// Closed loop (the command is a reference r): max |u| of the plant input
  /// u = W_ru r, sampled (InputBound::step); NaN when the command is the input itself.
  double input_peak = std::numeric_limits<double>::quiet_NaN();
  double input_peak_time = std::numeric_limits<double>::quiet_NaN();  ///< where that peak is (s)
};

/// The input bound of a closed-loop comparison: the plant input u = W_ru r of
/// a reference r must keep |u| ≤ bound.
struct InputBound {
  const ModalPlant* to_input = nullptr;  ///< W_ru (not owned; required)
  double bound = 0;                      ///< |u| ≤ bound (> 0)
  double step = 1e-3;                    ///< sampling step of |u|'s peak (s)
  double tail = 0;                       ///< sampled this long after the reference ends (s)
  /// The shortest rigid reference considered (s): when even that one keeps
  /// |u| ≤ bound (a step is the limit), it is the time-optimal one.
  double min_duration = 1e-2;
  /// The longest rigid reference considered (s): a bound that only a slower one
  /// keeps is refused (NotApplicable), so every peak evaluation samples at most
  /// (max_duration + shaper + tail) / step points. Default 60.
  double max_duration = 60;
};

/// The peak of |W_ru r| (response_peak with the bound's step and tail).
ResponsePeak input_peak(const InputBound& b, const lti::PiecewisePolynomial<double>& r);

/// The rigid rest-to-rest reference from 0 to r_f with the shape `shape`
/// (velocity, acceleration[, jerk] limits), convolved with `shaper` when it is
/// not null, time-scaled by the largest speed factor σ (limits σv, σ²a, σ³j)
/// whose command keeps max |u| ≤ bound, σ at most the one that makes the rigid
/// move last bound.min_duration: found by doubling/halving then bisection on
/// log σ to rel_tol (it takes the peak as increasing in σ). Throws
/// NotApplicable when even the slowest reference considered (the rigid move
/// lasting bound.max_duration) exceeds the bound.
Command input_bounded_command(const std::string& name, const shaping::ImpulseSequence<double>* shaper,
                              double r_f, const HubLimits& shape, const InputBound& bound,
                              double rel_tol = 1e-9);

/// What the pseudo-inversion found besides its command.
struct PseudoInfo {
  double design_bound = 0;     ///< the bound given to the solver after tightening (|u(t_k)| ≤ it)
  int rounds = 0;              ///< tightening rounds used
  double max_abs_u_samples = 0;  ///< max_k |u(t_k)| at the solver's samples
  double tracking_cost = 0;    ///< Σ Q1 e1(t_k)² t_s' of the final solve
  std::string solver_status;   ///< the inequality solver's status name
};

/// Jetto, Orsini & Romagnoli's constrained pseudo-inversion (CA, with u(t_k)
/// bounded at every sample: EffortBound::samples) of `loop` (r → (y, u)) for
/// the S-curve y_d on [a, b] from 0 to y1: the reference r_t, then r̃. The
/// solver's bound starts at bound.bound and is scaled by bound/peak for up to
/// `rounds` rounds until the sampled continuous-time peak of u is ≤ the bound.
Command pseudo_inversion_command(const lti::StateSpace<double>& loop, inversion::PseudoSettings<double> settings,
                                 double a, double b, double y1, const InputBound& bound, int rounds,
                                 PseudoInfo* info = nullptr);

/// Unshaped: the rigid time-optimal rest-to-rest profile from 0 to theta_f.
Command rigid_command(double theta_f, const HubLimits& lim);

/// Settings of shaped_command().
struct ShapedSettings {
  /// Raise the rigid profile's limits by factors σ ≥ 1 as long as the shaped
  /// command respects the real ones (a shaper with Aᵢ < 1 lowers the peaks);
  /// false: shape the rigid profile at the real limits. Default true.
  bool rescale_rigid_limits = true;
  int grid = 12;       ///< grid points per factor on [1, 1/min Aᵢ] (log spaced); default 12
  int refine = 40;     ///< pattern-search halvings after the grid; default 40
  /// The longest shaper taken (s): a longer one (a very slow mode) is refused
  /// (NotApplicable), since the measurement samples the command at its fastest
  /// mode's rate. Default 60.
  double max_duration = 60;
};

/// The rigid time-optimal profile convolved with `shaper`. Throws
/// NotApplicable for a shaper with an amplitude ≤ 0 (e.g. ZV of a mode with
/// ζ → 1, whose second impulse underflows to 0) or one longer than
/// settings.max_duration.
Command shaped_command(const std::string& name, const shaping::ImpulseSequence<double>& shaper,
                       double theta_f, const HubLimits& lim, const ShapedSettings& st = {});

/// Settings of exact_inversion_command().
struct ExactInversionSettings {
  int order = 2;           ///< transition order l; default 2 (Piazzi & Visioli section IV)
  double eps0 = 2e-4;      ///< truncation ε0 (preaction); default 2e-4
  double eps1 = 2e-4;      ///< truncation ε1 (settling); default 2e-4
  inversion::MinTimeSettings<double> search{};  ///< the τ* search
  double hermite_step = 1e-3;  ///< widest Hermite piece of the sampled command (s); default 1e-3
};

/// What the exact inversion found besides its command.
struct ExactInversionInfo {
  double tau_star = 0;         ///< τ* (s)
  double preaction_start = 0;  ///< t_s ≤ 0 of the truncation (s)
  double t_f = 0;              ///< settling time of the truncation (s)
  double theta_f = 0;          ///< final hub angle (rad)
  std::string active_constraint;
  double input_bound = 0;  ///< bound of |Hermite command − θ_a| (rad)
};

/// Piazzi & Visioli's minimum-time exact inversion of `design` for the tip
/// move y1, truncated (ε0, ε1), as cubic Hermite pieces (inversion/verify.hpp);
/// peaks from the certified extrema of θ_a. Throws NotApplicable (the comparison
/// records it as a note) when no τ up to the search cap meets the limits.
Command exact_inversion_command(const inversion::ZpkPlant<double>& design, double y1, const HubLimits& lim,
                                const ExactInversionSettings& st, ExactInversionInfo* info = nullptr);

}  // namespace flexinv::compare
