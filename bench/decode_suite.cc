// The black-box decode suites of tests/blackbox/conditions.json with many
// frames each: read rate, wrong fixes, accuracy and time per frame.
//   ./build/bench/decode_suite [frames per suite, default 300]
#include <cstdio>
#include <cstdlib>

#include "tests/blackbox/suite.h"

int main(int argc, char** argv) {
  const int frames = argc > 1 ? std::atoi(argv[1]) : 300;
  const auto results = guidepath::blackbox::run_suites(GUIDEPATH_SOURCE_DIR, frames, 7);
  std::printf("| suite | frames | correct fixes | read rate | wrong | on another tape | RMS s (mm) | RMS lateral (mm) | median ms | main no_fix reason |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|\n");
  int total = 0, wrong = 0;
  for (const auto& r : results) {
    std::string top;
    int best = 0;
    for (const auto& [reason, c] : r.reasons)
      if (c > best) {
        best = c;
        top = reason + " (" + std::to_string(c) + ")";
      }
    const int correct = r.fixes - r.wrong - r.other_tape;
    std::printf("| %s | %d | %d | %.1f %% | %d | %d | %.3f | %.3f | %.1f | %s |\n", r.name.c_str(), r.frames, correct,
                100.0 * correct / std::max(1, r.frames), r.wrong, r.other_tape, r.rms_s_mm, r.rms_lateral_mm, r.median_ms, top.c_str());
    total += r.frames;
    wrong += r.wrong;
  }
  std::printf("\n%d frames, %d wrong fixes.\n", total, wrong);
  for (const auto& r : results)
    for (const auto& [reason, c] : r.reasons)
      if (reason.rfind("WRONG", 0) == 0) std::printf("\n%s: %s\n", r.name.c_str(), reason.c_str());
  return wrong == 0 ? 0 : 1;
}
