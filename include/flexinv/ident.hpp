#pragma once
/// \file ident.hpp
/// flexinv::ident — linear identification from measured records and
/// frequency responses: subspace start, output-error refinement, intervals.

#include "flexinv/ident/frequency_fit.hpp"
#include "flexinv/ident/levenberg_marquardt.hpp"
#include "flexinv/ident/output_error.hpp"
#include "flexinv/ident/record.hpp"
#include "flexinv/ident/subspace.hpp"
#include "flexinv/ident/uncertainty.hpp"
#include "flexinv/ident/zpk_model.hpp"
