// NLopt fitting of the single-link physical parameters (see model/fit.hpp).

#include "flexinv/model/fit.hpp"

#include <nlopt.h>

#include <Eigen/SVD>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <limits>
#include <random>

namespace flexinv::model {
namespace {

enum class Kind { length, linear_density, flexural_rigidity, payload_mass, damping_ratio };

struct Slot {
  Kind kind;
  int index;  // mode for damping ratios
  FitBounds bounds;
  std::string name;
};

double& value_of(SingleLinkParameters& p, const Slot& s) {
  switch (s.kind) {
    case Kind::length: return p.length;
    case Kind::linear_density: return p.linear_density;
    case Kind::flexural_rigidity: return p.flexural_rigidity;
    case Kind::payload_mass: return p.payload_mass;
    default: return p.damping_ratios(s.index);
  }
}

void check_bounds(const std::string& name, const FitBounds& b, double start) {
  flexinv::detail::require(std::isfinite(b.lower) && b.lower > 0, "fit bounds of ", name,
                           ": lower must be finite and > 0 (got ", b.lower,
                           "); parameters are fitted in log scale, fix the parameter instead");
  flexinv::detail::require(std::isfinite(b.upper) && b.upper >= b.lower, "fit bounds of ", name,
                           ": upper must be finite and >= lower = ", b.lower, " (got ", b.upper,
                           ")");
  flexinv::detail::require(start >= b.lower && start <= b.upper, "fit start of ", name, " = ",
                           start, " lies outside its bounds [", b.lower, ", ", b.upper,
                           "]; move the start inside");
}

// Validates the problem, returns the base parameters (fixed values) and the free slots.
std::vector<Slot> prepare(const SingleLinkFitProblem& pr, SingleLinkParameters& base) {
  base = pr.start;
  base.validate();
  const int n = base.modes;
  flexinv::detail::require(base.damping.size() == 0,
                           "fit: start.damping (c_i) must be empty; the fit uses damping_ratios");
  if (base.damping_ratios.size() == 0) base.damping_ratios = VectorXd::Zero(n);
  std::vector<Slot> slots;
  auto add = [&](const std::optional<FitBounds>& b, Kind k, int idx, std::string name) {
    if (!b) return;
    Slot s{k, idx, *b, std::move(name)};
    check_bounds(s.name, s.bounds, value_of(base, s));
    if (s.bounds.upper > s.bounds.lower) slots.push_back(s);
    else value_of(base, s) = s.bounds.lower;
  };
  add(pr.length, Kind::length, 0, "length h");
  add(pr.linear_density, Kind::linear_density, 0, "linear density gamma");
  add(pr.flexural_rigidity, Kind::flexural_rigidity, 0, "flexural rigidity EI");
  add(pr.payload_mass, Kind::payload_mass, 0, "payload mass M_p");
  if (!pr.damping_ratios.empty()) {
    flexinv::detail::require_size("fit: damping_ratios bounds", static_cast<long>(pr.damping_ratios.size()),
                                  n, "give one bound per mode or none");
    for (int i = 0; i < n; ++i)
      add(pr.damping_ratios[static_cast<std::size_t>(i)], Kind::damping_ratio, i,
          "damping ratio zeta_" + std::to_string(i + 1));
  }
  flexinv::detail::require(!slots.empty(),
                           "fit: no free parameter (give bounds with upper > lower for at least one)");
  return slots;
}

SingleLinkParameters apply(const SingleLinkParameters& base, const std::vector<Slot>& slots,
                           const double* logx) {
  SingleLinkParameters p = base;
  for (std::size_t k = 0; k < slots.size(); ++k) value_of(p, slots[k]) = std::exp(logx[k]);
  return p;
}

// Greedy matching of data to distinct model values by relative distance;
// appends (Re, Im) of (model − datum)/|datum| per datum.
void match(const VectorXcd& model, const VectorXcd& data, std::vector<double>& out) {
  const Eigen::Index m = data.size(), k = model.size();
  std::vector<std::tuple<double, Eigen::Index, Eigen::Index>> pairs;
  pairs.reserve(static_cast<std::size_t>(m * k));
  for (Eigen::Index i = 0; i < m; ++i) {
    const double scale = std::max(std::abs(data(i)), 1e-300);
    for (Eigen::Index j = 0; j < k; ++j) pairs.emplace_back(std::abs(model(j) - data(i)) / scale, i, j);
  }
  std::sort(pairs.begin(), pairs.end());
  std::vector<char> used_d(static_cast<std::size_t>(m), 0), used_m(static_cast<std::size_t>(k), 0);
  std::vector<std::complex<double>> r(static_cast<std::size_t>(m));
  for (const auto& [dist, i, j] : pairs) {
    if (used_d[static_cast<std::size_t>(i)] || used_m[static_cast<std::size_t>(j)]) continue;
    used_d[static_cast<std::size_t>(i)] = used_m[static_cast<std::size_t>(j)] = 1;
    r[static_cast<std::size_t>(i)] = (model(j) - data(i)) / std::max(std::abs(data(i)), 1e-300);
  }
  for (const auto& z : r) {
    out.push_back(z.real());
    out.push_back(z.imag());
  }
}

struct Objective {
  std::function<VectorXd(const SingleLinkParameters&)> residuals;
  const SingleLinkParameters* base;
  const std::vector<Slot>* slots;
  int evaluations = 0;
};

double objective(unsigned n, const double* x, double* grad, void* data) {
  (void)n;
  (void)grad;  // derivative-free algorithms only
  auto* ob = static_cast<Objective*>(data);
  ++ob->evaluations;
  try {
    const VectorXd r = ob->residuals(apply(*ob->base, *ob->slots, x));
    const double f = r.squaredNorm();
    return std::isfinite(f) ? f : 1e6;
  } catch (const flexinv::Error&) {
    return 1e6;  // e.g. zeros undefined (d = 0) at this point: steer away
  }
}

FitResult run(const SingleLinkFitProblem& problem,
              std::function<VectorXd(const SingleLinkParameters&)> residuals,
              const FitSettings& st) {
  using clock = std::chrono::steady_clock;
  const auto t0 = clock::now();
  flexinv::detail::require(st.starts >= 1, "FitSettings.starts must be >= 1 (got ", st.starts, ")");
  flexinv::detail::require(st.max_evaluations >= 1, "FitSettings.max_evaluations must be >= 1 (got ",
                           st.max_evaluations, ")");
  flexinv::detail::require_positive("FitSettings.max_time", st.max_time);
  flexinv::detail::require_positive("FitSettings.xtol", st.xtol);
  flexinv::detail::require_positive("FitSettings.jacobian_step", st.jacobian_step);

  SingleLinkParameters base;
  const std::vector<Slot> slots = prepare(problem, base);
  const unsigned nf = static_cast<unsigned>(slots.size());
  std::vector<double> lb(nf), ub(nf), x0(nf), step(nf);
  for (unsigned k = 0; k < nf; ++k) {
    lb[k] = std::log(slots[k].bounds.lower);
    ub[k] = std::log(slots[k].bounds.upper);
    x0[k] = std::log(value_of(base, slots[k]));
    step[k] = std::min(0.5, 0.25 * (ub[k] - lb[k]));
  }
  Objective ob{residuals, &base, &slots, 0};

  FitResult res;
  std::vector<double> best = x0;
  double best_f = std::numeric_limits<double>::infinity();
  nlopt_result best_code = NLOPT_FAILURE;
  std::mt19937_64 rng(st.seed);
  for (int s = 0; s < st.starts; ++s) {
    std::vector<double> x = x0;
    if (s > 0)
      for (unsigned k = 0; k < nf; ++k) x[k] = std::uniform_real_distribution<double>(lb[k], ub[k])(rng);
    const double elapsed = std::chrono::duration<double>(clock::now() - t0).count();
    if (elapsed >= st.max_time) break;
    nlopt_opt opt = nlopt_create(nf >= 2 ? NLOPT_LN_BOBYQA : NLOPT_LN_SBPLX, nf);
    if (!opt) throw SolverError("fit: nlopt_create failed (out of memory?)");
    nlopt_set_lower_bounds(opt, lb.data());
    nlopt_set_upper_bounds(opt, ub.data());
    nlopt_set_min_objective(opt, objective, &ob);
    nlopt_set_xtol_abs1(opt, st.xtol);
    nlopt_set_maxeval(opt, st.max_evaluations);
    nlopt_set_maxtime(opt, st.max_time - elapsed);
    nlopt_set_initial_step(opt, step.data());
    double f = 0;
    const nlopt_result code = nlopt_optimize(opt, x.data(), &f);
    nlopt_destroy(opt);
    ++res.starts;
    if (code == NLOPT_INVALID_ARGS || code == NLOPT_OUT_OF_MEMORY) {
      if (best_code == NLOPT_FAILURE) best_code = code;
      continue;
    }
    if (f < best_f) {
      best_f = f;
      best = x;
      best_code = code;
    }
  }

  switch (best_code) {
    case NLOPT_SUCCESS: case NLOPT_STOPVAL_REACHED: case NLOPT_FTOL_REACHED: case NLOPT_XTOL_REACHED:
      res.status = FitStatus::converged; res.message = "converged (NLopt code " + std::to_string(best_code) + ")"; break;
    case NLOPT_ROUNDOFF_LIMITED:
      res.status = FitStatus::converged; res.message = "converged to roundoff (NLOPT_ROUNDOFF_LIMITED)"; break;
    case NLOPT_MAXEVAL_REACHED:
      res.status = FitStatus::max_evaluations; res.message = "NLOPT_MAXEVAL_REACHED"; break;
    case NLOPT_MAXTIME_REACHED:
      res.status = FitStatus::max_time; res.message = "NLOPT_MAXTIME_REACHED"; break;
    default:
      res.status = FitStatus::failed; res.message = "NLopt failed with code " + std::to_string(best_code); break;
  }

  res.parameters = apply(base, slots, best.data());
  res.evaluations = res.iterations = ob.evaluations;
  try {
    res.residuals = residuals(res.parameters);
  } catch (const flexinv::Error& e) {
    res.status = FitStatus::failed;
    res.message = std::string("model undefined at the best point: ") + e.what();
    res.wall_time_s = std::chrono::duration<double>(clock::now() - t0).count();
    return res;
  }
  res.residual_norm = res.residuals.norm();
  res.max_residual = res.residuals.size() ? res.residuals.cwiseAbs().maxCoeff() : 0.0;

  // Identifiability: Jacobian w.r.t. log-parameters by central differences.
  const Eigen::Index m = res.residuals.size();
  res.jacobian.resize(m, nf);
  for (unsigned k = 0; k < nf; ++k) {
    std::vector<double> xp = best, xm = best;
    xp[k] += st.jacobian_step;
    xm[k] -= st.jacobian_step;
    try {
      res.jacobian.col(k) =
          (residuals(apply(base, slots, xp.data())) - residuals(apply(base, slots, xm.data()))) /
          (2 * st.jacobian_step);
    } catch (const flexinv::Error&) {
      res.jacobian.col(k).setConstant(std::numeric_limits<double>::quiet_NaN());
    }
    res.names.push_back(slots[k].name);
  }
  if (res.jacobian.allFinite() && m > 0) {
    Eigen::JacobiSVD<MatrixXd> svd(res.jacobian, Eigen::ComputeFullV);
    res.singular_values = svd.singularValues();
    res.right_singular_vectors = svd.matrixV();
    const double smax = res.singular_values.size() ? res.singular_values(0) : 0.0;
    res.rank = 0;
    for (Eigen::Index i = 0; i < res.singular_values.size(); ++i)
      if (res.singular_values(i) > st.rank_tolerance * smax) ++res.rank;
    const Eigen::Index nnull = static_cast<Eigen::Index>(nf) - res.rank;
    res.null_components.resize(nf);
    for (unsigned k = 0; k < nf; ++k) {
      res.null_components(k) = nnull > 0 ? res.right_singular_vectors.row(k).tail(nnull).norm() : 0.0;
      if (res.null_components(k) > st.undetermined_threshold) res.undetermined.push_back(slots[k].name);
    }
  }
  try {
    const SingleLink link(res.parameters);
    res.model_poles = link.poles();
    res.model_zeros = link.zeros();
  } catch (const flexinv::Error&) {
  }
  res.wall_time_s = std::chrono::duration<double>(clock::now() - t0).count();
  return res;
}

void check_data(const PoleZeroData& d) {
  flexinv::detail::require_all_finite("fit data poles", d.poles);
  flexinv::detail::require_all_finite("fit data zeros", d.zeros);
  flexinv::detail::require(d.poles.size() + d.zeros.size() > 0, "fit data: no poles and no zeros given");
}

}  // namespace

const char* to_string(FitStatus s) {
  switch (s) {
    case FitStatus::converged: return "converged";
    case FitStatus::max_evaluations: return "max_evaluations";
    case FitStatus::max_time: return "max_time";
    default: return "failed";
  }
}

VectorXd pole_zero_residuals(const SingleLinkParameters& params, const PoleZeroData& data) {
  const SingleLink link(params);
  const int n2 = 2 * link.modes();
  flexinv::detail::require(data.poles.size() <= n2, "fit data: ", data.poles.size(),
                           " poles given but the model with ", link.modes(), " modes has ", n2,
                           "; give fewer poles or more modes");
  flexinv::detail::require(data.zeros.size() <= n2, "fit data: ", data.zeros.size(),
                           " zeros given but the model with ", link.modes(), " modes has ", n2,
                           "; give fewer zeros or more modes");
  std::vector<double> r;
  match(link.poles(), data.poles, r);
  if (data.zeros.size() > 0) match(link.zeros(), data.zeros, r);
  return Eigen::Map<VectorXd>(r.data(), static_cast<Eigen::Index>(r.size()));
}

VectorXd frequency_response_residuals(const SingleLinkParameters& params,
                                      const FrequencyResponseData& data) {
  const SingleLink link(params);
  VectorXd r(2 * data.omega.size());
  for (Eigen::Index k = 0; k < data.omega.size(); ++k) {
    const std::complex<double> g = link.frequency_response({0.0, data.omega(k)});
    const std::complex<double> e = (g - data.response(k)) / std::abs(data.response(k));
    r(2 * k) = e.real();
    r(2 * k + 1) = e.imag();
  }
  return r;
}

FitResult fit_poles_zeros(const SingleLinkFitProblem& problem, const PoleZeroData& data,
                          const FitSettings& settings) {
  check_data(data);
  // size check against the model once, with a clear message
  {
    SingleLinkParameters base;
    (void)prepare(problem, base);
    (void)pole_zero_residuals(base, data);
  }
  return run(problem, [&](const SingleLinkParameters& p) { return pole_zero_residuals(p, data); },
             settings);
}

FitResult fit_frequency_response(const SingleLinkFitProblem& problem,
                                 const FrequencyResponseData& data, const FitSettings& settings) {
  flexinv::detail::require_size("fit data response", data.response.size(), data.omega.size(),
                                "give one G(i omega) per omega");
  flexinv::detail::require(data.omega.size() > 0, "fit data: empty frequency response");
  flexinv::detail::require_all_finite("fit data omega", data.omega);
  flexinv::detail::require_all_finite("fit data response", data.response);
  for (Eigen::Index k = 0; k < data.omega.size(); ++k) {
    flexinv::detail::require(data.omega(k) > 0, "fit data omega must be > 0 (entry ", k, " is ",
                             data.omega(k), ")");
    flexinv::detail::require(std::abs(data.response(k)) > 0, "fit data response must be nonzero (entry ",
                             k, " is 0): relative residuals need |G| > 0");
  }
  return run(problem,
             [&](const SingleLinkParameters& p) { return frequency_response_residuals(p, data); },
             settings);
}

}  // namespace flexinv::model
