#pragma once
/// \file compare/scenario.hpp
/// The comparison's scenario file (docs/comparison.md lists every key): one
/// design plant, one true plant, one rest-to-rest tip move, one set of hub
/// limits, the shapers, the inversion settings, the robustness grids and the
/// Monte Carlo distribution. Strict: an unknown key is an error (a typo must
/// not fall back to a default), and a bad value names the file, key and value.

#include "flexinv/compare/commands.hpp"
#include "flexinv/compare/modal_response.hpp"
#include "flexinv/inversion/analytic.hpp"
#include "flexinv/inversion/fft.hpp"
#include "flexinv/inversion/ilc.hpp"
#include "flexinv/inversion/pseudo.hpp"
#include "flexinv/inversion/regulation.hpp"
#include "flexinv/io/json.hpp"
#include "flexinv/lti/state_space.hpp"
#include "flexinv/model/lumped.hpp"
#include "flexinv/shaping/design.hpp"
#include "flexinv/sim/cvode.hpp"
#include "flexinv/sim/simulate.hpp"

#include <cstdint>
#include <string>
#include <vector>

namespace flexinv::compare {

/// A scalar parameter distribution of the sweep.
struct Distribution {
  enum class Type { Fixed, Uniform, Normal };
  Type type = Type::Fixed;
  double a = 1;  ///< Fixed: the value; Uniform: min; Normal: mean
  double b = 1;  ///< Uniform: max; Normal: standard deviation
  double lo = -1e300, hi = 1e300;  ///< Normal only: draws outside [lo, hi] are redrawn
  /// A draw from two independent uniforms u1, u2 ∈ (0, 1) (Box–Muller for Normal).
  double draw(double u1, double u2) const;
};

/// The Monte Carlo sweep: N seeded runs over perturbed true plants.
struct SweepSpec {
  long runs = 0;           ///< N (0: no sweep)
  std::uint64_t seed = 1;  ///< run k draws from splitmix64(seed, k): shards reproduce the single run
  Distribution frequency_scale;  ///< scales every pole and zero of the true plant: G(s/k)
  Distribution damping_scale;    ///< scales ζ of every complex pole pair (ω kept)
};

/// What perturbed() does with a pole pair whose scaled damping ratio reaches 1.
enum class Overdamped {
  error,  ///< throw InvalidArgument (default)
  split,  ///< ζ > 1: two real poles −ω(ζ ± √(ζ² − 1)) (same ω); ζ = 1 exactly still throws
};

/// The robustness grids (true plant scaled, every method re-measured).
struct RobustnessSpec {
  double frequency_min = 0.5, frequency_max = 1.5;  ///< frequency scale range; default 0.5…1.5
  int frequency_points = 101;                        ///< default 101
  double damping_min = 0.5, damping_max = 2.0;      ///< damping scale range; default ×0.5…×2
  int damping_points = 31;                           ///< log spaced; default 31
  double tolerance = 0.05;  ///< residual vibration counted as "insensitive"; default 5 %
  /// A pole pair the damping scale (robustness and sweep) takes to ζ ≥ 1: an
  /// error (default) or split into two real poles ("overdamped": "split").
  Overdamped overdamped = Overdamped::error;
};

/// A closed loop of Jetto, Orsini & Romagnoli (section II: state feedback and
/// an error integrator placed on the n + 1 poles) around an open-loop plant
/// u → y. With it the comparison's command is the reference r of the loop,
/// the design and true plants are W_ry, and the plant input u = W_ru r is
/// what the input bound limits.
struct ClosedLoopSpec {
  bool enabled = false;                  ///< true: the scenario has a "closed_loop" block
  inversion::ZpkPlant<double> open_loop;  ///< the plant u → y (Jetto, Orsini & Romagnoli (36))
  CVector<double> poles;                 ///< the placed closed-loop poles (n + 1)
  lti::StateSpace<double> loop;          ///< r → (y, u) on the balanced plant realization (lti::servo_design)
  inversion::ZpkPlant<double> to_input;  ///< W_ru: zeros the open-loop poles, poles the loop's eigenvalues
  double input_bound = 0;                ///< |u| ≤ input_bound (required, > 0)
  double peak_step = 1e-3;               ///< sampling step of the input's peak (s); default 1e-3
  /// How long after the command ends u is still sampled for its peak (s);
  /// 0 (default): 8 time constants of the slowest closed-loop pole.
  double peak_tail = 0;
  /// The shortest rigid reference the time scaling considers (s); default 0.01.
  double min_duration = 1e-2;
  /// The longest rigid reference the time scaling considers (s); default 60.
  double max_duration = 60;
};

/// Jetto, Orsini & Romagnoli's constrained (CA) B-spline pseudo-inversion of
/// the closed loop, tracking an S-curve transient of the tip under |u| ≤ bound.
struct PseudoSpec {
  bool enabled = false;                    ///< true: the scenario has a "pseudo_inversion" block
  inversion::PseudoSettings<double> settings;  ///< ℓ, d, t_t, t_s', q1, q2 (bounds from closed_loop.input_bound)
  double desired_a = 0, desired_b = 0.3;   ///< the desired S-curve y_d on [a, b] (s); default 0…0.3 (section V)
  /// Rounds that tighten the bound so the sampled continuous-time peak of u
  /// (closed_loop.peak_step) stays inside it; default 8.
  int tighten_rounds = 8;
};

/// Units of the signals, written into every CSV header and headline row.
struct SignalUnits {
  std::string command = "rad";  ///< the command (hub angle θ, or a loop's reference r); default rad
  std::string output = "m";     ///< the tip output y; default m
  std::string input = "rad";    ///< the plant input (the command itself without a closed loop); default rad
};

/// The nonlinear arm of a comparison (an "arm" block instead of "plant"):
/// De Luca, Panzieri & Ulivi's lumped two-link arm (FLEXARM preset or inline
/// coefficients) under their PD loop eq. (20), one joint/tip rest-to-rest
/// move, the limits of the joint reference and of the torque, and their three
/// stable-inversion methods with feedforward torque (compare/arm.hpp).
struct ArmSpec {
  bool enabled = false;                 ///< true: the scenario has an "arm" block
  model::LumpedArmParameters design;    ///< the arm the methods are designed on
  model::LumpedArmParameters true_arm;  ///< the arm they are measured on (design × true_arm scales)
  double true_frequency_scale = 1;      ///< true arm: flexible frequencies × this (stiffness × its square); default 1
  double true_damping_scale = 1;        ///< true arm: modal damping ratios × this; default 1
  VectorXd start, end;                  ///< tip (= joint at rest) angles before and after the move (rad)
  int transition_order = 3;             ///< the inversion methods' tip path p_l (3: 7th order, the paper's); default 3
  MatrixXd F_P, F_D;                    ///< eq. (20) gains (joints × joints, diagonal from the file)
  sim::JointMeasure measure = sim::JointMeasure::collocated;  ///< θ fed back; default collocated (motor angles)
  VectorXd velocity, acceleration, jerk;  ///< joint-reference limits per joint (jerk +inf: none)
  VectorXd torque;                      ///< |τ_i| ≤ torque_i on the true arm (limits_respected)
  std::vector<std::string> inversion_methods;  ///< subset of fft, ilc, regulation (in this order); default all
  double T = 2;                         ///< motion time of the inversion methods' tip path (s); upper end of the search
  bool minimum_time = true;             ///< search the smallest T whose reference and τ_d respect the limits; default true
  double T_tolerance = 1e-3;            ///< relative bracket width of that search; default 1e-3
  double delta = 0.5;                   ///< FFT/ILC window margin Δ: window [−Δ, T + Δ] (s); default 0.5
  inversion::FftSettings fft{};
  inversion::IlcSettings ilc{};
  inversion::RegulationSettings regulation{};
  sim::CvodeSettings cvode{};           ///< rtol, atol of the measuring simulations (defaults 1e-8, 1e-10 here)
  double output_step = 2e-3;            ///< sampling step of the measured tip (s); default 2e-3
  double tail = 3;                      ///< simulated this long after the command ends (s); default 3
  /// rtol of the robustness and sweep runs (atol scaled alike); default 1e-6: their residuals are
  /// ≥ 1e-4 of the move away from the nominal arm, the nominal runs keep cvode.rtol.
  double robustness_rtol = 1e-6;
};

/// A parsed comparison scenario.
struct CompareScenario {
  std::string path;         ///< the file read
  std::string name;         ///< its stem
  std::string description;  ///< free text
  inversion::ZpkPlant<double> design;      ///< the plant the methods are designed on (θ → y)
  inversion::ZpkPlant<double> true_plant;  ///< the plant they are measured on (default: design)
  double y1 = 0;            ///< tip move (m)
  HubLimits limits;         ///< hub limits (15)–(17) (+ jerk)
  double settle_band = 0.02;  ///< settle band relative to the move; default 0.02
  std::vector<shaping::ShaperType> shapers;  ///< default: all seven
  std::vector<shaping::Mode<double>> modes;  ///< design modes; default: the design plant's complex poles
  std::string modes_source;  ///< where the modes came from (written into summary.json)
  shaping::DesignSettings<double> shaping{};
  ShapedSettings shaped{};
  bool exact_inversion = true;   ///< run Piazzi & Visioli's method; default true
  ExactInversionSettings inversion{};
  RobustnessSpec robustness{};
  SweepSpec sweep{};
  MeasureSettings measure{};
  ClosedLoopSpec closed_loop{};  ///< enabled: the command is a reference into a closed loop
  PseudoSpec pseudo{};           ///< enabled: run the constrained pseudo-inversion (closed loop only)
  SignalUnits units{};           ///< units of command, output and input
  ArmSpec arm{};                 ///< enabled: a nonlinear arm instead of a plant (compare/arm.hpp)
  /// The hub target θ_f = y1 / G_design(0) (with a closed loop: the reference's final value).
  double theta_f() const { return y1 / design.dc_gain(); }
};

/// Reads and validates `path` (ScenarioError naming the file, key and value).
CompareScenario read_scenario(const std::string& path);

/// Validates an already parsed JSON object; `where` names it in messages.
CompareScenario parse_scenario(const io::Json& j, const std::string& where);

// Plants are read by the scenario layer (scenario/plant.hpp: read_plant, build_plant).

/// The servo loop of Jetto, Orsini & Romagnoli around cl.open_loop with the
/// placed cl.poles (lti::servo_design on the balanced companion realization):
/// fills cl.loop and cl.to_input (W_ru) and returns W_ry, both as zeros, the
/// loop's eigenvalues and a gain matched to the state space. Throws
/// InvalidArgument when the poles cannot be placed.
inversion::ZpkPlant<double> close_loop(ClosedLoopSpec& cl);

/// g with every zero and pole scaled by k_f (G(s/k_f)) and the damping ratio
/// of every complex pole pair scaled by k_d (natural frequency kept), DC gain
/// kept. Throws InvalidArgument for k ≤ 0 or (Overdamped::error) a scaled ζ ≥ 1.
inversion::ZpkPlant<double> perturbed(const inversion::ZpkPlant<double>& g, double k_f, double k_d,
                                      Overdamped overdamped = Overdamped::error);

}  // namespace flexinv::compare
