/// \file src/scenario/plant.cpp
/// The plant keys of a scenario file and their reader (io only: the fuzz
/// targets build it); build_plant is in plant_build.cpp.

#include "flexinv/scenario/plant.hpp"

#include <string>

namespace flexinv::scenario {

void add_plant_keys(io::Schema& s, const std::string& at) {
  using io::Key;
  using T = io::KeyType;
  s.add(Key(at + ".comment", T::text, "free text"));
  s.add(Key(at + ".zeros", T::complex_array, "zeros of G(s) (with \"poles\")").in(-1e6, 1e6).items(0, 40).with_unit("rad/s"));
  s.add(Key(at + ".poles", T::complex_array, "poles of G(s) (with \"zeros\")").in(-1e6, 1e6).items(1, 40).with_unit("rad/s"));
  s.add(Key(at + ".num", T::number_array, "numerator coefficients, descending powers (with \"den\")").in(-1e100, 1e100).items(1, 41));
  s.add(Key(at + ".den", T::number_array, "denominator coefficients, descending powers (with \"num\")").in(-1e100, 1e100).items(2, 41));
  s.add(Key(at + ".single_link", T::object, "physical single-link model (Piazzi & Visioli, section II) instead of zeros/poles"));
  s.add(Key(at + ".single_link.length", T::number, "link length h").req().above(0, 1e3).with_unit("m"));
  s.add(Key(at + ".single_link.linear_density", T::number, "linear density gamma").req().above(0, 1e6).with_unit("kg/m"));
  s.add(Key(at + ".single_link.flexural_rigidity", T::number, "flexural rigidity EI").req().above(0, 1e12).with_unit("N m^2"));
  s.add(Key(at + ".single_link.payload_mass", T::number, "tip payload M_p").in(0, 1e6).def(0.0).with_unit("kg"));
  s.add(Key(at + ".single_link.modes", T::integer, "assumed clamped-free modes n").in(1, 10).def(1));
  s.add(Key(at + ".single_link.damping_ratios", T::number_array, "zeta_i per mode").in(0, 10).items(0, 10));
  s.add(Key(at + ".single_link.damping", T::number_array, "c_i of eq. (4) per mode (precedence over damping_ratios)").in(0, 1e9).items(0, 10).with_unit("kg/(m s)"));
  s.add(Key(at + ".gain", T::number, "leading gain of the zeros/poles form (at most one of gain, dc_gain, theta_f)").in(-1e100, 1e100));
  s.add(Key(at + ".dc_gain", T::number, "G(0), nonzero").in(-1e100, 1e100));
  s.add(Key(at + ".theta_f", T::number, "final hub angle: G(0) = y1/theta_f, nonzero").in(-1e3, 1e3).with_unit("rad"));
}

PlantSpec read_plant(const io::Scenario& sc, const std::string& at) {
  PlantSpec p;
  p.where = sc.file() + ": " + at;
  auto has = [&](const char* k) { return sc.has(at + "." + k); };
  p.single_link = has("single_link");
  p.coefficients = has("num") || has("den");
  const bool zp = has("zeros") || has("poles");
  if (int(p.single_link) + int(p.coefficients) + int(zp) != 1)
    sc.fail(at, "give exactly one plant form: \"zeros\"+\"poles\", \"num\"+\"den\" or \"single_link\"");
  if (p.coefficients) {
    if (!has("num") || !has("den")) sc.fail(at, "\"num\" and \"den\" go together");
    p.num = sc.vector(at + ".num");
    p.den = sc.vector(at + ".den");
    if (p.den[0] == 0) sc.fail(at + ".den", "the leading coefficient must be nonzero");
    if (p.num.size() > p.den.size()) sc.fail(at + ".num", "improper plant: more numerator than denominator coefficients");
  } else if (zp) {
    if (!has("zeros") || !has("poles")) sc.fail(at, "\"zeros\" and \"poles\" go together");
    p.zeros = sc.complex_vector(at + ".zeros");
    p.poles = sc.complex_vector(at + ".poles");
    if (p.zeros.size() > p.poles.size()) sc.fail(at + ".zeros", "improper plant: more zeros than poles");
  } else {
    const std::string l = at + ".single_link";
    p.length = sc.number(l + ".length");
    p.linear_density = sc.number(l + ".linear_density");
    p.flexural_rigidity = sc.number(l + ".flexural_rigidity");
    p.payload_mass = sc.number(l + ".payload_mass");
    p.modes = sc.integer(l + ".modes");
    if (sc.has(l + ".damping_ratios")) p.damping_ratios = sc.vector(l + ".damping_ratios");
    if (sc.has(l + ".damping")) p.damping = sc.vector(l + ".damping");
    for (const char* k : {"damping_ratios", "damping"})
      if (sc.has(l + "." + k) && sc.vector(l + "." + k).size() != p.modes)
        sc.fail(l + "." + k, "one entry per mode (modes = " + std::to_string(p.modes) + ")");
  }
  const int given = int(has("gain")) + int(has("dc_gain")) + int(has("theta_f"));
  if (given > 1) sc.fail(at, "give at most one of 'gain', 'dc_gain', 'theta_f'");
  for (const char* k : {"gain", "dc_gain", "theta_f"})
    if (has(k) && sc.number(at + "." + k) == 0) sc.fail(at + "." + k, "must be nonzero");
  if (has("gain")) p.gain = sc.number(at + ".gain");
  if (has("dc_gain")) p.dc_gain = sc.number(at + ".dc_gain");
  if (has("theta_f")) p.theta_f = sc.number(at + ".theta_f");
  if (p.gain && p.coefficients) sc.fail(at + ".gain", "the num/den form carries its own gain; use dc_gain or theta_f");
  return p;
}

}  // namespace flexinv::scenario
