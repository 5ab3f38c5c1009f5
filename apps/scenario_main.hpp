#pragma once
// The command line every scenario app shares: `APP SCENARIO [--out DIR]`.
// run(scenario, out) does the work; any exception becomes one line on stderr
// ("APP: error: ...") and exit status 1; usage errors are CLI11's (status 2).

#include <CLI/CLI.hpp>

#include <exception>
#include <iostream>
#include <string>

namespace flexinv::apps {

template <class Run>
int scenario_main(int argc, char** argv, const char* name, const char* description,
                  const char* example_scenario, Run run) {
  CLI::App app{description, name};
  std::string scenario, out;
  app.add_option("scenario", scenario,
                 std::string("scenario JSON file (e.g. ") + example_scenario + ")")
      ->required();
  app.add_option("--out", out, "output folder (default out/<scenario stem>)");
  CLI11_PARSE(app, argc, argv);
  try {
    return run(scenario, out);
  } catch (const std::exception& ex) {
    std::string msg = ex.what();
    for (auto& c : msg)
      if (c == '\n') c = ' ';
    std::cerr << name << ": error: " << msg << "\n";
    return 1;
  }
}

}  // namespace flexinv::apps
