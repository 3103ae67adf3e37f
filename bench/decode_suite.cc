// The black-box decode suites of tests/blackbox/conditions.json with many
// frames each: read rate, wrong fixes, accuracy and time per frame.
//   ./build/bench/decode_suite [frames per suite, default 300] [suite name filter] [default|thesis] [calibrated] [no-dilation] [small-cell-grid-check|cell-grid-check|no-cell-grid-check] [cross-check|no-cross-check] [no-full-res-retry] [no-blur-rule] [no-blur-position] [no-lens] [foreign-1e-3] [no-flat-blocks] [no-straddle-check] [flat-corner-bias]
// calibrated: each suite's camera given to the decoder as its camera file;
// no-dilation: without DecodeOptions::correct_outline_dilation;
// small-cell-grid-check: DecodeOptions::cell_max_shared_wrong = 1 for cells
// under cell_max_shared_wrong_below_px (4) px a module (the default); cell-grid-check: the same for cells of every size;
// no-cell-grid-check: cell_max_shared_wrong = -1; cross-check /
// no-cross-check: DecodeOptions::fill_cross_check on (the default) / off;
// no-full-res-retry: without DecodeOptions::full_resolution_retry;
// no-blur-rule: DecodeOptions::blur_weak_modules = 0 (cells read through a
// blur along the tape neither demoted nor erased); no-blur-position:
// DecodeOptions::refine_for_blur off and position_cell_max_blur_modules = 0
// (the position as before it took the measured blur into account);
// no-lens: without DecodeOptions::estimate_lens (no lens distortion fitted
// from the tape where the decoder has no camera file); foreign-1e-3:
// DecodeOptions::max_foreign_match = 1e-3 (the default is 1e-4;
// docs/DECISIONS.md, 'The foreign-tape limit: 1e-3 tried'); no-flat-blocks:
// DecodeOptions::flat_block_contrast = 0 (every pixel thresholded, flat
// blocks too); no-straddle-check: without DecodeOptions::fill_straddle_check;
// flat-corner-bias: DecodeOptions::corner_bias_by_blur off (the guard takes
// every refined corner to err by corner_bias_refined_px).
// With GUIDEPATH_SUITE_DUMP=DIR every no_fix frame is written to DIR as a PNG
// and listed on stderr with its pose and reason (tests/blackbox/suite.cc);
// with GUIDEPATH_SUITE_STAGES=1 each stage's median time per suite; with
// GUIDEPATH_SUITE_LIST_OFF=MM each right fix off the truth by more than MM.
#include <cstdio>
#include <cstdlib>
#include <string>

#include <opencv2/core.hpp>

#include "tests/blackbox/suite.h"

int main(int argc, char** argv) {
  cv::setNumThreads(1);  // one thread, as guidepath runs
  const int frames = argc > 1 ? std::atoi(argv[1]) : 300;
  guidepath::decode::DecodeOptions options;
  if (argc > 3) options.pipeline = argv[3];
  bool calibrated = false;
  for (int i = 4; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "calibrated") calibrated = true;
    else if (a == "no-dilation") options.correct_outline_dilation = false;
    else if (a == "cell-grid-check") options.cell_max_shared_wrong = 1, options.cell_max_shared_wrong_below_px = 1e9;
    else if (a == "small-cell-grid-check") options.cell_max_shared_wrong = 1, options.cell_max_shared_wrong_below_px = guidepath::decode::DecodeOptions{}.cell_max_shared_wrong_below_px;
    else if (a == "no-cell-grid-check") options.cell_max_shared_wrong = -1;
    else if (a == "cross-check") options.fill_cross_check = true;
    else if (a == "no-cross-check") options.fill_cross_check = false;
    else if (a == "no-full-res-retry") options.full_resolution_retry = false;
    else if (a == "no-blur-rule") options.blur_weak_modules = 0;
    else if (a == "no-blur-position") options.refine_for_blur = false, options.position_cell_max_blur_modules = 0;
    else if (a == "no-lens") options.estimate_lens = false;
    else if (a == "foreign-1e-3") options.max_foreign_match = 1e-3;
    else if (a == "no-flat-blocks") options.flat_block_contrast = 0;
    else if (a == "no-straddle-check") options.fill_straddle_check = false;
    else if (a == "flat-corner-bias") options.corner_bias_by_blur = false;
    else {
      std::fprintf(stderr, "decode_suite: argument %d is 'calibrated', 'no-dilation', 'small-cell-grid-check', 'cell-grid-check', 'no-cell-grid-check', 'cross-check', 'no-cross-check', 'no-full-res-retry', 'no-blur-rule', 'no-blur-position', 'no-lens', 'foreign-1e-3', 'no-flat-blocks', 'no-straddle-check' or 'flat-corner-bias', not '%s'\n", i, argv[i]);
      return 2;
    }
  }
  options.check();
  const auto results = guidepath::blackbox::run_suites(GUIDEPATH_SOURCE_DIR, frames, 7, argc > 2 ? argv[2] : "", options, calibrated);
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
  // The acceptance rule assumes a confident glyph is misread with
  // probability eps (DecodeOptions::assumed_glyph_error); this is what the
  // suites show.
  std::printf("\nConfident glyph reads against the printed glyph (errors / reads), detected | sampled at predicted cells | read past a scratch or an occluder's edge | cut by the image border (chain_fill.cc) | read by its pixels, by the fit's statistic (cell_match.cc):\n\n");
  std::printf("| suite | conf < 0.5 | 0.5 - 0.75 | >= 0.75 | sampled < 0.5 | sampled 0.5 - 0.75 | sampled >= 0.75 | masked < 0.5 | masked 0.5 - 0.75 | masked >= 0.75 | border 0.5 - 0.75 | border >= 0.75 | matched < 1024 | matched 1024 - 4096 | matched >= 4096 |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  long all_r = 0, all_e = 0;
  for (const auto& r : results) {
    std::printf("| %s |", r.name.c_str());
    for (int s = 0; s < 5; ++s)
      for (int b = s == 3 ? 1 : 0; b < 3; ++b) {  // border reads are kept at 0.5 or more
        std::printf(" %ld / %ld |", r.glyph_errors[s][b], r.glyph_reads[s][b]);
        all_r += r.glyph_reads[s][b];
        all_e += r.glyph_errors[s][b];
      }
    std::printf("\n");
  }
  {
    long mr[16] = {}, me[16] = {};
    for (const auto& r : results)
      for (int z = 0; z < 16; ++z) {
        mr[z] += r.matched_reads[z];
        me[z] += r.matched_errors[z];
      }
    std::printf("\nReads by their pixels, all suites, by the fit's statistic (errors / reads):");
    for (int z = 0; z < 16; ++z)
      if (mr[z]) std::printf(" [%d, %d) %ld / %ld;", 1 << z, 2 << z, me[z], mr[z]);
    std::printf("\n");
  }
  std::printf("\nAll suites: %ld misread of %ld confident glyph reads (%.2g).\n", all_e, all_r, all_r ? static_cast<double>(all_e) / all_r : 0.0);
  std::printf("\nno_fix reasons per suite (first 48 characters, count):\n\n");
  for (const auto& r : results) {
    if (r.reasons.empty()) continue;
    std::printf("- %s:", r.name.c_str());
    for (const auto& [reason, c] : r.reasons)
      if (reason.rfind("WRONG", 0) != 0) std::printf(" \"%s\" %d;", reason.c_str(), c);
    std::printf("\n");
  }
  for (const auto& r : results)
    for (const auto& [reason, c] : r.reasons)
      if (reason.rfind("WRONG", 0) == 0) std::printf("\n%s: %s\n", r.name.c_str(), reason.c_str());
  return wrong == 0 ? 0 : 1;
}
