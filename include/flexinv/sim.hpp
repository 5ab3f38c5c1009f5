#pragma once
/// \file sim.hpp
/// Umbrella of flexinv::sim (include/flexinv/sim/). One line per header.

#include "flexinv/sim/cvode.hpp"
#include "flexinv/sim/simulate.hpp"
#include "flexinv/sim/linear.hpp"
