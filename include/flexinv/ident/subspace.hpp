#pragma once
/// \file ident/subspace.hpp
/// Subspace identification (PO-MOESP, Verhaegen 1994) of a discrete-time
/// state-space model from a zero-order-held record, its order chosen from the
/// singular values and a stabilization test across orders (or fixed), and the
/// continuous-time model by the exact inverse of the zero-order hold
/// (logarithm of the discrete eigenvalues in a real modal basis).

#include "flexinv/common.hpp"
#include "flexinv/ident/record.hpp"
#include "flexinv/ident/zpk_model.hpp"
#include "flexinv/lti/state_space.hpp"

#include <string>
#include <vector>

namespace flexinv::ident {

/// Settings of subspace_identify (defaults in brackets).
struct SubspaceSettings {
  int order = 0;       ///< [0 = automatic] model order n >= 1 when fixed by the user
  int max_order = 12;  ///< [12] largest order the automatic choice and the diagram consider, 1..200
  int horizon = 0;     ///< [0 = automatic: ceil(2 max(order, max_order) / outputs) + 2] block rows i
  double noise_factor = 3;  ///< [3] automatic order: singular values above noise_factor × the noise floor (median of those past max_order) and above 1e-8 s_1 count
  int stabilization_orders = 4;  ///< [4] a mode is kept if it reappears in ≥ 3/4 of the next this many orders, 0 = no test
  double frequency_tol = 0.01;   ///< [0.01] relative tolerance on ω_n for "the same mode" across orders, times (1 + 10 ζ)
  double damping_tol = 0.3;      ///< [0.3] relative tolerance on ζ (plus 0.003 absolute) for the same
  double zero_limit = 10;        ///< [10] channel zeros beyond zero_limit × max|pole| (or Nyquist) are dropped (gain kept at DC)
};

/// One pole of the stabilization diagram.
struct DiagramPoint {
  int order = 0;                 ///< model order it belongs to
  std::complex<double> pole;     ///< continuous-time pole (Im >= 0 members of pairs and real poles)
  double frequency_rad_s = 0;    ///< |pole|
  double damping_ratio = 0;      ///< −Re(pole)/|pole|
  bool stable = false;           ///< reappears across the following orders
};

/// Outcome of subspace_identify.
enum class SubspaceStatus {
  ok,           ///< a model with at least one pole
  no_model,     ///< every pole was rejected (unstable, at Nyquist or not stable across orders)
};

/// Result of subspace_identify.
struct SubspaceResult {
  SubspaceStatus status = SubspaceStatus::no_model;
  std::string message;
  int iterations = 0;             ///< 0: the method is direct
  double wall_time_s = 0;
  int horizon = 0;                ///< block rows used
  int order_from_singular_values = 0;  ///< the order the singular values gave (or the fixed order)
  int order = 0;                  ///< states of the returned model (after rejections)
  VectorXd singular_values;       ///< of the projected future outputs (scaled data)
  MatrixXd Ad, Bd, Cd, Dd;        ///< discrete model (real modal coordinates) on the record's step
  lti::StateSpace<double> continuous;  ///< inverse-ZOH continuous model (same coordinates)
  ZpkModel model;                 ///< the continuous model as zeros/poles/gains per channel
  std::vector<DiagramPoint> diagram;   ///< poles of every order 1..max_order
  std::vector<std::string> rejected;   ///< why each rejected pole of the chosen order was dropped
  bool ok() const { return status == SubspaceStatus::ok; }
};

/// Identifies the record (validated; order checked with require_order_supported).
SubspaceResult subspace_identify(const Record& r, const SubspaceSettings& s = {});

/// Least-squares B, D of x_{k+1} = A x_k + B u_k, y_k = C x_k + D u_k from
/// rest for given A, C (the outputs are linear in B, D).
void estimate_b_d(const MatrixXd& A, const MatrixXd& C, const MatrixXd& u, const MatrixXd& y,
                  MatrixXd& B, MatrixXd& D);

}  // namespace flexinv::ident
