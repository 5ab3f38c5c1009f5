#pragma once
/// \file traj/rest_to_rest.hpp
/// Rigid time-optimal rest-to-rest profiles under velocity / acceleration
/// (trapezoidal, bang-coast-bang in acceleration) and optionally jerk limits
/// (the seven-segment jerk-limited profile): the base command that input
/// shapers filter. Time-optimal by Pontryagin's principle: at every instant
/// one limit is active (|j| = j_max, or |a| = a_max, or |v| = v_max).

#include "flexinv/common.hpp"
#include "flexinv/error.hpp"
#include "flexinv/lti/piecewise.hpp"

#include <cmath>
#include <limits>
#include <vector>

namespace flexinv::traj {

/// The limits of a rest-to-rest move (all > 0; jerk +inf: trapezoidal).
template <class Scalar = double>
struct RestToRestLimits {
  Scalar velocity = 1;      ///< v_max > 0
  Scalar acceleration = 1;  ///< a_max > 0
  Scalar jerk = std::numeric_limits<Scalar>::infinity();  ///< j_max > 0, +inf (default): no jerk limit
  /// Throws InvalidArgument naming the limit.
  void validate() const {
    detail::require_positive("rest_to_rest: velocity limit", velocity);
    detail::require_positive("rest_to_rest: acceleration limit", acceleration);
    detail::require(jerk > 0 && !std::isnan(jerk), "rest_to_rest: jerk limit must be > 0 or +inf (got ", jerk, ")");
  }
};

/// A rest-to-rest profile from 0 at t = 0 to `distance` at t = duration, at
/// rest (v = a = 0) at both ends. Invariant: |v| ≤ v_max, |a| ≤ a_max,
/// |j| ≤ j_max everywhere, and duration is the smallest such time.
template <class Scalar = double>
struct RestToRest {
  enum class Kind { Trapezoidal, JerkLimited };
  Kind kind = Kind::Trapezoidal;
  Scalar distance = 0;        ///< signed displacement
  Scalar duration = 0;        ///< minimal move time (s)
  Scalar peak_velocity = 0;   ///< |v| reached (≤ v_max; < v_max for a short move)
  Scalar peak_acceleration = 0;  ///< |a| reached
  std::vector<Scalar> switch_times;  ///< segment boundaries, 0 … duration
  lti::PiecewisePolynomial<Scalar> position;  ///< exact position; holds `distance` after `duration`

  /// d^order/dt^order of the position at t (order 0…3; right derivative at switches).
  Scalar operator()(Scalar t, int order = 0) const { return position.derivative_value(t, order)(0); }
};

/// The time-optimal rest-to-rest profile for `distance` under `lim`
/// (trapezoidal when lim.jerk is +inf, seven-segment jerk-limited otherwise).
template <class Scalar>
RestToRest<Scalar> rest_to_rest(Scalar distance, const RestToRestLimits<Scalar>& lim) {
  lim.validate();
  detail::require_finite("rest_to_rest: distance", distance);
  detail::require(distance != Scalar(0), "rest_to_rest: distance must be nonzero (got 0): nothing to move");
  const Scalar D = std::abs(distance), sgn = distance > 0 ? Scalar(1) : Scalar(-1);
  const Scalar v = lim.velocity, a = lim.acceleration, j = lim.jerk;
  RestToRest<Scalar> r;
  r.distance = distance;
  // segments of constant jerk: (length, jerk, acceleration jump at the start)
  struct Seg { Scalar T, jerk, a0; bool set_a; };  // set_a: the acceleration jumps to a0
  std::vector<Seg> segs;
  if (!std::isfinite(j)) {
    r.kind = RestToRest<Scalar>::Kind::Trapezoidal;
    const Scalar vp = D >= v * v / a ? v : std::sqrt(D * a);
    const Scalar Ta = vp / a, Tv = D / vp - Ta;
    segs = {{Ta, 0, a, true}, {Tv, 0, 0, true}, {Ta, 0, -a, true}};
    r.peak_velocity = vp;
    r.peak_acceleration = a;
  } else {
    r.kind = RestToRest<Scalar>::Kind::JerkLimited;
    Scalar ap = std::min(a, std::sqrt(v * j)), vp = v;
    if (D < v * (v / ap + ap / j)) {  // the velocity limit is not reached
      if (D >= 2 * a * a * a / (j * j)) {
        ap = a;
        vp = a / 2 * (-a / j + std::sqrt(a * a / (j * j) + 4 * D / a));
      } else {
        vp = std::cbrt(D * D * j / 4);  // vp^(3/2) = D √j / 2
        ap = std::sqrt(vp * j);
      }
    }
    const Scalar Tj = ap / j, Ta = std::max(Scalar(0), vp / ap - Tj);
    const Scalar T1 = 2 * Tj + Ta, Tv = std::max(Scalar(0), D / vp - T1);
    segs = {{Tj, j, 0, false}, {Ta, 0, 0, false}, {Tj, -j, 0, false}, {Tv, 0, 0, false},
            {Tj, -j, 0, false}, {Ta, 0, 0, false}, {Tj, j, 0, false}};
    r.peak_velocity = vp;
    r.peak_acceleration = ap;
  }
  // integrate exactly, dropping empty segments
  std::vector<Scalar> br;
  std::vector<Vector<Scalar>> co;
  Scalar t = 0, p = 0, vel = 0, acc = 0;
  r.switch_times.push_back(0);
  for (const Seg& s : segs) {
    if (!(s.T > 0) || t + s.T == t) continue;  // empty, or lost to rounding (e.g. a cruise of 1e-17 s)
    if (s.set_a) acc = s.a0;
    Vector<Scalar> c(4);
    c << sgn * p, sgn * vel, sgn * acc / 2, sgn * s.jerk / 6;
    br.push_back(t);
    co.push_back(c);
    p += vel * s.T + acc * s.T * s.T / 2 + s.jerk * s.T * s.T * s.T / 6;
    vel += acc * s.T + s.jerk * s.T * s.T / 2;
    acc += s.jerk * s.T;
    t += s.T;
    r.switch_times.push_back(t);
  }
  r.duration = t;
  br.push_back(t);
  co.push_back(Vector<Scalar>::Constant(1, distance));  // exactly at rest at the target
  r.position = lti::PiecewisePolynomial<Scalar>::from_pieces(br, co);
  return r;
}

}  // namespace flexinv::traj
