// The field descriptors (settings.hpp) against everything derived from them:
// for every field of every described Settings struct, a value just inside each
// end of its range is accepted and a value just outside refused — by the
// library's validate_settings() (InvalidArgument naming "Struct.key") and by
// the schema validation of every app scenario that exposes the struct (a
// shipped scenario with that one key changed, ScenarioError naming the key in
// the scenario's words) — and every schema row has the descriptor's type,
// range, unit and the struct's own default. The scenario reader reads what the
// file says and names relations between fields in the file's words.
#include <catch2/catch.hpp>

#include "../../apps/manipulator_inversion_scenario.hpp"
#include "../../apps/optimal_inversion_scenario.hpp"
#include "flexinv/compare/schema.hpp"
#include "flexinv/inversion/extrema.hpp"
#include "flexinv/inversion/fft.hpp"
#include "flexinv/inversion/ilc.hpp"
#include "flexinv/inversion/min_time.hpp"
#include "flexinv/inversion/regulation.hpp"
#include "flexinv/scenario/settings.hpp"

#include <cmath>
#include <limits>
#include <optional>
#include <string>
#include <type_traits>
#include <vector>

using namespace flexinv;
using io::Json;

namespace {
const std::string kSource = FLEXINV_SOURCE_DIR;

/// Where a struct's keys live in an app's scenario: its schema, the dotted
/// prefix and a shipped scenario to change one key in.
struct Exposure {
  const io::Schema* schema;
  std::string at;
  std::string file;
};

constexpr double kMax = std::numeric_limits<double>::max();

/// The values just inside and just outside each finite end of `r`, for a field of type T.
template <class T>
void probes(const Range& r, std::vector<double>& inside, std::vector<double>& outside) {
  if constexpr (std::is_integral_v<T>) {
    if (r.lo != -kMax && r.lo > double(std::numeric_limits<int>::min())) {
      const double lo = r.lo_open ? std::floor(r.lo) + 1 : std::ceil(r.lo);
      inside.push_back(lo);
      outside.push_back(lo - 1);
    }
    if (r.hi != kMax) {
      const double hi = r.hi_open ? std::ceil(r.hi) - 1 : std::floor(r.hi);
      inside.push_back(hi);
      if (double(std::numeric_limits<T>::max()) > hi) outside.push_back(hi + 1);
    }
  } else {
    if (r.lo != -kMax) {
      inside.push_back(r.lo_open ? std::nextafter(r.lo, kMax) : r.lo);
      outside.push_back(r.lo_open ? r.lo : std::nextafter(r.lo, -kMax));
    }
    if (r.hi != kMax) {
      inside.push_back(r.hi_open ? std::nextafter(r.hi, -kMax) : r.hi);
      outside.push_back(r.hi_open ? r.hi : std::nextafter(r.hi, kMax));
    }
  }
}

/// True when the library refuses s, with a message naming `name`.
template <class S>
bool library_refuses(const S& s, const std::string& name) {
  try {
    validate_settings(s);
  } catch (const InvalidArgument& e) {
    CAPTURE(e.what());
    CHECK(std::string(e.what()).find(name) != std::string::npos);
    return true;
  }
  return false;
}

/// True when io::validate refuses `root`, with a message naming `path`.
bool schema_refuses(const Json& root, const io::Schema& schema, const std::string& path) {
  try {
    io::validate(root, schema, "probe.json");
  } catch (const ScenarioError& e) {
    CAPTURE(e.what());
    CHECK(std::string(e.what()).find("probe.json: " + path) != std::string::npos);
    return true;
  }
  return false;
}

/// Sets the dotted `path` of `root` (objects created on the way).
void set(Json& root, const std::string& path, const Json& v) {
  Json* j = &root;
  std::size_t start = 0;
  for (;;) {
    const std::size_t dot = path.find('.', start);
    const std::string seg = path.substr(start, dot == std::string::npos ? std::string::npos : dot - start);
    if (dot == std::string::npos) {
      (*j)[seg] = v;
      return;
    }
    j = &(*j)[seg];
    start = dot + 1;
  }
}

/// Walks every field of S: descriptor vs validate_settings vs each exposure's schema.
template <class S>
void check_struct(const std::vector<Exposure>& exposures, const S& defaults = S{}) {
  REQUIRE_NOTHROW(validate_settings(defaults));  // the documented defaults are valid
  for_each_field<S>([&](const auto& fd) {
    using T = typename std::decay_t<decltype(fd)>::Value;
    const std::string name = std::string(S::settings_name) + "." + fd.key;
    CAPTURE(name);
    // the schema rows: type, range, unit, default
    for (const Exposure& x : exposures) {
      const std::string path = x.at + "." + fd.key;
      CAPTURE(x.schema->app, path);
      const io::Key* k = x.schema->find(path);
      REQUIRE(k != nullptr);
      CHECK(k->doc == fd.doc);
      if constexpr (std::is_same_v<T, bool>) {
        CHECK(k->type == io::KeyType::boolean);
        CHECK(k->default_value.get<bool>() == defaults.*(fd.member));
      } else if constexpr (std::is_enum_v<T>) {
        CHECK(k->type == io::KeyType::string);
        REQUIRE(int(k->choices.size()) == fd.n_choices);
        CHECK(k->default_value.get<std::string>() == fd.choices[static_cast<int>(defaults.*(fd.member))]);
      } else {
        CHECK(k->type == (std::is_integral_v<T> ? io::KeyType::integer : io::KeyType::number));
        CHECK(k->min == fd.range.lo);
        CHECK(k->max == fd.range.hi);
        CHECK(k->min_open == fd.range.lo_open);
        CHECK(k->max_open == fd.range.hi_open);
        CHECK(k->unit == fd.unit);
        CHECK(k->default_value.get<double>() == double(defaults.*(fd.member)));
      }
    }
    if constexpr (!std::is_same_v<T, bool> && !std::is_enum_v<T>) {
      std::vector<double> inside, outside;
      probes<T>(fd.range, inside, outside);
      for (const double v : inside) {
        CAPTURE(v);
        S s = defaults;
        s.*(fd.member) = T(v);
        // relations may refuse an end value (tau_initial = 1e9 > tau_cap): never as a range
        try {
          validate_settings(s);
        } catch (const InvalidArgument& e) {
          CAPTURE(e.what());
          CHECK(std::string(e.what()).find(fd.range.text()) == std::string::npos);
        }
        for (const Exposure& x : exposures) {
          Json root = io::read_json(x.file);
          set(root, x.at + "." + fd.key, std::is_integral_v<T> ? Json(static_cast<long long>(v)) : Json(v));
          CAPTURE(x.schema->app);
          CHECK_FALSE(schema_refuses(root, *x.schema, x.at + "." + fd.key));
        }
      }
      for (const double v : outside) {
        CAPTURE(v);
        S s = defaults;
        s.*(fd.member) = T(v);
        CHECK(library_refuses(s, name));
        for (const Exposure& x : exposures) {
          Json root = io::read_json(x.file);
          set(root, x.at + "." + fd.key, std::is_integral_v<T> ? Json(static_cast<long long>(v)) : Json(v));
          CAPTURE(x.schema->app);
          CHECK(schema_refuses(root, *x.schema, x.at + "." + fd.key));
        }
      }
    }
  });
}

}  // namespace

TEST_CASE("every field of MinTimeSettings: descriptor, library, app 01 and compare agree") {
  check_struct<inversion::MinTimeSettings<double>>(
      {{&apps::optimal_inversion::schema(), "search", kSource + "/scenarios/piazzi-visioli.json"},
       {&compare::scenario_schema(), "exact_inversion.search", kSource + "/scenarios/compare-piazzi-visioli.json"}});
}

TEST_CASE("every field of the De Luca, Panzieri & Ulivi methods' settings: descriptor, library, app 03 and compare agree") {
  const std::string app03 = kSource + "/scenarios/deluca-panzieri-ulivi.json";
  const std::string cmp = kSource + "/scenarios/compare-flexarm.json";
  const io::Schema& m = apps::manipulator_inversion::schema();
  const io::Schema& c = compare::scenario_schema();
  check_struct<inversion::FftSettings>({{&m, "methods.fft", app03}, {&c, "arm.inversion.fft", cmp}});
  check_struct<inversion::IlcSettings>({{&m, "methods.ilc", app03}, {&c, "arm.inversion.ilc", cmp}});
  check_struct<inversion::RegulationSettings>({{&m, "methods.regulation", app03}, {&c, "arm.inversion.regulation", cmp}});
}

TEST_CASE("every field of ExtremaSettings: descriptor and library agree") {
  check_struct<inversion::ExtremaSettings<double>>({});
}

TEST_CASE("the library's validate() is the descriptors' (odd samples, a relation)") {
  inversion::IlcSettings s;
  s.samples = 2049;  // inside [16, 2^22], odd
  CHECK_THROWS_WITH(s.validate(), Catch::Contains("IlcSettings.samples = 2049") && Catch::Contains("even"));
  inversion::FftSettings f;
  f.samples = 17;
  CHECK_THROWS_AS(f.validate(), InvalidArgument);
  inversion::IlcSettings g;
  g.gain_p = -0.5;
  CHECK_THROWS_WITH(g.validate(), Catch::Contains("IlcSettings.gain_p = -0.5") && Catch::Contains(">= 0"));
}

TEST_CASE("read_settings reads the keys given, keeps the defaults of the others, names relations in the file's words") {
  const Json obj = Json::parse(R"({"tau_cap": 50, "scan_points": 7, "certify": false})");
  const auto s = scenario::read_settings<inversion::MinTimeSettings<double>>(obj, "f.json", "search");
  CHECK(s.tau_cap == 50);
  CHECK(s.scan_points == 7);
  CHECK_FALSE(s.certify);
  CHECK(s.growth == inversion::MinTimeSettings<double>{}.growth);
  CHECK(s.tau_initial == inversion::MinTimeSettings<double>{}.tau_initial);
  const Json bad = Json::parse(R"({"tau_cap": 50, "tau_initial": 60})");
  CHECK_THROWS_AS((scenario::read_settings<inversion::MinTimeSettings<double>>(bad, "f.json", "search")), ScenarioError);
  CHECK_THROWS_WITH((scenario::read_settings<inversion::MinTimeSettings<double>>(bad, "f.json", "search")),
                    Catch::Contains("f.json: search.tau_initial = 60: must be <= search.tau_cap (50)"));
  const Json filter = Json::parse(R"({"filter": "low_pass"})");
  CHECK(scenario::read_settings<inversion::IlcSettings>(filter, "f.json", "ilc").filter ==
        inversion::LearningFilter::low_pass);
}
