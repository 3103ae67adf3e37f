// decode's dock markers (issue 6): found rate and the camera's position
// through the marker, with and without a camera file. Markdown on stdout.
// Usage: marker_suite [views=100]
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "tests/blackbox/rect_suite.h"

using namespace guidepath::blackbox;

int main(int argc, char** argv) {
  const int views = argc > 1 ? std::atoi(argv[1]) : 100;
  auto q = [](std::vector<double> v, double p) {
    if (v.empty()) return static_cast<double>(NAN);
    std::sort(v.begin(), v.end());
    return v[std::min(v.size() - 1, static_cast<std::size_t>(p * static_cast<double>(v.size())))];
  };
  std::printf("| camera file | bearing from the approach axis | views | found | wrong | position error median / p90 (mm) | height error median | focal error median | decode ms (mean) |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|\n");
  struct Row {
    bool calibrated;
    double lo, hi;
  };
  for (const Row& row : {Row{true, 0, 35}, Row{false, 15, 35}, Row{false, 0, 5}}) {
    MarkerSuiteOptions o;
    o.views = views;
    o.calibrated = row.calibrated;
    o.min_bearing_deg = row.lo;
    o.bearing_deg = row.hi;
    o.seed = row.calibrated ? 3 : 5;
    const MarkerSuiteResult r = run_marker_suite(GUIDEPATH_SOURCE_DIR, o);
    std::printf("| %s | %.0f-%.0f deg | %d | %d (%.1f %%) | %d | %.1f / %.1f | %.2f %% | %.2f %% | %.1f |\n", row.calibrated ? "yes" : "no (f from the marker)", row.lo, row.hi,
                r.views, r.found, 100.0 * r.found / r.views, r.wrong, q(r.position_mm, .5), q(r.position_mm, .9), 100 * q(r.height_err, .5), 100 * q(r.focal_err, .5),
                r.mean_ms);
  }
  return 0;
}
