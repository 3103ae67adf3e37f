// Black-box suites (conditions as data): pass thresholds per suite, a hard
// zero for wrong fixes. CI runs ci_frames per suite; bench/decode_suite the full set.
#include <gtest/gtest.h>

#include "tests/blackbox/suite.h"

namespace guidepath::blackbox {
namespace {

TEST(Blackbox, SuitesMeetTheirReadRatesWithZeroWrongFixes) {
  const auto results = run_suites(GUIDEPATH_SOURCE_DIR, 0, 2026);
  ASSERT_FALSE(results.empty());
  int wrong = 0;
  for (const auto& r : results) {
    std::string why;
    for (const auto& [reason, c] : r.reasons) why += reason + " x" + std::to_string(c) + "; ";
    EXPECT_GE(r.read_rate(), r.min_read_rate) << r.name << ": " << r.fixes << "/" << r.frames << " (" << why << ")";
    EXPECT_EQ(r.wrong, 0) << r.name << ": " << why;
    wrong += r.wrong;
    std::printf("%-28s %3d/%3d fixes, %d wrong, %d on another tape, rms s %.3f lat %.3f mm, median %.1f ms\n", r.name.c_str(), r.fixes,
                r.frames, r.wrong, r.other_tape, r.rms_s_mm, r.rms_lateral_mm, r.median_ms);
  }
  EXPECT_EQ(wrong, 0);
}

}  // namespace
}  // namespace guidepath::blackbox

#include "tests/blackbox/rect_suite.h"

namespace guidepath::blackbox {
namespace {

// `guidepath rect` on rendered, well-conditioned views (issue 6): the quad
// found in >= 95 % of them and the pose within the 0.5 px accuracy of CLC.md §9
// (f <= 1.5 %, aspect <= 0.6 %, rotation <= 0.4 deg, medians).
void expect_rect_suite(bool frame) {
  RectSuiteOptions o;
  o.views = 40;
  o.frame = frame;
  o.seed = frame ? 11 : 7;
  const RectSuiteResult r = run_rect_suite(o);
  std::printf("rect %-6s %d views, %d found, %d solved: f %.3f %%, aspect %.3f %%, rotation %.3f deg, corners %.3f px\n", frame ? "frame" : "plain", r.views,
              r.found, r.solved, 100 * median(r.f_err), 100 * median(r.aspect_err), median(r.rotation_deg), median(r.corner_err_px));
  EXPECT_GE(r.found, 0.95 * r.views);
  EXPECT_GE(r.solved, 0.95 * r.found);
  EXPECT_LE(median(r.f_err), 0.015);
  EXPECT_LE(median(r.aspect_err), 0.006);
  EXPECT_LE(median(r.rotation_deg), 0.4);
}

TEST(RectBlackbox, FilledRectangleOnAClutteredFloor) { expect_rect_suite(false); }
TEST(RectBlackbox, DockMarkerFrame) { expect_rect_suite(true); }

}  // namespace
}  // namespace guidepath::blackbox
