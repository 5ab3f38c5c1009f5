// Preconditions of the compiled entry points (src/): the deformation methods
// of De Luca, Panzieri & Ulivi, the simulation, the manipulator model. Same
// table form as entry_points.cpp: entry × bad input → type and message fragment.

#include "flexinv/error.hpp"
#include "flexinv/inversion/deformation.hpp"
#include "flexinv/inversion/fft.hpp"
#include "flexinv/inversion/ilc.hpp"
#include "flexinv/inversion/regulation.hpp"
#include "flexinv/model/manipulator.hpp"
#include "flexinv/sim/simulate.hpp"
#include "inversion/manipulator_models.hpp"

#include <catch2/catch.hpp>

#include <functional>
#include <limits>
#include <string>
#include <typeinfo>
#include <vector>

using namespace flexinv;
using namespace flexinv::inversion;

namespace {

const double kNaN = std::numeric_limits<double>::quiet_NaN();

/// An index the compiler cannot see through (see entry_points.cpp).
int opaque(int v) {
  volatile int x = v;
  return x;
}

struct Row {
  const char* entry;
  const char* input;
  std::function<void()> call;
  bool dimension;  ///< DimensionError expected (else any InvalidArgument)
  const char* fragment;
};

void check_rows(const std::vector<Row>& rows) {
  for (const Row& r : rows) {
    CAPTURE(r.entry, r.input, r.fragment);
    bool threw = false;
    try {
      r.call();
    } catch (const Error& e) {
      threw = true;
      CAPTURE(e.what());
      if (r.dimension) CHECK(dynamic_cast<const DimensionError*>(&e) != nullptr);
      else CHECK(dynamic_cast<const InvalidArgument*>(&e) != nullptr);
      CHECK_THAT(std::string(e.what()), Catch::Contains(r.fragment));
    } catch (const std::exception& e) {
      threw = true;
      FAIL_CHECK("not a flexinv::Error: " << typeid(e).name() << ": " << e.what());
    }
    if (!threw) FAIL_CHECK("no exception");
  }
}

}  // namespace

TEST_CASE("deformation methods, simulation and the manipulator model refuse bad input with a clear error") {
  const model::Manipulator arm(test::three_link_parameters());
  const DeformationDynamics dyn(arm);
  const VectorXd y1 = VectorXd::Constant(3, 0.3);
  const TipPath path = test::poly7_path(VectorXd::Zero(3), y1, 1.0);
  const TipPath wrong_size = test::poly7_path(VectorXd::Zero(2), VectorXd::Constant(2, 0.3), 1.0);
  const VectorXd times = VectorXd::LinSpaced(5, 0.0, 0.1);
  sim::InitialState x0;
  x0.q = VectorXd::Zero(arm.dofs());
  x0.qdot = VectorXd::Zero(arm.dofs());
  const sim::Signal zero_torque = [](double) { return VectorXd::Zero(3); };
  std::vector<Row> rows = {
      {"invert_fft", "samples = 2^30 (8 GB per channel)",
       [&] { FftSettings s; s.samples = 1 << 30; invert_fft(dyn, path, -0.5, 1.5, s); }, false, "FftSettings.samples"},
      {"invert_fft", "samples odd", [&] { FftSettings s; s.samples = 2047; invert_fft(dyn, path, -0.5, 1.5, s); },
       false, "FftSettings.samples"},
      {"invert_fft", "empty window", [&] { invert_fft(dyn, path, 1.0, 1.0); }, false, "window.t_end"},
      {"invert_fft", "NaN window end", [&] { invert_fft(dyn, path, -0.5, kNaN); }, false, "window.t_end"},
      {"invert_fft", "tolerance 0", [&] { FftSettings s; s.tolerance = 0; invert_fft(dyn, path, -0.5, 1.5, s); },
       false, "FftSettings.tolerance"},
      {"invert_fft", "divergence_factor 1",
       [&] { FftSettings s; s.divergence_factor = 1; invert_fft(dyn, path, -0.5, 1.5, s); }, false,
       "divergence_factor"},
      {"invert_fft", "tip path with the wrong number of outputs", [&] { invert_fft(dyn, wrong_size, -0.5, 1.5); },
       true, "tip path y"},
      {"invert_fft", "theta_bar of the wrong size",
       [&] { FftSettings s; s.theta_bar = VectorXd::Zero(2); invert_fft(dyn, path, -0.5, 1.5, s); }, true,
       "theta_bar"},
      {"invert_fft", "empty tip path", [&] { invert_fft(dyn, TipPath{}, -0.5, 1.5); }, false, "tip path"},
      {"invert_ilc", "samples = 2^30", [&] { IlcSettings s; s.samples = 1 << 30; invert_ilc(dyn, path, -0.5, 1.5, s); },
       false, "IlcSettings.samples"},
      {"invert_ilc", "negative gain", [&] { IlcSettings s; s.gain_p = -1; invert_ilc(dyn, path, -0.5, 1.5, s); }, false,
       "gain_p"},
      {"invert_ilc", "max_iterations 0",
       [&] { IlcSettings s; s.max_iterations = 0; invert_ilc(dyn, path, -0.5, 1.5, s); }, false, "max_iterations"},
      {"invert_regulation", "degree 1",
       [&] { RegulationSettings s; s.degree = 1; invert_regulation(dyn, path, 1.0, s); }, false, "RegulationSettings.degree"},
      {"invert_regulation", "T = 0", [&] { invert_regulation(dyn, path, 0.0); }, false, "T"},
      {"invert_regulation", "T NaN", [&] { invert_regulation(dyn, path, kNaN); }, false, "T"},
      {"sim::simulate", "x0.q of the wrong size",
       [&] { auto b = x0; b.q = VectorXd::Zero(2); sim::simulate(arm, zero_torque, b, times); }, true, "q"},
      {"sim::simulate", "unsorted times",
       [&] { VectorXd t = times; std::swap(t(1), t(2)); sim::simulate(arm, zero_torque, x0, t); }, false, "times"},
      {"sim::simulate", "rtol 0",
       [&] { sim::CvodeSettings s; s.rtol = 0; sim::simulate(arm, zero_torque, x0, times, s); }, false, "rtol"},
      {"sim::simulate", "empty torque signal", [&] { sim::simulate(arm, sim::Signal{}, x0, times); }, false, ""},
      {"model::Manipulator", "no links", [] { model::Manipulator(model::ManipulatorParameters{}); }, false, "links"},
      {"model::Manipulator", "a flexible link with 1000 modes (B(q) 3000 × 3000 per call)",
       [] { auto p = test::three_link_parameters(); p.links[1].modes = 1000; model::Manipulator m(p); }, false,
       "modes"},
      {"model::Manipulator::link", "index past the links", [&] { (void)arm.link(opaque(3)); }, false, "index"},
  };
  check_rows(rows);
}
