#pragma once
/// \file inversion.hpp
/// Umbrella of flexinv::inversion (include/flexinv/inversion/). One line per header.

#include "flexinv/inversion/deformation.hpp"
#include "flexinv/inversion/fft.hpp"
#include "flexinv/inversion/nominal.hpp"
#include "flexinv/inversion/analytic.hpp"
#include "flexinv/inversion/extrema.hpp"
#include "flexinv/inversion/min_time.hpp"
#include "flexinv/inversion/verify.hpp"
#include "flexinv/inversion/pseudo.hpp"
#include "flexinv/inversion/robust_pseudo.hpp"
#include "flexinv/inversion/setpoint.hpp"
#include "flexinv/inversion/ilc.hpp"
#include "flexinv/inversion/regulation.hpp"
#include "flexinv/inversion/plant_conversion.hpp"
#include "flexinv/inversion/tip_path.hpp"
#include "flexinv/inversion/closed_loop.hpp"
#include "flexinv/inversion/learning.hpp"
