/// \file src/inversion/min_time.cpp
/// The double instantiations declared `extern template` in
/// flexinv/inversion/verify.hpp, flexinv/inversion/extrema.hpp, flexinv/inversion/min_time.hpp:
/// compiled once here so that consumers do not compile them again (docs/build.md).

#include "flexinv/inversion/verify.hpp"
#include "flexinv/inversion/extrema.hpp"
#include "flexinv/inversion/min_time.hpp"

namespace flexinv::inversion {

template lti::StateSpace<double> modal_realization<double>(const ZpkPlant<double>&);
template lti::PiecewisePolynomial<double> hermite_command<double>(const ExactInversion<double>&,
                                                                         const Truncation<double>&, double,
                                                                         double*, double, long);
template TipCheck<double> simulate_tip<double>(const ZpkPlant<double>&, const ExactInversion<double>&,
                                                       const Truncation<double>&, const Vector<double>&, double);


template Extrema<double> certified_extrema<double>(const ExactInversion<double>&, int,
                                                           const ExtremaSettings<double>&);
template BoundCheck check_bounds<double>(const ExactInversion<double>&, int, double, double,
                                                const ExtremaSettings<double>&, long*, double*);


template MinTimeResult<double> minimum_time<double>(const InverseExpansion<double>&, int, double,
                                                            const HubLimits<double>&, const MinTimeSettings<double>&);
template Truncation<double> truncate<double>(const ExactInversion<double>&, double, double, double);

}  // namespace flexinv::inversion
