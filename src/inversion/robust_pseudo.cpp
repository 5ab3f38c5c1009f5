/// \file src/inversion/robust_pseudo.cpp
/// The double instantiation declared `extern template` in
/// flexinv/inversion/robust_pseudo.hpp, compiled once here (docs/build.md).

#include "flexinv/inversion/robust_pseudo.hpp"

namespace flexinv::inversion {

template class RobustPseudoInverter<double>;

}  // namespace flexinv::inversion
