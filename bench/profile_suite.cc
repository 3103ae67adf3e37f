// The 3D track profile (decode --profile) and the flat-earth model on
// rendered ramps ahead of the forward example camera (calibrated, with its
// mount): errors of each glyph's 3D point against the rendered floor.
//   ./build/bench/profile_suite [frames, default 100] [condition, default clean]
#include <cstdio>
#include <cstdlib>
#include <opencv2/core.hpp>
#include <string>

#include "tests/blackbox/profile_suite.h"

int main(int argc, char** argv) {
  cv::setNumThreads(1);
  const int frames = argc > 1 ? std::atoi(argv[1]) : 100;
  const std::string cond = argc > 2 ? argv[2] : "clean";
  std::printf("| floor | patch (glyphs each side) | fixes | points (on the ramp) | profile z RMS all / ramp (mm) | profile xy RMS all / ramp / < 0.6 m ahead (mm) | profile z step RMS (mm) | flat-earth xy RMS all / ramp (mm) | flat-earth z RMS ramp (mm) | grade read (true) | nadir RMS flat-earth / PnP (mm) |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|\n");
  struct Case {
    double grade, rock, s_from = 1000, s_to = 7000;
  };
  for (const Case c : {Case{0, 0}, Case{0, 2}, Case{5, 0}, Case{10, 0}, Case{0, 0, 9700, 10900}})
    for (const int patch : {0, 1, 2, 3}) {
      const double grade = c.grade;
      const auto r = guidepath::blackbox::run_profile_suite(GUIDEPATH_SOURCE_DIR, cond, grade, 700, patch, frames, 17, c.rock, c.s_from, c.s_to);
      const std::string floor = c.s_from > 9000 ? "flat, the 1 m radius bend ahead or under the camera"
                                : grade == 0 ? (c.rock == 0 ? "flat" : "flat, camera rocked 2 deg")
                                             : (std::to_string(static_cast<int>(grade)) + " % ramp 0.7 m ahead");
      std::printf("| %s | %d | %d / %d | %d (%d) | %.1f / %.1f | %.1f / %.1f / %.1f | %.1f | %.1f / %.1f | %.1f | %.1f %% (%.0f %%) | %.1f / %.1f |\n",
                  floor.c_str(), patch, r.fixes, r.frames,
                  r.points, r.points_on_ramp, r.profile_rms_z, r.profile_rms_z_ramp, r.profile_rms_xy, r.profile_rms_xy_ramp, r.profile_rms_xy_near, r.profile_rms_dz,
                  r.flat_rms_xy, r.flat_rms_xy_ramp, r.flat_rms_z_ramp, r.grade_read_percent, r.grade_true_percent, r.flat_nadir_rms_mm,
                  r.pnp_nadir_rms_mm);
      std::fflush(stdout);
    }
  return 0;
}
