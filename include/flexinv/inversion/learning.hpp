#pragma once
/// \file inversion/learning.hpp
/// Trial-to-trial learning from MEASURED records (De Luca, Panzieri & Ulivi,
/// section 3.3: "acquire from experiments … the input torque needed"): the
/// first half of their learning idea, the one that removes model error. The
/// model-based ILC of ilc.hpp learns on the model and converges to the
/// model's inverse; this learner learns on the arm and uses the model only as
/// the learning filter.
///
/// Command and record live on one periodic grid (Window, N samples) over the
/// trial window [t_begin, t_end): the command is the base (model-based)
/// command plus a learned part, u = (τ_ff, θ_r, θ̇_r) = base + M c, where c
/// (outputs × N) is a learned tip-path correction and M(ω) the model's exact
/// linear inverse of the arm at rest at θ̄ (B̄ = B(q̄), K, D, G, Φ):
///
///     [K − ω² B̄ + iω D, −G; Φ, 0] [q; Δτ] = [0; c],   Δθ_r = H q,
///
/// the frequency-domain stable inversion of the linearized arm (non-causal,
/// periodic; H the joint measure of the PD loop, so the loop's feedback is
/// zero on the linear model). The update is the standard Q-filtered ILC
///
///     c^{k+1} = Q (c^k + γ(ω) e^k),   e^k = y_d − y^k (measured, delay removed),   (L)
///
/// with Q(ω) = w(ω)/(1 + (ω/ω_c)^{2m}) real and non-negative: zero-phase (an
/// m-th order Butterworth run forward and backward, times a trust weight w,
/// applied exactly on the grid). With P_true the
/// closed loop from (Δτ, Δθ_r) to y under the PD loop of eq. (20), the error
/// contracts monotonically (ℓ2, per frequency) iff
///
///     sup_ω Q(ω) ‖I − γ P_true(ω) M(ω)‖₂ < 1.                             (C)
///
/// Rule for γ and ω_c (used when LearningSettings::gain / cutoff are 0):
/// the stated model uncertainty is a relative frequency error Δ
/// (frequency_uncertainty): every plant P_d with every flexible stiffness
/// × (1+d)² and every flexible damping × (1+d), d ∈ [−Δ, Δ] (sampled at
/// uncertainty_samples points).
/// ρ(ω, γ) = max_d ‖I − γ P_d M‖₂ at θ̄. γ(ω) = the γ of least ρ on the grid
/// 0.05, 0.10, …, max_gain (default 0.5); ρ(ω) = ρ(ω, γ(ω)). A trust weight
/// w(ω) = 1 where ρ ≤ band_contraction, 0 where ρ ≥ 1, linear between, notches
/// out single grid frequencies that do not contract; ω_c = the frequency
/// below the first run of two or more such frequencies, capped at
/// trust_factor (1 + Δ) × the model's highest flexible mode (unmodeled modes
/// above), then lowered by 10 % steps until sup Q ρ ≤ check_margin; Q =
/// w / (1 + (ω/ω_c)^{2m}). LearningCheck reports ρ, γ, w, Q, the sup and where.
/// The family is LTI at θ̄: the change of configuration along the path and a
/// payload change are not in it (max_gain < 1 leaves them a margin).
/// Noise and unmodeled modes above ω_c are not learned (Q ≈ 0 there).
///
/// Delay: a known sensor delay (delay_s) is removed by shifting the record
/// (linear interpolation at t + d, the last sample held); with
/// estimate_delay the delay is estimated per record by least squares between
/// the measured tip and y_d shifted by d (grid of step/8 up to max_delay_s,
/// parabolic refinement). A delay and a tip tracking lag look alike there:
/// the estimate and the learning settle together on a small bias.
///
/// Per trial (TrialSummary): max / rms of the measured tip error, max of its
/// in-band part Q e (the learner's stopping quantity, noise mostly filtered),
/// the estimated noise floor σ̂ (rms of the error's content above
/// noise_band × Nyquist, scaled to the whole band: white noise and
/// quantization), its in-band part σ̂ (Σ Q²/(N/2))^½, the delay used, the
/// torque change. Stops: converged (max |Q e| ≤ tolerance), noise_floor
/// (max |Q e| ≤ noise_factor × the in-band floor),
/// stalled (no 1 − stall_ratio improvement over stall_trials trials; a
/// stall within 3 × the noise threshold is reported as noise_floor: the noise
/// the update keeps learning holds the in-band error there),
/// diverging (the in-band error grows past divergence_growth × the best, or
/// twice in a row by 5 %, either by more than the noise threshold; or the
/// NEXT command's |τ_ff| would exceed (1 − torque_margin) × torque_limit: it
/// is not returned — the limit is on the feedforward, the PD feedback's share
/// is the margin), trial_cap. On any
/// stop command() is the last good command (the trial with the lowest in-band
/// error). The update is deterministic; LearnerState (plain matrices and
/// numbers) restores a learner exactly, so a file-based loop can reproduce the
/// in-process commands bit for bit.

#include "flexinv/inversion/fft.hpp"
#include "flexinv/model/interface.hpp"
#include "flexinv/sim/simulate.hpp"

#include <complex>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace flexinv::inversion {

/// One trial's command on the grid: outputs × N samples each.
struct TrialCommand {
  MatrixXd tau;        ///< Feedforward torque τ_ff (N·m), inputs × N.
  MatrixXd theta;      ///< Joint reference θ_r (rad), joints × N.
  MatrixXd theta_dot;  ///< Joint velocity reference θ̇_r (rad/s), joints × N.
};

/// One trial's record as a sensor gives it, on the grid times t_j (joints × N each).
struct TrialRecord {
  MatrixXd joint;  ///< Measured joint angles (rad), in the PD loop's joint measure.
  /// Measured tip angles y (rad); or, with tip_is_deflection, the tip
  /// deflection y − Φ_θ θ measured from the joint (rad), added to Φ_θ·joint.
  MatrixXd tip;
  bool tip_is_deflection = false;
  /// Optional: the torque applied in the trial (N·m, inputs × N, PD feedback
  /// included). With it and a torque_limit the learner stops when the trial
  /// passed the limit, and predicts the next trial's applied torque as this
  /// plus the change of τ_ff + F_P θ_r + F_D θ̇_r (the feedback's reaction
  /// left out), stopping before a command predicted past the limit.
  MatrixXd torque;
};

/// How the learning stopped (running: apply command() and call update() again).
enum class LearningStatus { running, converged, noise_floor, stalled, diverging, trial_cap };
/// "running", "converged", "noise_floor", "stalled", "diverging", "trial_cap".
std::string to_string(LearningStatus status);

/// Settings of the learner (defaults documented beside each).
struct LearningSettings {
  /// Δ: stated relative frequency uncertainty of the flexible modes, in [0, 0.9); default 0.2.
  double frequency_uncertainty = 0.2;
  /// Points sampling d ∈ [−Δ, Δ] for the rule and the check, odd in [1, 101]; default 9.
  int uncertainty_samples = 9;
  /// γ of (L), in (0, 2), the same at every frequency; 0 (default): the rule, γ(ω).
  double gain = 0.0;
  /// The rule's largest γ, in [0.05, 2); default 0.5: a margin for what the
  /// uncertainty family leaves out (the configuration changing along the path,
  /// payload, the nonlinear terms) and for the noise the update learns.
  double max_gain = 0.5;
  /// ω_c of Q (rad/s), >= 0; 0 (default): the rule.
  double cutoff = 0.0;
  /// m, the order of the Butterworth run forward and backward, in [1, 8]; default 2.
  int q_order = 2;
  /// Trust weight w(ω) = 1 where ρ(ω) <= band_contraction, falling linearly to 0 at ρ = 1; in (0, 1); default 0.9.
  double band_contraction = 0.9;
  /// The rule caps ω_c at trust_factor (1 + Δ) × the model's highest mode (> 0); default 2.
  double trust_factor = 2.0;
  /// The rule's check: sup Q ρ <= check_margin, in (0, 1); default 0.98.
  double check_margin = 0.98;
  /// Known sensor delay (s), >= 0, removed from every record; default 0.
  double delay_s = 0.0;
  /// Estimate the delay from each record instead (cross-correlation); default false.
  bool estimate_delay = false;
  /// Largest delay searched by estimate_delay (s), > 0; default 0.02.
  double max_delay_s = 0.02;
  /// Converged when max |Q e| <= tolerance (rad, > 0); default 3e-5 (0.0017°).
  double tolerance = 3e-5;
  /// noise_floor when max |Q e| <= noise_factor × the in-band noise floor (> 0); default 6:
  /// the max of 2048 correlated Gaussian samples is 3–4 rms, × √2 for the last
  /// record's noise that the update learned. Rises of the error within
  /// noise_factor × that floor do not count as diverging.
  double noise_factor = 6.0;
  /// σ̂ from the error content above noise_band × Nyquist, in (0, 1); default 0.5.
  double noise_band = 0.5;
  /// Trial cap (records, the model-based trial 1 included), >= 1; default 15.
  int max_trials = 15;
  /// stalled when the best max |Q e| improved by less than 1 − stall_ratio
  /// over the last stall_trials trials; stall_trials >= 2 (default 4), stall_ratio in (0, 1) (default 0.95).
  int stall_trials = 4;
  double stall_ratio = 0.95;
  /// diverging when max |Q e| > divergence_growth × the best so far (> 1); default 1.5.
  double divergence_growth = 1.5;
  /// Actuator limit |τ| per input (N·m, > 0); empty (default): none. A next
  /// command with |τ_ff| > (1 − torque_margin) × limit is never returned; with
  /// TrialRecord::torque also none whose predicted applied torque passes the limit.
  VectorXd torque_limit;
  /// Share of the limit kept for the PD feedback, in [0, 1); default 0.2.
  double torque_margin = 0.2;
  /// Relative regularization ρ of M where [K − ω²B̄ + iωD, −G; Φ, 0] is near
  /// singular (1/cond < 1e-12): (ZᴴZ + (ρ‖Z‖)² I)⁻¹ Zᴴ; >= 0; default 1e-6.
  double regularization = 1e-6;
  /// θ̄ for M; default: the joint angles at rest at y_d at the window end.
  std::optional<VectorXd> theta_bar;

  /// Throws InvalidArgument naming the field unless every setting is valid.
  void validate() const;
};

/// The frequency-domain monotone-convergence check (C) and the rule's outcome.
struct LearningCheck {
  double gain = 0.0;              ///< γ used at DC.
  VectorXd gains;                 ///< γ(ω_q) used per frequency.
  double cutoff = 0.0;            ///< ω_c used (rad/s).
  VectorXd frequencies;           ///< ω_q of the grid (rad/s), q = 0..N/2−1.
  VectorXd contraction;           ///< ρ(ω_q) = max_d ‖I − γ P_d M‖₂ within the stated uncertainty.
  VectorXd trust;                 ///< w(ω_q): 1 where ρ <= band_contraction, 0 where ρ >= 1, linear between.
  VectorXd q;                     ///< Q(ω_q) = w(ω_q) / (1 + (ω_q/ω_c)^{2m}).
  double highest_mode = 0.0;      ///< The model's highest flexible mode at θ̄, joints free (rad/s).
  double sup = 0.0;               ///< sup_q Q ρ: < 1 means monotone within the uncertainty.
  double sup_frequency = 0.0;     ///< where (rad/s).
  bool monotone = false;          ///< sup < 1.
  std::string message;            ///< One line: band, sup, where.
};

/// What one trial's record gave.
struct TrialSummary {
  int trial = 0;                  ///< 1-based; trial 1 ran the base command.
  VectorXd max_error;             ///< max_j |e_i(t_j)| per output, measured (rad).
  VectorXd rms_error;             ///< rms per output, measured (rad).
  double max_filtered_error = 0;  ///< max |Q e| over outputs (rad): the stopping quantity.
  double noise_floor = 0;         ///< σ̂ (rad), largest over outputs: the sensor's per-sample noise.
  double noise_floor_in_band = 0; ///< σ̂ (Σ_q Q² / (N/2))^½ (rad): the rms noise left in Q e.
  double delay_s = 0;             ///< Delay removed (s): the stated or the estimated one.
  double torque_change = 0;       ///< max |τ_ff^{k+1} − τ_ff^k| of the next command (N·m); 0 on a stop.
  double max_command_torque = 0;  ///< max |τ_ff| of the next command (N·m); 0 on a stop.
  double max_applied_torque = 0;  ///< max |τ| applied in this trial (N·m), from TrialRecord::torque; 0 without it.
};

/// The learner's whole state: restore() of it continues exactly.
struct LearnerState {
  MatrixXd correction;            ///< c of the command to apply next (outputs × N).
  MatrixXd best_correction;       ///< c of the last good command.
  double best_error = 0;          ///< Its max |Q e| (rad); +inf before the first record.
  int best_trial = 0;             ///< Its trial (1-based), 0 before the first record.
  MatrixXd last_error;            ///< The last record's tip error e (outputs × N; empty before it).
  int trials = 0;                 ///< Records processed.
  LearningStatus status = LearningStatus::running;
  std::string message;
  std::vector<TrialSummary> history;
};

/// The learner. Invariant: the model outlives it; the state's correction is
/// the command to apply next (the best one after a stop).
class Learner {
 public:
  /// `model` the design model (only the learning filter); `window` the grid;
  /// `y_d` the tip path samples (outputs × N); `base` the first trial's
  /// command (the model-based inversion); F_P, F_D, `measure` the PD loop of
  /// the trials (eq. (20)). Throws InvalidArgument / DimensionError on bad
  /// input, NotApplicable if the model's inverse does not exist.
  Learner(const model::FlexibleModel& model, const Window& window, MatrixXd y_d, TrialCommand base,
          const MatrixXd& F_P, const MatrixXd& F_D, sim::JointMeasure measure, const LearningSettings& settings = {});

  /// The command to apply in the next trial (the last good one after a stop).
  TrialCommand command() const;
  /// The learned part of command() alone (Δτ, Δθ_r, Δθ̇_r), for trigonometric interpolation.
  TrialCommand correction() const;
  /// Processes the record of the trial that ran command(); returns the status.
  /// Throws DimensionError on a record of the wrong size, InvalidArgument on
  /// non-finite samples, NotApplicable after a stop.
  LearningStatus update(const TrialRecord& record);

  const LearningCheck& check() const { return check_; }
  const LearnerState& state() const { return state_; }
  /// Continues from a state (as saved after any update). Throws DimensionError on sizes.
  void restore(LearnerState state);
  const Window& window() const { return window_; }
  const LearningSettings& settings() const { return settings_; }

 private:
  using CMatrixXd = Matrix<std::complex<double>>;
  TrialCommand command_of(const MatrixXd& c) const;
  MatrixXd shifted(const MatrixXd& x, double delay) const;
  double estimate_delay(const MatrixXd& tip) const;
  const model::FlexibleModel* model_;
  Window window_;
  MatrixXd y_d_;
  TrialCommand base_;
  LearningSettings settings_;
  MatrixXd fp_, fd_;
  int n_ = 0;
  CMatrixXd m_tau_, m_theta_;  ///< M rows for Δτ and Δθ_r, per frequency q: columns q·n … q·n + n − 1.
  VectorXd q_;                 ///< Q(ω_q).
  LearningCheck check_;
  LearnerState state_;
};

/// The in-process loop's result.
struct LearningResult {
  LearningStatus status = LearningStatus::running;
  std::string message;
  bool ok() const { return status == LearningStatus::converged || status == LearningStatus::noise_floor; }
  int trials = 0;                      ///< Trials run.
  std::vector<TrialSummary> history;   ///< Per trial.
  TrialCommand command;                ///< The last good command.
  int best_trial = 0;                  ///< Its trial.
  LearningCheck check;
  double wall_time_s = 0;              ///< The whole loop (trials included).
  double learning_time_s = 0;          ///< The learner's updates alone.
};

/// Runs one trial of `command` (trial number 1-based) on whatever the user has
/// (a real arm, a simulator) and returns its record.
using TrialRunner = std::function<TrialRecord(const Learner& learner, int trial)>;

/// Runs learner + runner until a stop.
LearningResult learn(Learner& learner, const TrialRunner& run);

}  // namespace flexinv::inversion
