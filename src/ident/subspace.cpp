#include "flexinv/ident/subspace.hpp"

#include "flexinv/error.hpp"
#include "flexinv/lti/expm.hpp"
#include "flexinv/lti/zeros.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/QR>
#include <Eigen/SVD>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>

namespace flexinv::ident {

using flexinv::detail::message;
using Complex = std::complex<double>;

void estimate_b_d(const MatrixXd& A, const MatrixXd& C, const MatrixXd& u, const MatrixXd& y,
                  MatrixXd& B, MatrixXd& D) {
  const Eigen::Index n = A.rows(), m = u.rows(), p = y.rows(), N = u.cols();
  const Eigen::Index q = n * m + p * m;
  MatrixXd Phi = MatrixXd::Zero(N * p, q);
  for (Eigen::Index b = 0; b < m; ++b) {
    MatrixXd Z = MatrixXd::Zero(n, n), Zn(n, n);
    for (Eigen::Index k = 0; k < N; ++k) {
      Phi.block(k * p, b * n, p, n) = C * Z;  // columns of B(:, b)
      for (Eigen::Index c = 0; c < p; ++c) Phi(k * p + c, n * m + b * p + c) = u(b, k);
      Zn.noalias() = A * Z;
      Zn.diagonal().array() += u(b, k);
      Z.swap(Zn);
    }
  }
  const VectorXd yv = Eigen::Map<const VectorXd>(y.data(), N * p);
  // Column scaling before the QR (B and D entries may differ by orders of magnitude).
  VectorXd sc = Phi.colwise().norm().transpose();
  for (Eigen::Index j = 0; j < q; ++j) sc(j) = sc(j) > 0 ? sc(j) : 1.0;
  const VectorXd th = sc.cwiseInverse().asDiagonal() *
                      (Phi * sc.cwiseInverse().asDiagonal()).colPivHouseholderQr().solve(yv);
  B = Eigen::Map<const MatrixXd>(th.data(), n, m);
  D = Eigen::Map<const MatrixXd>(th.data() + n * m, p, m);
}

namespace {

struct Pole {
  Complex z;        // discrete eigenvalue (Im >= 0 member)
  Complex s;        // continuous pole
  Eigen::Index k;   // index in the eigen decomposition
  bool pair;
};

std::vector<Pole> discrete_poles(const Eigen::EigenSolver<MatrixXd>& es, double h) {
  std::vector<Pole> out;
  const auto ev = es.eigenvalues();
  for (Eigen::Index k = 0; k < ev.size(); ++k) {
    const Complex z = ev(k);
    const bool pair = std::abs(z.imag()) > 1e-10 * std::max(1.0, std::abs(z));
    if (pair && z.imag() < 0) continue;
    out.push_back({z, std::log(pair ? z : Complex(z.real(), 0.0)) / h, k, pair});
  }
  return out;
}

double wn(Complex s) { return std::abs(s); }
double zeta(Complex s) { return std::abs(s) > 0 ? -s.real() / std::abs(s) : 1.0; }

bool same_mode(Complex a, Complex b, const SubspaceSettings& st) {
  // Heavily damped poles (real ones at the extreme) are less well determined: the
  // frequency tolerance grows with the damping, (1 + 10 zeta) frequency_tol.
  const double w = wn(a);
  if (std::abs(wn(b) - w) > (1 + 10 * std::abs(zeta(a))) * st.frequency_tol * w) return false;
  const double za = zeta(a), zb = zeta(b);
  return std::abs(za - zb) <= st.damping_tol * std::abs(za) + 0.003;
}

}  // namespace

SubspaceResult subspace_identify(const Record& r, const SubspaceSettings& st) {
  const auto t0 = std::chrono::steady_clock::now();
  validate_record(r);
  flexinv::detail::require(st.order >= 0, "SubspaceSettings::order must be >= 0 (0 = automatic; got ",
                           st.order, ")");
  flexinv::detail::require(st.max_order >= 1 && st.max_order <= 200,
                           "SubspaceSettings::max_order must be in 1..200 (got ", st.max_order, ")");
  flexinv::detail::require(st.horizon >= 0, "SubspaceSettings::horizon must be >= 0 (0 = automatic; got ",
                           st.horizon, ")");
  flexinv::detail::require_positive("SubspaceSettings::noise_factor", st.noise_factor);
  flexinv::detail::require_positive("SubspaceSettings::frequency_tol", st.frequency_tol);
  flexinv::detail::require_positive("SubspaceSettings::damping_tol", st.damping_tol);
  flexinv::detail::require_positive("SubspaceSettings::zero_limit", st.zero_limit);
  flexinv::detail::require(st.stabilization_orders >= 0,
                           "SubspaceSettings::stabilization_orders must be >= 0 (got ",
                           st.stabilization_orders, ")");
  const Eigen::Index m = r.input_count(), p = r.output_count(), N = r.samples();
  const double h = r.step();
  const int top = std::max(st.order, st.max_order);
  const int i = st.horizon > 0 ? st.horizon : int((2 * top + p - 1) / p) + 2;
  require_order_supported(r, st.order > 0 ? st.order : 1, i);
  SubspaceResult res;
  res.horizon = i;

  // Scaled data (unit RMS per channel) for the projection.
  VectorXd su(m), sy(p);
  for (Eigen::Index c = 0; c < m; ++c) su(c) = std::max(r.inputs.row(c).norm() / std::sqrt(double(N)), 1e-300);
  for (Eigen::Index c = 0; c < p; ++c) sy(c) = std::max(r.outputs.row(c).norm() / std::sqrt(double(N)), 1e-300);
  const MatrixXd us = su.cwiseInverse().asDiagonal() * r.inputs;
  const MatrixXd ys = sy.cwiseInverse().asDiagonal() * r.outputs;
  const Eigen::Index j = N - 2 * i + 1;
  const Eigen::Index rows = 2 * i * (m + p);
  // W^T, columns ordered [U_f, U_p, Y_p, Y_f]; W = L Q with L = R^T.
  MatrixXd Wt(j, rows);
  for (int b = 0; b < i; ++b) {
    Wt.middleCols(b * m, m) = us.middleCols(i + b, j).transpose();
    Wt.middleCols(i * m + b * m, m) = us.middleCols(b, j).transpose();
    Wt.middleCols(2 * i * m + b * p, p) = ys.middleCols(b, j).transpose();
    Wt.middleCols(2 * i * m + i * p + b * p, p) = ys.middleCols(i + b, j).transpose();
  }
  Eigen::HouseholderQR<MatrixXd> qr(Wt);
  const MatrixXd R = qr.matrixQR().topRows(rows).triangularView<Eigen::Upper>();
  const MatrixXd L = R.transpose();
  const Eigen::Index r1 = i * m, r2 = i * (m + p), r3 = i * p;
  const MatrixXd L32 = L.block(r1 + r2, r1, r3, r2);
  Eigen::BDCSVD<MatrixXd> svd(L32, Eigen::ComputeThinU);
  res.singular_values = svd.singularValues();
  const VectorXd& sv = res.singular_values;
  const int nmax = int(std::min<Eigen::Index>(top, r3 - 1));

  // Order from the singular values: those above noise_factor × the noise floor.
  int n_sv = st.order;
  if (n_sv == 0) {
    std::vector<double> tail(sv.data() + nmax, sv.data() + sv.size());
    std::nth_element(tail.begin(), tail.begin() + tail.size() / 2, tail.end());
    const double floor = tail.empty() ? 0.0 : tail[tail.size() / 2];
    n_sv = 0;
    // (and above 1e-8 s_1: on noiseless data the floor is rounding, not noise)
    while (n_sv < nmax && sv(n_sv) > std::max(st.noise_factor * floor, 1e-8 * sv(0))) ++n_sv;
    n_sv = std::max(n_sv, 1);
  } else {
    flexinv::detail::require<DataError>(
        st.order <= r3 - 1, r.source, ": order ", st.order, " exceeds what horizon ", i, " with ", p,
        " output(s) can hold (", r3 - 1, "); raise the horizon");
  }
  res.order_from_singular_values = n_sv;

  const MatrixXd G = svd.matrixU() * sv.cwiseSqrt().asDiagonal();  // Γ_i, all columns
  auto poles_of_order = [&](int n, MatrixXd* Aout, MatrixXd* Cout) {
    const MatrixXd Gn = G.leftCols(n);
    const MatrixXd A = Gn.topRows((i - 1) * p).completeOrthogonalDecomposition().solve(
        Gn.bottomRows((i - 1) * p));
    if (Aout) *Aout = A;
    if (Cout) *Cout = sy.asDiagonal() * Gn.topRows(p);
    return A;
  };
  // Stabilization diagram over orders 1..max(nmax, n_sv + stabilization_orders).
  const int dmax = std::min<int>(int(r3 - 1), std::max(nmax, n_sv + st.stabilization_orders));
  std::vector<std::vector<Pole>> by_order(std::size_t(dmax + 1));
  for (int n = 1; n <= dmax; ++n) {
    Eigen::EigenSolver<MatrixXd> es(poles_of_order(n, nullptr, nullptr), false);
    by_order[std::size_t(n)] = discrete_poles(es, h);
  }
  auto is_stable = [&](int n, Complex s) {
    const int K = std::min(st.stabilization_orders, dmax - n);
    if (K <= 0) return true;
    int hits = 0;
    for (int q = n + 1; q <= n + K; ++q)
      for (const auto& o : by_order[std::size_t(q)])
        if (same_mode(s, o.s, st)) {
          ++hits;
          break;
        }
    return 4 * hits >= 3 * K;
  };
  for (int n = 1; n <= dmax; ++n)
    for (const auto& o : by_order[std::size_t(n)])
      res.diagram.push_back({n, o.s, wn(o.s), zeta(o.s), is_stable(n, o.s)});

  // The model of the chosen order, in real modal coordinates, rejected poles dropped.
  MatrixXd A, C;
  poles_of_order(n_sv, &A, &C);
  Eigen::EigenSolver<MatrixXd> es(A, true);
  const auto poles = discrete_poles(es, h);
  const double nyquist = std::numbers::pi / h;
  std::vector<Pole> kept;
  for (const auto& o : poles) {
    const std::string where = message("pole ", o.s, " (discrete ", o.z, ")");
    if (std::abs(o.z) >= 1)
      res.rejected.push_back(where + ": unstable (|z| >= 1)");
    else if (!o.pair && o.z.real() <= 0)
      res.rejected.push_back(where + ": negative real discrete pole, no continuous counterpart (Nyquist)");
    else if (o.pair && std::abs(o.s.imag()) > 0.95 * nyquist)
      res.rejected.push_back(where + ": at the Nyquist frequency");
    else if (st.order == 0 && st.stabilization_orders > 0 && !is_stable(n_sv, o.s))
      res.rejected.push_back(where + ": not stable across orders (noise mode)");
    else
      kept.push_back(o);
  }
  std::sort(kept.begin(), kept.end(), [](const Pole& a, const Pole& b) { return wn(a.s) < wn(b.s); });
  int nk = 0;
  for (const auto& o : kept) nk += o.pair ? 2 : 1;
  res.order = nk;
  if (nk == 0) {
    res.status = SubspaceStatus::no_model;
    res.message = message("all ", poles.size(), " poles of order ", n_sv, " were rejected");
    return res;
  }
  MatrixXd T(n_sv, nk), Ar = MatrixXd::Zero(nk, nk), Ac = MatrixXd::Zero(nk, nk);
  {
    const auto V = es.eigenvectors();
    Eigen::Index c = 0;
    for (const auto& o : kept) {
      if (o.pair) {
        T.col(c) = V.col(o.k).real();
        T.col(c + 1) = V.col(o.k).imag();
        Ar.block(c, c, 2, 2) << o.z.real(), o.z.imag(), -o.z.imag(), o.z.real();
        Ac.block(c, c, 2, 2) << o.s.real(), o.s.imag(), -o.s.imag(), o.s.real();
        c += 2;
      } else {
        T.col(c) = V.col(o.k).real();
        Ar(c, c) = o.z.real();
        Ac(c, c) = o.s.real();
        c += 1;
      }
    }
  }
  MatrixXd Cr = C * T;
  // Unit-size C columns per mode (a pair's two columns scaled alike keep its rotation block).
  {
    const MatrixXd Cj = Cr;
    Eigen::Index c = 0;
    for (const auto& o : kept) {
      const Eigen::Index w = o.pair ? 2 : 1;
      const double nrm = Cj.middleCols(c, w).norm();
      Cr.middleCols(c, w) = Cj.middleCols(c, w) / (nrm > 0 ? nrm : 1.0);
      c += w;
    }
  }
  MatrixXd Br, Dr;
  estimate_b_d(Ar, Cr, r.inputs, r.outputs, Br, Dr);
  // Exact inverse ZOH: Γ0 = ∫0^h e^{Ac s} ds Bc.
  MatrixXd M = MatrixXd::Zero(2 * nk, 2 * nk);
  M.topLeftCorner(nk, nk) = Ac * h;
  M.topRightCorner(nk, nk) = MatrixXd::Identity(nk, nk) * h;
  const MatrixXd Psi = lti::expm(M).topRightCorner(nk, nk);
  const MatrixXd Bc = Psi.partialPivLu().solve(Br);
  res.Ad = Ar;
  res.Bd = Br;
  res.Cd = Cr;
  res.Dd = Dr;
  res.continuous = lti::StateSpace<double>(Ac, Bc, Cr, Dr);

  // Zeros/poles/gains per channel; zeros beyond the limit dropped with the DC gain kept.
  ZpkModel& zm = res.model;
  zm.inputs = m;
  zm.outputs = p;
  zm.poles.resize(nk);
  {
    Eigen::Index c = 0;
    for (const auto& o : kept) {
      zm.poles(c++) = o.s;
      if (o.pair) zm.poles(c++) = std::conj(o.s);
    }
  }
  const double pmax = zm.poles.cwiseAbs().maxCoeff();
  const double zlim = std::min(st.zero_limit * pmax, nyquist);
  zm.gains.resize(p, m);
  for (Eigen::Index oi = 0; oi < p; ++oi)
    for (Eigen::Index ij = 0; ij < m; ++ij) {
      lti::StateSpace<double> ch(Ac, Bc.col(ij), Cr.row(oi), Dr.block(oi, ij, 1, 1));
      CVector<double> z = lti::invariant_zeros(ch);
      // gain = leading coefficient ratio: D if biproper, else first nonzero Markov parameter.
      double k = Dr(oi, ij);
      if (z.size() < nk) {
        MatrixXd AkB = Bc.col(ij);
        for (Eigen::Index q = 0; q < nk - z.size() - 1; ++q) AkB = Ac * AkB;
        k = (Cr.row(oi) * AkB)(0, 0);
      }
      std::vector<Complex> keep;
      for (Eigen::Index q = 0; q < z.size(); ++q) {
        if (std::abs(z(q)) > zlim) {
          if (z(q).imag() >= 0 || std::abs(z(q).imag()) <= 1e-10 * std::abs(z(q))) {
            // (s - z) ≈ -z at low frequency; a pair contributes |z|².
            if (std::abs(z(q).imag()) <= 1e-10 * std::abs(z(q))) k *= -z(q).real();
            else k *= std::norm(z(q));
          }
        } else {
          keep.push_back(z(q));
        }
      }
      CVector<double> zk(Eigen::Index(keep.size()));
      for (std::size_t q = 0; q < keep.size(); ++q) zk(Eigen::Index(q)) = keep[q];
      zm.zeros.push_back(zk);
      zm.gains(oi, ij) = k;
    }
  res.status = SubspaceStatus::ok;
  res.message = message("order ", nk, " (", n_sv, " from the singular values, ", res.rejected.size(),
                        " pole(s) rejected)");
  res.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

}  // namespace flexinv::ident
