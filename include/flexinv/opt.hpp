#pragma once
/// \file opt.hpp
/// Umbrella of flexinv::opt (include/flexinv/opt/). One line per header.

#include "flexinv/opt/box_lsq.hpp"
