#pragma once
/// \file compare/arm.hpp
/// The comparison on a nonlinear flexible arm (De Luca, Panzieri & Ulivi,
/// section 4: FLEXARM): every method is a joint reference θ_d(t), θ̇_d(t) and
/// a feedforward torque τ_d(t) into their PD loop eq. (20), τ = τ_d +
/// F_P (θ_d − θ) + F_D (θ̇_d − θ̇), measured the same way by a CVODE run of the
/// TRUE arm (which may differ from the design arm):
///  - unshaped: the rigid time-optimal rest-to-rest joint profile under the
///    joint velocity / acceleration / jerk limits, τ_d = 0;
///  - each input shaper convolved with that profile (compare/commands.hpp,
///    shaped_command, per joint), τ_d = 0, designed on the arm's linearized
///    closed-loop modes at the start configuration (arm_design_modes);
///  - fft, ilc, regulation: δ_d by De Luca, Panzieri & Ulivi's methods 2, 3, 1
///    on the 7th-order tip path of duration T, θ_d from eq. (7), τ_d from
///    eq. (6); FFT and ILC start preloaded at −Δ (their computed initial state),
///    regulation from rest at 0; T the smallest that keeps θ_d and τ_d inside
///    the limits (minimum_time) or the scenario's.
/// Outside [move_start, command_end] every command is the rest command at its
/// end point (θ_d the target, θ̇_d = 0, τ_d the rest torque).

#include "flexinv/compare/run.hpp"
#include "flexinv/compare/scenario.hpp"
#include "flexinv/compare/sweep.hpp"
#include "flexinv/inversion/deformation.hpp"
#include "flexinv/io/json.hpp"
#include "flexinv/io/output.hpp"
#include "flexinv/lti/state_space.hpp"
#include "flexinv/model/lumped.hpp"
#include "flexinv/progress.hpp"
#include "flexinv/shaping/design.hpp"
#include "flexinv/sim/simulate.hpp"

#include <memory>
#include <string>
#include <vector>

namespace flexinv::compare {

/// `p` with every flexible frequency × k_f (modal mass 1, so the modal
/// stiffness ω² is × k_f²; the damping coefficient 2ζω follows ω) and every
/// damping ratio × k_d. Throws InvalidArgument for k ≤ 0.
model::LumpedArmParameters perturbed_arm(const model::LumpedArmParameters& p, double k_f, double k_d);

/// The linearization of `arm` at rest at the joint angles `theta` (δ = 0)
/// closed by the PD loop (reference θ_d → tip y): ẋ = (A − B F_P H_x −
/// B F_D H_v) x + B (F_P θ_d + F_D θ̇_d), with θ = H q for `measure`. Inputs:
/// θ_d (joints) then θ̇_d (joints); outputs: y.
lti::StateSpace<double> linearized_closed_loop(const model::LumpedArm& arm, const VectorXd& theta,
                                               const MatrixXd& F_P, const MatrixXd& F_D, sim::JointMeasure measure);

/// The shapers' design modes: every complex eigenvalue pair (Im > 0) of
/// linearized_closed_loop at `theta`, as (ω, ζ), ascending ω. Throws
/// NotApplicable when there is none.
std::vector<shaping::Mode<double>> arm_design_modes(const model::LumpedArm& arm, const VectorXd& theta,
                                                    const MatrixXd& F_P, const MatrixXd& F_D,
                                                    sim::JointMeasure measure);

/// One method's command into the PD loop. The signals own what they use.
struct ArmCommand {
  std::string name;               ///< method name of the output contract
  sim::PdLoop loop;               ///< τ_d, θ_d, θ̇_d (rest values outside [move_start, command_end]), gains
  sim::InitialState x0;           ///< the state at move_start (rest, or preloaded for fft / ilc)
  double move_start = 0;          ///< first non-zero command (s)
  double command_end = 0;         ///< the command is the rest command after this (s)
  VectorXd target;                ///< tip angles at rest after the move (rad)
  VectorXd peak_velocity, peak_acceleration, peak_jerk;  ///< max |θ̇_d|, |θ̈_d|, |θ⃛_d| per joint
  /// max_i |θ_d,i| jump at move_start and at command_end (rad): regulation's preload and
  /// discharge jumps (a causal δ̂ starts and ends off rest); ~0 for the others. Not in the peaks.
  double reference_jump = 0;
  bool kinematics_exact = true;   ///< false: sampled (every output_step) instead of the profile's own pieces
  bool reference_within_limits = false;  ///< peaks ≤ the joint-reference limits
  double duration = 0;            ///< command_end − move_start (s)
  double motion_time = 0;         ///< inversion: the T used (s); 0 otherwise
  std::string time_optimality;    ///< how the move was made the fastest its construction allows
  std::vector<double> breakpoints;  ///< where the command's derivatives jump (CVODE restarts there)
  std::string status;             ///< inversion: the method's stop reason; empty otherwise
  int iterations = 0;             ///< inversion: iterations of the final solve
  int search_solves = 0;          ///< inversion: solves spent on the T search
};

/// What a command does to an arm, measured the same way for every method.
struct ArmMeasurement {
  double move_start = 0, command_end = 0;
  double settle_time = 0;         ///< from move_start until every |y_i − target_i| ≤ band·|move_i| from then on (s); +inf: not in the run
  double residual_vibration = 0;  ///< max_i max_{t ≥ command_end} |y_i − target_i| / |move_i|
  bool settled = true;            ///< the band was entered for good before the run ended
  VectorXd peak_torque;           ///< max |τ_i| of the applied torque over the run (N m)
  bool torque_within_bound = false;  ///< peak_torque ≤ ArmSpec::torque
  long steps = 0;                 ///< CVODE steps
  double wall_time_s = 0;         ///< CVODE wall time
  sim::Trajectory trajectory;     ///< the samples (only when keep_trajectory)
};

/// Runs `cmd` on `arm` with CVODE from cmd.x0 over [move_start, command_end +
/// spec.tail] every spec.output_step (restarting at cmd.breakpoints) and
/// measures it (the settle instant is linearly interpolated between the
/// samples around the last band exit). `rtol` > 0 replaces spec.cvode.rtol
/// (and atol scaled alike): the robustness and sweep runs use spec.sweep_rtol.
ArmMeasurement measure_arm(const model::FlexibleModel& arm, const ArmCommand& cmd, const ArmSpec& spec,
                           double settle_band, bool keep_trajectory = false, double rtol = 0);

/// The arm models and the deformation dynamics a comparison's commands refer to.
struct ArmModels {
  std::unique_ptr<model::LumpedArm> design, true_arm;
  std::unique_ptr<inversion::DeformationDynamics> dynamics;  ///< of `design`
};

/// Builds the models of `spec` (InvalidArgument from the model for bad coefficients).
std::shared_ptr<const ArmModels> arm_models(const ArmSpec& spec);

/// The commands of every method of the scenario (unshaped, each designed
/// shaper, then spec.inversion_methods). Shaper results come from `shapers`.
/// An inversion method that diverges or finds no feasible T is left out with
/// a note.
std::vector<ArmCommand> arm_commands(const CompareScenario& sc, const std::shared_ptr<const ArmModels>& models,
                                     const std::vector<ShaperReport>& shapers, std::vector<std::string>& notes);

/// One arm method's command and what the measurements found.
struct ArmMethodReport {
  ArmCommand command;
  ArmMeasurement on_design, on_true;
  std::vector<double> frequency_residual;  ///< residual vibration at the robustness frequency scales (true arm)
  std::vector<double> damping_residual;    ///< at the damping scales
  shaping::Insensitivity<double> frequency_insensitivity;  ///< from the sampled curve (linear interpolation)
};

/// The whole arm comparison (without the sweep).
struct ArmComparison {
  CompareScenario scenario;
  std::shared_ptr<const ArmModels> models;
  std::vector<ShaperReport> shapers;
  std::vector<ArmMethodReport> methods;
  std::vector<double> frequency_scales, damping_scales;
  std::vector<std::string> notes;
  long simulations = 0;            ///< CVODE runs of the comparison (not the sweep)
  double wall_time_s = 0;          ///< the whole comparison (s)
  double commands_wall_time_s = 0;  ///< shapers, commands and the T searches (s)
};

/// Designs, builds and measures every method of an arm scenario (sc.arm.enabled).
ArmComparison run_arm_comparison(const CompareScenario& sc, const ProgressCallback& progress = {});

/// The insensitivity of a sampled curve r(k) (k ascending, 1 inside): the
/// widest [lo, hi] ∋ 1 with r ≤ tolerance, ends by linear interpolation
/// between the grid points around each crossing; width 0 when r(1) > tolerance.
shaping::Insensitivity<double> sampled_insensitivity(const std::vector<double>& k, const std::vector<double>& r,
                                                     double tolerance);

/// The Monte Carlo sweep of an arm scenario: run k measures every command on
/// the true arm perturbed by sweep_parameters(sc.sweep, k) (the same seeding
/// and sharding as run_sweep, so merge_sweeps joins the shards exactly).
SweepData run_arm_sweep(const ArmComparison& c, int shard = 0, int shards = 1, const ProgressCallback& progress = {});

/// summary.json of an arm comparison (the output contract; peaks per joint).
io::Json arm_summary_json(const ArmComparison& c, const SweepData* sweep, const std::string& app);

/// Writes DIR/summary.json, responses.csv, robustness_frequency.csv,
/// robustness_damping.csv and (with a sweep) sweep_runs.csv, all or none
/// (io::OutputFolder: an error leaves the previous files and no new one).
void write_arm_outputs(const ArmComparison& c, const SweepData* sweep, const std::string& app, const std::string& dir);
/// The same files under the temporary names of `out` (the caller commits): the
/// app opens the folder before computing, so an unwritable one fails first.
void write_arm_outputs(const ArmComparison& c, const SweepData* sweep, const std::string& app, io::OutputFolder& out);

}  // namespace flexinv::compare
