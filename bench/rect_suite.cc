// `guidepath rect` on rendered, well-conditioned views (issue 6): how often
// the quad is found, and the pose from it, for a filled rectangle and a dock
// marker's frame, self-calibrated (CLC) and with the camera known.
// Markdown table on stdout. Usage: rect_suite [views=200]
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "tests/blackbox/rect_suite.h"

using namespace guidepath::blackbox;

int main(int argc, char** argv) {
  const int views = argc > 1 ? std::atoi(argv[1]) : 200;
  auto q = [](std::vector<double> v, double p) {
    if (v.empty()) return static_cast<double>(NAN);
    std::sort(v.begin(), v.end());
    return v[std::min(v.size() - 1, static_cast<std::size_t>(p * static_cast<double>(v.size())))];
  };
  std::printf("| target | f | views | found | solved | f err median / p90 | aspect err median / p90 | rotation median / p90 (deg) | camera position err median | corner err median (px) | ms per image |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|\n");
  for (bool frame : {false, true})
    for (bool calibrated : {false, true}) {
      RectSuiteOptions o;
      o.views = views;
      o.frame = frame;
      o.calibrated = calibrated;
      o.seed = frame ? 11 : 7;
      const RectSuiteResult r = run_rect_suite(o);
      std::printf("| %s | %s | %d | %d (%.1f %%) | %d | %s | %.3f %% / %.3f %% | %.3f / %.3f | %.3f %% | %.3f | %.0f |\n", frame ? "dock marker frame" : "filled rectangle",
                  calibrated ? "known (camera)" : "CLC", r.views, r.found, 100.0 * r.found / r.views, r.solved,
                  calibrated ? "-" : (std::to_string(100 * q(r.f_err, .5)).substr(0, 5) + " % / " + std::to_string(100 * q(r.f_err, .9)).substr(0, 5) + " %").c_str(),
                  100 * q(r.aspect_err, .5), 100 * q(r.aspect_err, .9), q(r.rotation_deg, .5), q(r.rotation_deg, .9), 100 * q(r.position_err, .5), q(r.corner_err_px, .5),
                  r.mean_ms);
    }
  return 0;
}
