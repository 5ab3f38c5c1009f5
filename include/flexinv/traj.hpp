#pragma once
/// \file traj.hpp
/// Umbrella of flexinv::traj (include/flexinv/traj/). One line per header.

#include "flexinv/traj/transition.hpp"
#include "flexinv/traj/bspline.hpp"
#include "flexinv/traj/scurve.hpp"
#include "flexinv/traj/rest_to_rest.hpp"
