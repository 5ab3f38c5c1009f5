// GCC 12+ reports a false -Wmaybe-uninitialized inside Eigen 3.4's
// triangular matrix-vector kernels (used by EigenSolver's Hessenberg step);
// silence it for Eigen's headers only.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/SVD>
#pragma GCC diagnostic pop

#include "flexinv/inversion/deformation.hpp"


#include <algorithm>
#include <cmath>
#include <iomanip>
#include <limits>
#include <sstream>
#include <vector>

namespace flexinv::inversion {

namespace {

// Finite roots of det(M z² + C z + K) = 0 from the companion pencil
// [0 I; −K −C] v = z [I 0; 0 M] v (QZ, so a singular M only drops infinite
// roots), ordered by |Re z| ascending, then by |z|.
std::vector<std::complex<double>> quadratic_zeros(const MatrixXd& m, const MatrixXd& c, const MatrixXd& k) {
  const Eigen::Index ne = m.rows();
  MatrixXd a = MatrixXd::Zero(2 * ne, 2 * ne), b = MatrixXd::Zero(2 * ne, 2 * ne);
  a.topRightCorner(ne, ne).setIdentity();
  a.bottomLeftCorner(ne, ne) = -k;
  a.bottomRightCorner(ne, ne) = -c;
  b.topLeftCorner(ne, ne).setIdentity();
  b.bottomRightCorner(ne, ne) = m;
  Eigen::GeneralizedEigenSolver<MatrixXd> ges(a, b, false);
  std::vector<std::complex<double>> z;
  if (ges.info() != Eigen::Success) return z;
  const double scale = std::max({1.0, a.cwiseAbs().maxCoeff(), b.cwiseAbs().maxCoeff()});
  for (Eigen::Index i = 0; i < 2 * ne; ++i) {
    const std::complex<double> alpha = ges.alphas()(i);
    const double beta = ges.betas()(i);
    if (std::abs(beta) <= 1e-13 * scale || std::abs(alpha) > 1e13 * std::abs(beta)) continue;  // infinite
    z.push_back(alpha / beta);
  }
  std::sort(z.begin(), z.end(), [](const auto& x, const auto& y) {
    const double dx = std::abs(x.real()), dy = std::abs(y.real());
    return dx != dy ? dx < dy : std::abs(x) < std::abs(y);
  });
  return z;
}

// The linear part of the grid residual in one pass over the samples (see
// DeformationDynamics::residuals): q, q̇, q̈ of every column and e = A K q + A D q̇.
struct LinearPass {
  const double* phi_delta;      // N × N_e, column-major
  const double* phi_theta_inv;  // N × N
  const double* a_stiffness;    // N_e × dofs
  const double* a_damping;      // N_e × dofs
  bool identity;                // Φ_θ = I: no product by Φ_θ⁻¹
  int n, ne;
};
struct GridRefs {
  const double *y, *y_dot, *y_ddot, *d, *d_dot, *d_ddot;
  double *q, *qd, *qdd, *e;
};
// N, NE > 0: compile-time sizes (identity Φ_θ only); 0: the run-time sizes.
template <int N, int NE>
void linear_pass(const LinearPass& p, const GridRefs& g, Eigen::Index cols) {
  const int n = N > 0 ? N : p.n, ne = NE > 0 ? NE : p.ne, nq = n + ne;
  const bool identity = N > 0 || p.identity;
  thread_local std::vector<double> tmp;
  tmp.resize(static_cast<std::size_t>(n));
  // θ-rows of one column: y − Φ_δ d (then Φ_θ⁻¹ of it unless Φ_θ = I), d below.
  const auto column = [&](const double* y, const double* d, double* out) {
    double* t = identity ? out : tmp.data();
    for (int i = 0; i < n; ++i) {
      double s = 0.0;
      for (int k = 0; k < ne; ++k) s += p.phi_delta[i + k * n] * d[k];
      t[i] = y[i] - s;
    }
    if (!identity)
      for (int i = 0; i < n; ++i) {
        double s = 0.0;
        for (int k = 0; k < n; ++k) s += p.phi_theta_inv[i + k * n] * t[k];
        out[i] = s;
      }
    for (int k = 0; k < ne; ++k) out[n + k] = d[k];
  };
  for (Eigen::Index j = 0; j < cols; ++j) {
    double* qj = g.q + j * nq;
    double* qdj = g.qd + j * nq;
    column(g.y + j * n, g.d + j * ne, qj);
    column(g.y_dot + j * n, g.d_dot + j * ne, qdj);
    column(g.y_ddot + j * n, g.d_ddot + j * ne, g.qdd + j * nq);
    double* ej = g.e + j * ne;
    for (int r = 0; r < ne; ++r) {
      double s = 0.0;
      for (int c = 0; c < nq; ++c) s += p.a_stiffness[r + c * ne] * qj[c];
      double sd = 0.0;
      for (int c = 0; c < nq; ++c) sd += p.a_damping[r + c * ne] * qdj[c];
      ej[r] = s + sd;
    }
  }
}

}  // namespace

const char* to_string(DeformationStatus status) {
  switch (status) {
    case DeformationStatus::converged: return "converged";
    case DeformationStatus::diverged: return "diverged";
    case DeformationStatus::max_iterations: return "max_iterations";
  }
  return "unknown";
}

DeformationDynamics::DeformationDynamics(const model::FlexibleModel& model) : model_(&model) {
  const int n = model.joints();
  const int ne = model.deformations();
  detail::require<DimensionError>(n > 0, "model.joints() must be > 0 (got ", n, ")");
  detail::require<DimensionError>(ne > 0, "model.deformations() must be > 0 (got ", ne,
                                  "); a rigid arm needs no stable inversion");
  detail::require_size("model.outputs()", model.outputs(), n,
                       "the deformation dynamics need one tip output per joint (eq. (3))");
  detail::require_size("model.inputs()", model.inputs(), n,
                       "the deformation dynamics need one torque per joint (eq. (2))");
  const MatrixXd phi = model.output_map();
  detail::require_size("output_map().rows()", phi.rows(), n);
  detail::require_size("output_map().cols()", phi.cols(), n + ne);
  const MatrixXd phi_theta = phi.leftCols(n);
  Eigen::FullPivLU<MatrixXd> lu_phi(phi_theta);
  detail::require<NotApplicable>(lu_phi.isInvertible(),
                                 "the joint block of the output map is singular (rank ", lu_phi.rank(),
                                 " of ", n, "): θ cannot be eliminated through y = Φ q (eq. (7))");
  phi_theta_inv_ = lu_phi.inverse();
  phi_theta_identity_ = phi_theta.isIdentity(0.0);
  phi_delta_ = phi.rightCols(ne);
  s_delta_.resize(n + ne, ne);
  s_delta_.topRows(n) = -phi_theta_inv_ * phi_delta_;
  s_delta_.bottomRows(ne).setIdentity();

  input_map_ = model.input_map();
  detail::require_size("input_map().rows()", input_map_.rows(), n + ne);
  detail::require_size("input_map().cols()", input_map_.cols(), n);
  detail::require_all_finite("input_map()", input_map_);
  // Left null space of G from its full SVD: G = U Σ Vᵀ, A = U(:, N:)ᵀ.
  Eigen::JacobiSVD<MatrixXd> svd(input_map_, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const VectorXd sv = svd.singularValues();
  const double tol = std::max<double>(n + ne, 1) * std::numeric_limits<double>::epsilon() *
                     (sv.size() > 0 ? sv(0) : 0.0);
  int rank = 0;
  for (Eigen::Index i = 0; i < sv.size(); ++i) rank += sv(i) > tol ? 1 : 0;
  detail::require<NotApplicable>(rank == n, "the input map G has rank ", rank, " of ", n,
                                 " (singular values ", sv.transpose(), "): some torque combination "
                                 "moves nothing; remove the redundant input or fix model.input_map()");
  const MatrixXd a_svd = svd.matrixU().rightCols(ne).transpose();
  Eigen::FullPivLU<MatrixXd> lu_g(input_map_.topRows(n));
  input_theta_invertible_ = lu_g.isInvertible() && lu_g.rcond() > 1e-12;
  if (input_theta_invertible_) {
    // Same row space, normalized so that its deformation block is I: A = [−G_δ G_θ⁻¹, I].
    annihilator_ = a_svd.rightCols(ne).fullPivLu().solve(a_svd);
    annihilator_.rightCols(ne).setIdentity();
    input_solve_ = lu_g.inverse();
  } else {
    annihilator_ = a_svd;
    // u = V Σ⁻¹ U₁ᵀ F: the least-squares (exact when e = 0) solution of G u = F.
    input_solve_ = svd.matrixV() * sv.head(n).cwiseInverse().asDiagonal() * svd.matrixU().leftCols(n).transpose();
  }

  stiffness_ = model.stiffness();
  damping_ = model.damping();
  detail::require_size("stiffness().rows()", stiffness_.rows(), n + ne);
  detail::require_size("damping().rows()", damping_.rows(), n + ne);
  a_stiffness_ = annihilator_ * stiffness_;
  a_damping_ = annihilator_ * damping_;
}

VectorXd DeformationDynamics::joint_angles(const VectorXd& y, const VectorXd& delta) const {
  return phi_theta_inv_ * (y - phi_delta_ * delta);
}

ConfigurationSample DeformationDynamics::configuration(const TipSample& y,
                                                       const DeformationSample& d) const {
  const int n = joints();
  const int ne = deformations();
  detail::require_size("y", y.y.size(), n);
  detail::require_size("y_dot", y.y_dot.size(), n);
  detail::require_size("y_ddot", y.y_ddot.size(), n);
  detail::require_size("delta", d.delta.size(), ne);
  detail::require_size("delta_dot", d.delta_dot.size(), ne);
  detail::require_size("delta_ddot", d.delta_ddot.size(), ne);
  ConfigurationSample c;
  c.q.resize(n + ne);
  c.qdot.resize(n + ne);
  c.qddot.resize(n + ne);
  c.q << joint_angles(y.y, d.delta), d.delta;
  c.qdot << joint_angles(y.y_dot, d.delta_dot), d.delta_dot;
  c.qddot << joint_angles(y.y_ddot, d.delta_ddot), d.delta_ddot;
  return c;
}

VectorXd DeformationDynamics::generalized_force(const ConfigurationSample& c) const {
  return model_->inertia(c.q) * c.qddot + model_->bias(c.q, c.qdot) + damping_ * c.qdot +
         stiffness_ * c.q;
}

VectorXd DeformationDynamics::residual(const TipSample& y, const DeformationSample& d) const {
  return annihilator_ * generalized_force(configuration(y, d));
}

MatrixXd DeformationDynamics::residuals(const TipGrid& tips, const MatrixXd& delta, const MatrixXd& delta_dot,
                                        const MatrixXd& delta_ddot) const {
  const int n = joints(), ne = deformations(), nq = n + ne;
  const Eigen::Index cols = delta.cols();
  detail::require_size("tips.y rows", tips.y.rows(), n);
  detail::require_size("tips.y cols", tips.y.cols(), cols);
  detail::require_size("tips.y_dot cols", tips.y_dot.cols(), cols);
  detail::require_size("tips.y_ddot cols", tips.y_ddot.cols(), cols);
  detail::require_size("tips.y_dot rows", tips.y_dot.rows(), n);
  detail::require_size("tips.y_ddot rows", tips.y_ddot.rows(), n);
  detail::require_size("delta rows", delta.rows(), ne);
  detail::require_size("delta_dot rows", delta_dot.rows(), ne);
  detail::require_size("delta_ddot rows", delta_ddot.rows(), ne);
  detail::require_size("delta_dot cols", delta_dot.cols(), cols);
  detail::require_size("delta_ddot cols", delta_ddot.cols(), cols);
  // One fused pass over the samples on plain doubles: q, q̇, q̈ of every
  // column (eq. (7)) and the linear part A K q + A D q̇ of e. The factors are
  // N × N_e and N_e × dofs against thousands of columns, far too thin for
  // GEMM; with Eigen's dynamic-size coefficient products this part took
  // about three times as long (perf of BM_ilc, session 6: 22 % → 7.7 %).
  MatrixXd q(nq, cols), qd(nq, cols), qdd(nq, cols);
  MatrixXd e(ne, cols);
  const LinearPass pass{phi_delta_.data(), phi_theta_inv_.data(), a_stiffness_.data(), a_damping_.data(),
                        phi_theta_identity_, n, ne};
  const GridRefs g{tips.y.data(), tips.y_dot.data(), tips.y_ddot.data(), delta.data(), delta_dot.data(),
                   delta_ddot.data(), q.data(), qd.data(), qdd.data(), e.data()};
  if (n == 2 && ne == 2 && phi_theta_identity_)  // FLEXARM and the two-link arms: fixed sizes, unrolled
    linear_pass<2, 2>(pass, g, cols);
  else
    linear_pass<0, 0>(pass, g, cols);
  if (unactuated_forces_) {
    unactuated_forces_(q, qd, qdd, annihilator_, e);
    return e;
  }
  VectorXd qj(nq), qdj(nq), f(nq);
  for (Eigen::Index j = 0; j < cols; ++j) {
    qj = q.col(j);
    qdj = qd.col(j);
    f.noalias() = model_->inertia(qj) * qdd.col(j);
    f += model_->bias(qj, qdj);
    e.col(j).noalias() += annihilator_ * f;
  }
  return e;
}

namespace {
template <int R, int C>
void thin_product(const double* a, const double* f, double* e, Eigen::Index rows_rt, Eigen::Index inner_rt,
                  Eigen::Index cols) {
  const Eigen::Index rows = R > 0 ? R : rows_rt, inner = C > 0 ? C : inner_rt;
  for (Eigen::Index j = 0; j < cols; ++j) {
    const double* fj = f + j * inner;
    double* ej = e + j * rows;
    for (Eigen::Index r = 0; r < rows; ++r) {
      double s = 0.0;
      for (Eigen::Index c = 0; c < inner; ++c) s += a[r + c * rows] * fj[c];
      ej[r] += s;
    }
  }
}
}  // namespace

}  // namespace flexinv::inversion

void flexinv::detail::add_thin_product(const MatrixXd& a, const MatrixXd& f, MatrixXd& e) {
  require_size("thin product: f rows", f.rows(), a.cols());
  require_size("thin product: e rows", e.rows(), a.rows());
  require_size("thin product: e cols", e.cols(), f.cols());
  if (a.rows() == 2 && a.cols() == 4)
    flexinv::inversion::thin_product<2, 4>(a.data(), f.data(), e.data(), 2, 4, f.cols());
  else
    flexinv::inversion::thin_product<0, 0>(a.data(), f.data(), e.data(), a.rows(), a.cols(), f.cols());
}

namespace flexinv::inversion {

double DeformationDynamics::max_tip_deflection(const MatrixXd& delta) const {
  detail::require_size("delta rows", delta.rows(), deformations());
  if (delta.cols() == 0) return 0.0;
  // max_j ‖Φ_δ δ_j‖∞ column by column (no product grid formed); NaN if any entry is.
  const Eigen::Index n = phi_delta_.rows(), ne = phi_delta_.cols();
  const double* p = phi_delta_.data();
  double worst = 0.0;
  bool nan = false;
  if (n == 2 && ne == 2) {  // the two-link arms: unrolled, one running maximum per row
    const double p00 = p[0], p10 = p[1], p01 = p[2], p11 = p[3];
    double w0 = 0.0, w1 = 0.0;
    for (Eigen::Index j = 0; j < delta.cols(); ++j) {
      const double* d = delta.data() + 2 * j;
      const double s0 = p00 * d[0] + p01 * d[1], s1 = p10 * d[0] + p11 * d[1];
      nan |= (s0 != s0) | (s1 != s1);
      w0 = std::max(w0, std::abs(s0));
      w1 = std::max(w1, std::abs(s1));
    }
    worst = std::max(w0, w1);
  } else {
    for (Eigen::Index j = 0; j < delta.cols(); ++j) {
      const double* d = delta.data() + j * ne;
      for (Eigen::Index i = 0; i < n; ++i) {
        double s = 0.0;
        for (Eigen::Index k = 0; k < ne; ++k) s += p[i + k * n] * d[k];
        nan |= std::isnan(s);
        worst = std::max(worst, std::abs(s));
      }
    }
  }
  if (nan) return std::numeric_limits<double>::quiet_NaN();
  return worst;
}

VectorXd DeformationDynamics::torque(const TipSample& y, const DeformationSample& d) const {
  const VectorXd f = generalized_force(configuration(y, d));
  return input_theta_invertible_ ? VectorXd(input_solve_ * f.head(joints())) : VectorXd(input_solve_ * f);
}

VectorXd DeformationDynamics::rest_deformation(const VectorXd& y) const {
  detail::require_size("y", y.size(), joints());
  const int n = joints();
  VectorXd q0(n + deformations());
  q0 << phi_theta_inv_ * y, VectorXd::Zero(deformations());
  const MatrixXd k_bar = annihilator_ * stiffness_ * s_delta_;
  Eigen::FullPivLU<MatrixXd> lu(k_bar);
  detail::require<NotApplicable>(lu.isInvertible(),
                                 "the deformation stiffness A K S_δ is singular: no unique rest "
                                 "deformation; check model.stiffness()");
  return lu.solve(-(annihilator_ * stiffness_ * q0));
}

VectorXd DeformationDynamics::tip_deflection(const VectorXd& delta) const {
  return phi_delta_ * delta;
}

LinearDeformation DeformationDynamics::linearize(const VectorXd& theta_bar) const {
  detail::require_size("theta_bar", theta_bar.size(), joints());
  detail::require_all_finite("theta_bar", theta_bar);
  VectorXd q(joints() + deformations());
  q << theta_bar, VectorXd::Zero(deformations());
  LinearDeformation lin;
  lin.mass = annihilator_ * model_->inertia(q) * s_delta_;
  lin.damping = annihilator_ * damping_ * s_delta_;
  lin.stiffness = annihilator_ * stiffness_ * s_delta_;
  lin.zeros = quadratic_zeros(lin.mass, lin.damping, lin.stiffness);
  for (const std::complex<double>& z : lin.zeros) lin.zero_magnitudes.push_back(std::abs(z));
  std::sort(lin.zero_magnitudes.begin(), lin.zero_magnitudes.end());
  if (!lin.zeros.empty()) {
    lin.slowest_zero = lin.zeros.front();
    lin.min_decay = std::abs(lin.slowest_zero.real());
  }
  return lin;
}

std::string describe_zero(std::complex<double> z) {
  std::ostringstream os;
  os << std::setprecision(4);
  if (z.real() == 0.0) z = {0.0, z.imag()};  // no "-0"
  if (std::abs(z.imag()) <= 1e-9 * std::max(1.0, std::abs(z))) {
    os << z.real() << " (real)";
  } else {
    os << z.real() << " ± " << std::abs(z.imag()) << "i (Re z/|z| = " << std::abs(z.real()) / std::abs(z) << ")";
  }
  return os.str();
}

}  // namespace flexinv::inversion
