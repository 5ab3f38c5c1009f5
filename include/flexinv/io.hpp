#pragma once
/// \file io.hpp
/// Umbrella of flexinv::io (include/flexinv/io/). One line per header.

#include "flexinv/io/csv.hpp"
#include "flexinv/io/json.hpp"
#include "flexinv/io/output.hpp"
#include "flexinv/io/schema.hpp"
