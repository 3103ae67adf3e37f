// Self-calibrated decode (issue 6): focal length, camera height, nadir and
// angles from the glyphs of each frame, beside the calibrated figures, on
// rendered views of the forward example camera. Markdown table on stdout.
// Usage: selfcal_suite [frames=200] [condition=moderate] [camera=examples/cameras/forward.json] [which=both|self|calibrated]
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "tests/blackbox/rect_suite.h"
#include "tests/blackbox/suite.h"

using namespace guidepath::blackbox;

int main(int argc, char** argv) {
  const int frames = argc > 1 ? std::atoi(argv[1]) : 200;
  const std::string cond = argc > 2 ? argv[2] : "moderate";
  const std::string cam = argc > 3 ? argv[3] : "examples/cameras/forward.json";
  const std::string which = argc > 4 ? argv[4] : "both";
  if (which != "both" && which != "self" && which != "calibrated") {
    std::fprintf(stderr, "selfcal_suite: which must be both, self or calibrated, not '%s'\n", which.c_str());
    return 2;
  }
  std::printf("| camera | yaw | frames | fixes | with pose | focal err median / p90 | height err median / p90 | nadir median / p90 / RMS (mm) | yaw err median / RMS (deg) | pitch err median (deg) | predicted sigma_f median | focal bias (mean signed) | decode median ms |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  auto q = [](std::vector<double> v, double p) {
    if (v.empty()) return static_cast<double>(NAN);
    std::sort(v.begin(), v.end());
    return v[std::min(v.size() - 1, static_cast<std::size_t>(p * static_cast<double>(v.size())))];
  };
  auto rms = [](const std::vector<double>& v) {
    double m = 0;
    for (double x : v) m += x * x / static_cast<double>(v.size());
    return std::sqrt(m);
  };
  auto mean = [](const std::vector<double>& v) {
    double m = 0;
    for (double x : v) m += x / static_cast<double>(v.size());
    return m;
  };
  std::vector<CameraPoseResult> flat;
  for (bool calibrated : {false, true})
    for (double yaw : {0.0, 10.0, -10.0}) {
      if (which != "both" && (which == "calibrated") != calibrated) continue;
      const CameraPoseResult r = run_camera_pose_suite(GUIDEPATH_SOURCE_DIR, cam, cond, yaw, frames, 2026u + static_cast<unsigned>(yaw + 20), calibrated);
      if (calibrated) flat.push_back(r);
      std::printf("| %s | %+.0f | %d | %d | %d | %s | %.2f %% / %.2f %% | %.2f / %.2f / %.2f | %.3f / %.3f | %.3f | %s | %s | %.2f |\n", calibrated ? "calibrated" : "self-calibrated",
                  yaw, r.frames, r.fixes, r.with_camera,
                  calibrated ? "(given)" : (std::to_string(100 * q(r.focal_err, .5)).substr(0, 4) + " % / " + std::to_string(100 * q(r.focal_err, .9)).substr(0, 4) + " %").c_str(),
                  100 * q(r.height_err, .5), 100 * q(r.height_err, .9), q(r.nadir_mm, .5), q(r.nadir_mm, .9), rms(r.nadir_mm), q(r.yaw_err_deg, .5), rms(r.yaw_err_deg),
                  q(r.pitch_err_deg, .5),
                  calibrated ? "-" : (std::to_string(100 * q(r.focal_sigma, .5)).substr(0, 4) + " %").c_str(),
                  calibrated ? "-" : (std::to_string(100 * mean(r.focal_signed)).substr(0, 5) + " %").c_str(), r.median_ms);
    }
  // The calibrated camera's flat-earth model (its mount known): nadir and yaw
  // from the corners' floor rays (decode's "flat_earth"), the same frames.
  std::printf("\nThe same calibrated frames by the flat-earth model (the camera file's mount known; decode's \"flat_earth\"):\n\n");
  std::printf("| yaw | fixes | nadir median / RMS (mm) | yaw err median / RMS (deg) |\n|---|---|---|---|\n");
  for (const auto& r : flat)
    std::printf("| %s | %zu | %.2f / %.2f | %.3f / %.3f |\n", r.name.substr(r.name.find("yaw") + 4, r.name.find(" calibrated") - r.name.find("yaw") - 4).c_str(),
                r.flat_nadir_mm.size(), q(r.flat_nadir_mm, .5), rms(r.flat_nadir_mm), q(r.flat_yaw_err_deg, .5), rms(r.flat_yaw_err_deg));
  return 0;
}
