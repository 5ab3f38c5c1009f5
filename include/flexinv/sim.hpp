#pragma once
/// \file sim.hpp
/// Umbrella of flexinv::sim (include/flexinv/sim/). One line per header.

