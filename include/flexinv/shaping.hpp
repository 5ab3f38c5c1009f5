#pragma once
/// \file shaping.hpp
/// Umbrella of flexinv::shaping (include/flexinv/shaping/). One line per header.

#include "flexinv/shaping/impulses.hpp"
#include "flexinv/shaping/vibration.hpp"
#include "flexinv/shaping/closed_form.hpp"
#include "flexinv/shaping/ei.hpp"
#include "flexinv/shaping/design.hpp"
