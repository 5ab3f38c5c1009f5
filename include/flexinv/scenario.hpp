#pragma once
/// \file scenario.hpp
/// Umbrella of flexinv::scenario (include/flexinv/scenario/): the readers of
/// scenario files a library user needs (plants, arms, every described Settings
/// struct). The numerical core (lti, model, inversion, ...) includes none of it.

#include "flexinv/scenario/arm.hpp"
#include "flexinv/scenario/plant.hpp"
#include "flexinv/scenario/settings.hpp"
