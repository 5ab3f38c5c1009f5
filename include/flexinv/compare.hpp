#pragma once
/// \file compare.hpp
/// Umbrella of flexinv::compare (include/flexinv/compare/). One line per header.

#include "flexinv/compare/modal_response.hpp"
#include "flexinv/compare/commands.hpp"
#include "flexinv/compare/scenario.hpp"
#include "flexinv/compare/sweep.hpp"
#include "flexinv/compare/run.hpp"
