#pragma once
/// \file lti.hpp
/// Umbrella of flexinv::lti (include/flexinv/lti/). One line per header.

#include "flexinv/lti/state_space.hpp"
#include "flexinv/lti/expm.hpp"
#include "flexinv/lti/piecewise.hpp"
#include "flexinv/lti/exp_poly.hpp"
#include "flexinv/lti/forced_response.hpp"
#include "flexinv/lti/polynomial.hpp"
#include "flexinv/lti/transfer_function.hpp"
#include "flexinv/lti/partial_fractions.hpp"
#include "flexinv/lti/realization.hpp"
#include "flexinv/lti/pole_placement.hpp"
#include "flexinv/lti/discretize.hpp"
#include "flexinv/lti/zeros.hpp"
