#pragma once
/// \file inversion.hpp
/// Umbrella of flexinv::inversion (include/flexinv/inversion/). One line per header.

#include "flexinv/inversion/pseudo.hpp"
#include "flexinv/inversion/setpoint.hpp"
