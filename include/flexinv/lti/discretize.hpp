#pragma once
/// \file lti/discretize.hpp
/// Exact discretization of x' = A x + B u for a held input (zero-order or
/// first-order hold) by one augmented matrix exponential, and the responses to
/// sampled inputs on possibly nonuniform grids built on it.

#include "flexinv/common.hpp"
#include "flexinv/error.hpp"
#include "flexinv/lti/expm.hpp"
#include "flexinv/lti/forced_response.hpp"
#include "flexinv/lti/state_space.hpp"

#include <map>
#include <type_traits>

namespace flexinv::lti {

/// How the input behaves between samples.
enum class Hold {
  zoh,  ///< zero-order hold: u(t) = u_k on [t_k, t_k+1)
  foh,  ///< first-order hold (linear interpolation): u(t) = u_k + (t - t_k)(u_{k+1} - u_k)/h
};

/// One step of length h, exact for the hold:
///   x_{k+1} = Phi x_k + Gamma0 u_k + Gamma1 (u_{k+1} - u_k),
/// with Phi = e^{Ah}, Gamma0 = int_0^h e^{As} ds B and, for Hold::foh,
/// Gamma1 = (1/h) int_0^h e^{A(h-s)} B s ds (a zero n x m matrix for
/// Hold::zoh, so the formula holds for both holds).
template <class Scalar = double>
struct Discretization {
  Matrix<Scalar> Phi;     ///< e^{A h}, n x n
  Matrix<Scalar> Gamma0;  ///< n x m
  Matrix<Scalar> Gamma1;  ///< n x m (zero for Hold::zoh)
  Scalar h = 0;           ///< the step
  Hold hold = Hold::zoh;  ///< the hold it is exact for
};

/// Exact discretization of sys for step h > 0 from the exponential of
/// [[A, B, 0], [0, 0, I/h], [0, 0, 0]] h (top block row = [Phi, Gamma0, Gamma1]).
template <class Scalar>
Discretization<Scalar> discretize(const StateSpace<Scalar>& sys, std::type_identity_t<Scalar> h,
                                  Hold hold = Hold::zoh) {
  sys.validate();
  flexinv::detail::require_positive("discretize: h", h);
  const Eigen::Index n = sys.states(), m = sys.inputs();
  const Eigen::Index q = hold == Hold::foh ? 2 * m : m;
  Matrix<Scalar> M = Matrix<Scalar>::Zero(n + q, n + q);
  M.topLeftCorner(n, n) = sys.A;
  M.block(0, n, n, m) = sys.B;
  if (hold == Hold::foh) M.block(n, n + m, m, m) = Matrix<Scalar>::Identity(m, m) / h;
  const Matrix<Scalar> E = expm(Matrix<Scalar>(M * h));
  Discretization<Scalar> d;
  d.Phi = E.topLeftCorner(n, n);
  d.Gamma0 = E.block(0, n, n, m);
  d.Gamma1 = hold == Hold::foh ? Matrix<Scalar>(E.block(0, n + m, n, m))
                               : Matrix<Scalar>::Zero(n, m);
  d.h = h;
  d.hold = hold;
  return d;
}

namespace detail {

template <class Scalar>
ForcedResponse<Scalar> sampled_response(const StateSpace<Scalar>& sys,
                                        const Vector<Scalar>& times, const Matrix<Scalar>& U,
                                        const Vector<Scalar>& x0, Hold hold) {
  const char* name = hold == Hold::zoh ? "forced_response_zoh" : "forced_response_foh";
  sys.validate();
  flexinv::detail::require<DimensionError>(
      U.rows() == sys.inputs() && U.cols() == times.size(), name, ": U must be ", sys.inputs(),
      "x", times.size(), " (inputs x samples), got ", U.rows(), "x", U.cols());
  flexinv::detail::require_all_finite("forced_response: U", U);
  flexinv::detail::require<InvalidArgument>(times.size() >= 1, name,
                                            ": needs at least one sample time (got 0)");
  Vector<Scalar> x = check_response_args(sys, x0, times(0), times);
  ForcedResponse<Scalar> r{times, Matrix<Scalar>(sys.states(), times.size()),
                           Matrix<Scalar>(sys.outputs(), times.size())};
  std::map<Scalar, Discretization<Scalar>> cache;
  for (Eigen::Index i = 0; i < times.size(); ++i) {
    if (i > 0) {
      const Scalar h = times(i) - times(i - 1);
      if (h > Scalar(0)) {
        auto it = cache.find(h);
        if (it == cache.end()) {
          if (cache.size() >= 4096) cache.clear();
          it = cache.emplace(h, discretize(sys, h, hold)).first;
        }
        const auto& d = it->second;
        Vector<Scalar> xn = d.Phi * x + d.Gamma0 * U.col(i - 1);
        if (hold == Hold::foh) xn += d.Gamma1 * (U.col(i) - U.col(i - 1));
        x = std::move(xn);
      }
    }
    r.x.col(i) = x;
    r.y.col(i) = sys.C * x + sys.D * U.col(i);
  }
  return r;
}

}  // namespace detail

/// Response to samples U (m x N) held constant between the sorted sample times
/// (N, nonuniform allowed; times(0) is the initial time, x(times(0)) = x0,
/// empty x0 = zero state). Each interval is discretized exactly for its length.
template <class Scalar>
ForcedResponse<Scalar> forced_response_zoh(const StateSpace<Scalar>& sys,
                                           const std::type_identity_t<Vector<Scalar>>& times,
                                           const std::type_identity_t<Matrix<Scalar>>& U,
                                           const std::type_identity_t<Vector<Scalar>>& x0 = {}) {
  return detail::sampled_response(sys, times, U, x0, Hold::zoh);
}

/// Response to samples U (m x N) interpolated linearly between the sorted
/// sample times (first-order hold, the samples are the input's values at the
/// sample times); otherwise as forced_response_zoh.
template <class Scalar>
ForcedResponse<Scalar> forced_response_foh(const StateSpace<Scalar>& sys,
                                           const std::type_identity_t<Vector<Scalar>>& times,
                                           const std::type_identity_t<Matrix<Scalar>>& U,
                                           const std::type_identity_t<Vector<Scalar>>& x0 = {}) {
  return detail::sampled_response(sys, times, U, x0, Hold::foh);
}

}  // namespace flexinv::lti
