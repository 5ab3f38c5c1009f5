/// \file src/inversion/pseudo_mimo.cpp
/// The double instantiations declared `extern template` in
/// flexinv/inversion/pseudo_mimo.hpp, compiled once here so that consumers do
/// not compile them again (docs/build.md).

#include "flexinv/inversion/pseudo_mimo.hpp"

namespace flexinv::inversion {

template class MimoPseudoInverter<double>;
template MimoPseudoTrace<double> simulate<double>(const lti::StateSpace<double>&, const MimoPseudoSolution<double>&,
                                                  const Vector<double>&, const Vector<double>&);

}  // namespace flexinv::inversion
