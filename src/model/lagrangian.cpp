/// \file src/model/lagrangian.cpp
/// The double members of LagrangianModel for the shipped models, compiled once
/// here: the headers declare them `extern template` so that no consumer
/// compiles the dual-number inertia partials again (docs/build.md).

#include "flexinv/model/lumped.hpp"
#include "flexinv/model/manipulator.hpp"

namespace flexinv::model::detail {

template class LagrangianModel<Manipulator>;
template class LagrangianModel<TwoLinkLumpedArm>;

}  // namespace flexinv::model::detail
