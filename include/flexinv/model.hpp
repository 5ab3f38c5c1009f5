#pragma once
/// \file model.hpp
/// Umbrella of flexinv::model (include/flexinv/model/). One line per header.

#include "flexinv/model/interface.hpp"
#include "flexinv/model/lumped.hpp"
#include "flexinv/model/flexarm.hpp"
#include "flexinv/model/beam.hpp"
#include "flexinv/model/linearize.hpp"
#include "flexinv/model/manipulator.hpp"
#include "flexinv/model/single_link.hpp"
#include "flexinv/model/fit.hpp"
