#pragma once
/// \file ident/zpk_model.hpp
/// The continuous-time model the identifiers return: poles common to every
/// channel (the plant's modes), and for each (output i, input j) channel its
/// own zeros and gain, G_ij(s) = k_ij Π(s − z_ij) / Π(s − p). Its real
/// parameter vector (conjugate pairs as (Re, Im>0), so conjugacy holds for
/// every value), its exact zero-order-hold simulation and its frequency
/// response.

#include "flexinv/common.hpp"
#include "flexinv/inversion/analytic.hpp"
#include "flexinv/lti/state_space.hpp"

#include <vector>

namespace flexinv::ident {

/// A MIMO continuous-time zeros/poles/gain model with common poles.
/// Invariant: poles and every channel's zeros closed under conjugation,
/// zeros(i, j).size() <= poles.size() (proper), gains finite.
struct ZpkModel {
  CVector<double> poles;               ///< common poles (n)
  std::vector<CVector<double>> zeros;  ///< channel zeros, index i * inputs + j
  MatrixXd gains;                      ///< outputs x inputs, leading-coefficient ratios k_ij
  Eigen::Index inputs = 1, outputs = 1;

  /// Zeros of channel (output i, input j).
  const CVector<double>& channel_zeros(Eigen::Index i, Eigen::Index j) const {
    return zeros[std::size_t(i * inputs + j)];
  }
  /// Channel (i, j) as the plant the inversions read (inversion::ZpkPlant).
  inversion::ZpkPlant<double> channel(Eigen::Index i = 0, Eigen::Index j = 0) const;
  /// G(iω) of channel (i, j) at each ω.
  CVector<double> frequency_response(const VectorXd& omega, Eigen::Index i = 0,
                                     Eigen::Index j = 0) const;
};

/// A real cascade realization of k Π(s − z) / Π(s − p) (first- and
/// second-order sections, poles of a section real pairs or a conjugate pair);
/// throws InvalidArgument for more zeros than poles or roots not closed under
/// conjugation.
lti::StateSpace<double> zpk_realization(const CVector<double>& zeros, const CVector<double>& poles,
                                        double gain);

/// Output (N) of the SISO k Π(s − z) / Π(s − p) to the zero-order-held input u
/// (N samples, step h) from rest, exact (lti::discretize of zpk_realization).
VectorXd simulate_channel_zoh(const CVector<double>& zeros, const CVector<double>& poles, double gain,
                              const VectorXd& u, double h);

/// Output (outputs x N) of the model to the zero-order-held inputs (inputs x
/// N) on the uniform step h from rest, exact (lti::discretize per channel).
MatrixXd simulate_zoh(const ZpkModel& model, const MatrixXd& inputs, double h);

/// The layout of the real parameter vector of a ZpkModel: per pole pair
/// (Re, Im), per real pole its value, then per channel its zero pairs
/// (Re, Im), real zeros, gain.
struct ZpkLayout {
  int pole_pairs = 0, real_poles = 0;
  std::vector<int> zero_pairs, real_zeros;  ///< per channel
  Eigen::Index inputs = 1, outputs = 1;

  /// The layout of `m` (pairs counted from the roots with Im > 0).
  static ZpkLayout of(const ZpkModel& m);
  /// Number of parameters.
  Eigen::Index size() const;
  /// Parameter vector of `m` (which must have this layout).
  VectorXd pack(const ZpkModel& m) const;
  /// The model of parameter vector θ.
  ZpkModel unpack(const VectorXd& theta) const;
  /// Index in θ of pole pair q's real part (its imaginary part follows).
  Eigen::Index pole_pair_index(int q) const { return 2 * q; }
  /// Index in θ of real pole q.
  Eigen::Index real_pole_index(int q) const { return 2 * pole_pairs + q; }
  /// Index in θ of the first parameter of channel c (its zero pairs, real zeros, gain).
  Eigen::Index channel_index(std::size_t c) const;
};

}  // namespace flexinv::ident
