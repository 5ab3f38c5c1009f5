#pragma once
/// \file error.hpp
/// The error channel of flexinv: a caller's mistake throws a type derived from
/// flexinv::Error; a numerical outcome (not converged, diverged, infeasible) is
/// a status in the solver's Result, never an exception.

#include <Eigen/Core>

#include <cmath>
#include <complex>
#include <sstream>
#include <stdexcept>
#include <string>

namespace flexinv {

/// Base of every exception flexinv throws.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// An argument has a wrong value: NaN, out of range, non-positive, ...
class InvalidArgument : public Error {
 public:
  using Error::Error;
};

/// Vector / matrix sizes that do not fit together.
class DimensionError : public InvalidArgument {
 public:
  using InvalidArgument::InvalidArgument;
};

/// The method does not apply to this input (e.g. a zero on the imaginary axis
/// for the analytic inversion); the message names the method that does.
class NotApplicable : public Error {
 public:
  using Error::Error;
};

/// Constraints inconsistent on their face (a lower bound above its upper bound):
/// a bad argument. Infeasibility that a search finds (no τ up to the search cap, a steady
/// state outside the bounds) is a status of the solver's Result, not this
/// exception (docs/conventions.md).
class Infeasible : public InvalidArgument {
 public:
  using InvalidArgument::InvalidArgument;
};

/// An external numerical library (CVODE, NLopt) failed; the message names its
/// flag and where it happened.
class SolverError : public Error {
 public:
  using Error::Error;
};

/// A scenario or data file that cannot be read or does not fit its schema.
class ScenarioError : public Error {
 public:
  using Error::Error;
};

namespace detail {

/// Builds a message from stream insertions: message("got ", x, ", expected ", y).
template <class... Args>
std::string message(const Args&... args) {
  std::ostringstream os;
  os.precision(15);  // enough to tell values apart, short enough that 0.3 prints as 0.3
  (os << ... << args);
  return os.str();
}

/// Throws E(message(args...)) unless cond holds.
template <class E = InvalidArgument, class... Args>
void require(bool cond, const Args&... args) {
  if (!cond) throw E(message(args...));
}

/// Throws InvalidArgument naming `name` unless `value` is finite.
template <class T>
void require_finite(const char* name, const T& value) {
  using std::isfinite;
  if (!isfinite(value)) throw InvalidArgument(message(name, " must be finite (got ", value, ")"));
}

/// Throws InvalidArgument naming `name` unless `value` > 0 and finite.
template <class T>
void require_positive(const char* name, const T& value) {
  using std::isfinite;
  if (!(isfinite(value) && value > T(0)))
    throw InvalidArgument(message(name, " must be > 0 (got ", value, ")"));
}

/// Throws InvalidArgument naming `name` unless every entry of an Eigen object
/// (or any range with begin/end) is finite.
template <class Derived>
void require_all_finite(const char* name, const Derived& m) {
  for (Eigen::Index i = 0; i < m.size(); ++i) {
    using std::isfinite;
    if (!isfinite(std::real(m.data()[i])) || !isfinite(std::imag(m.data()[i])))
      throw InvalidArgument(message(name, " must have finite entries (entry ", i, " is ",
                                    m.data()[i], ")"));
  }
}

/// Throws DimensionError unless got == expected.
inline void require_size(const char* name, long got, long expected, const char* hint = "") {
  if (got != expected)
    throw DimensionError(message(name, " has size ", got, ", expected ", expected,
                                 (hint[0] ? "; " : ""), hint));
}

}  // namespace detail
}  // namespace flexinv
