#pragma once
/// \file traj.hpp
/// Umbrella of flexinv::traj (include/flexinv/traj/). One line per header.

