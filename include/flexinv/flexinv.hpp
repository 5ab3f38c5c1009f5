#pragma once
/// \file flexinv.hpp
/// Umbrella header: the whole public API of flexinv. Each folder has its own
/// umbrella (flexinv/lti.hpp, ...) for a narrower include.

#include "flexinv/common.hpp"
#include "flexinv/error.hpp"
#include "flexinv/version.hpp"
#include "flexinv/progress.hpp"

#include "flexinv/lti.hpp"
#include "flexinv/model.hpp"
#include "flexinv/traj.hpp"
#include "flexinv/opt.hpp"
#include "flexinv/inversion.hpp"
#include "flexinv/sim.hpp"
#include "flexinv/io.hpp"
#include "flexinv/scenario.hpp"
#include "flexinv/shaping.hpp"
