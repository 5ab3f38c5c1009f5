/// \file src/inversion/pseudo.cpp
/// The double instantiations declared `extern template` in
/// flexinv/lti/pole_placement.hpp, flexinv/inversion/pseudo.hpp, flexinv/inversion/setpoint.hpp:
/// compiled once here so that consumers do not compile them again (docs/build.md).

#include "flexinv/lti/pole_placement.hpp"
#include "flexinv/inversion/pseudo.hpp"
#include "flexinv/inversion/setpoint.hpp"

namespace flexinv::lti {

template Eigen::Matrix<double, 1, Eigen::Dynamic> place<double>(const Matrix<double>&, const Matrix<double>&,
                                                                        const CVector<double>&,
                                                                        const PlaceSettings<double>&);
template ServoDesign<double> servo_design<double>(const StateSpace<double>&, const CVector<double>&,
                                                          const PlaceSettings<double>&);

}  // namespace flexinv::lti

namespace flexinv::inversion {

template class PseudoInverter<double>;
template PseudoTrace<double> simulate<double>(const lti::StateSpace<double>&, const PseudoSolution<double>&,
                                                      const Vector<double>&, const Vector<double>&);


template std::vector<SetpointSegment<double>> switch_setpoints<double>(
    const PseudoInverter<double>&, Approach, const std::vector<double>&, const std::vector<double>&, double, double,
    const Vector<double>&);

}  // namespace flexinv::inversion
