#pragma once
// A progress line on stderr for the apps: a flexinv::ProgressCallback that
// stays silent during the first second of a call, then prints one line per
// second at most: "APP: STAGE step K[/N], FIGURE, T s".

#include "flexinv/progress.hpp"

#include <cstdio>
#include <memory>

namespace flexinv::apps {

/// The callback for the app named `app` (a string literal: it is kept, not copied).
inline ProgressCallback progress_line(const char* app) {
  auto next = std::make_shared<double>(1.0);  // the earliest elapsed time of the next line (s)
  return [app, next](const Progress& p) {
    if (p.elapsed_s < *next) return;
    *next = p.elapsed_s + 1.0;
    if (p.total > 0)
      std::fprintf(stderr, "%s: %s step %ld/%ld, figure %.4g, %.1f s\n", app, p.stage, p.iteration, p.total, p.figure,
                   p.elapsed_s);
    else
      std::fprintf(stderr, "%s: %s step %ld, figure %.4g, %.1f s\n", app, p.stage, p.iteration, p.figure, p.elapsed_s);
  };
}

}  // namespace flexinv::apps
