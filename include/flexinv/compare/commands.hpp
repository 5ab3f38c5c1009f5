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
#include "flexinv/inversion/min_time.hpp"
#include "flexinv/lti/piecewise.hpp"
#include "flexinv/shaping/impulses.hpp"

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
};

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
};

/// The rigid time-optimal profile convolved with `shaper`.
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
/// records it as a note) when no τ ≤ search.tau_cap meets the limits.
Command exact_inversion_command(const inversion::ZpkPlant<double>& design, double y1, const HubLimits& lim,
                                const ExactInversionSettings& st, ExactInversionInfo* info = nullptr);

}  // namespace flexinv::compare
