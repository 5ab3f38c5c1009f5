#pragma once
/// \file lti.hpp
/// Umbrella of flexinv::lti (include/flexinv/lti/). One line per header.

#include "flexinv/lti/state_space.hpp"
