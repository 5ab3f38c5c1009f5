#pragma once
// The command line every scenario app shares:
//   APP SCENARIO [--out DIR]   run(scenario, out) does the work
//   APP --version              "APP 0.1.0 (scenario schema N)"
//   APP --check SCENARIO       validate the scenario only (exit 0 valid, 1 not)
//   APP --schema               the scenario schema as Markdown (docs/scenario_schema.md)
// Exit status: 0 success; 1 any error while reading or running (one line on
// stderr, "APP: error: SCENARIO: ..."); 2 a usage error (CLI11's message on stderr; CLI11
// alone would exit 106 and up).

#include "flexinv/io/schema.hpp"
#include "flexinv/version.hpp"

#include <CLI/CLI.hpp>

#include <exception>
#include <functional>
#include <iostream>
#include <string>

namespace flexinv::apps {

/// Exit status of a usage error (unknown option, missing scenario).
inline constexpr int kUsageError = 2;

/// `check(scenario)` reads and validates (throws on a bad file); `run(scenario,
/// out)` checks, computes and writes; `more_options(app)` adds an app's own
/// options (flexinv-compare's --shard, --merge) before parsing.
template <class Check, class Run>
int scenario_main(int argc, char** argv, const char* name, const char* description,
                  const char* example_scenario, const io::Schema& schema, Check check, Run run,
                  const std::function<void(CLI::App&)>& more_options = {}) {
  CLI::App app{description, name};
  std::string scenario, out;
  bool print_schema = false, check_only = false;
  app.add_option("scenario", scenario,
                 std::string("scenario JSON file (e.g. ") + example_scenario + ")");
  app.add_option("--out", out, "output folder (default out/<scenario stem>)");
  app.add_flag("--schema", print_schema, "print the scenario schema (Markdown) and exit");
  app.add_flag("--check", check_only, "validate the scenario file only (no computing, no output)");
  if (more_options) more_options(app);
  app.set_version_flag("--version", std::string(name) + " " + flexinv::version() + " (scenario schema " +
                                        schema.version + ")");
  try {
    app.parse(argc, argv);
  } catch (const CLI::Success& e) {  // --help, --version
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return kUsageError;
  }
  if (print_schema) {
    std::cout << io::schema_markdown(schema);
    return 0;
  }
  if (scenario.empty()) {
    std::cerr << name << ": a scenario file is required (e.g. " << example_scenario << "); see --help\n";
    return kUsageError;
  }
  try {
    if (check_only) {
      check(scenario);
      std::cout << scenario << ": valid\n";
      return 0;
    }
    return run(scenario, out);
  } catch (const std::exception& ex) {
    std::string msg = ex.what();
    if (msg.find(scenario) == std::string::npos) msg = scenario + ": " + msg;  // every message names the file
    for (auto& c : msg)
      if (c == '\n') c = ' ';
    std::cerr << name << ": error: " << msg << "\n";
    return 1;
  }
}

}  // namespace flexinv::apps
