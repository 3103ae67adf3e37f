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
