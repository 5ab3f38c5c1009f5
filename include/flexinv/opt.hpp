#pragma once
/// \file opt.hpp
/// Umbrella of flexinv::opt (include/flexinv/opt/). One line per header.

