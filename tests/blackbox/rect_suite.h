#pragma once
// Rendered views of one rectangle for `guidepath rect`'s detector and
// solvers: CLC.md §8's random views restricted to the well-conditioned ones
// (side angle >= 10 deg, angular size >= 20 deg, tilt >= 20 deg), a filled
// rectangle or a dock marker's frame on a cluttered floor, rendered with
// noise and blur. Shared by the CI test (few views) and bench/rect_suite.
#include <cstdint>
#include <string>
#include <vector>

namespace guidepath::blackbox {

struct RectSuiteOptions {
  int views = 100;
  bool frame = false;          // a dock marker (bold frame on paper); else a filled rectangle
  bool clutter = true;
  double noise = 3, blur = 0.7;
  bool calibrated = false;     // the known-f path (camera file) instead of CLC
  std::uint64_t seed = 1;
};

struct RectSuiteResult {
  int views = 0, found = 0, solved = 0;  // found: every corner within 2 px of the truth
  std::vector<double> f_err, aspect_err, rotation_deg, position_err;  // relative, of the solved views
  std::vector<double> corner_err_px;                                  // largest corner error of the found views
  double mean_ms = 0;
};

// With RECT_SUITE_DEBUG=DIR set, the views whose quad was missed are written
// there (the overlay and the raw frame) for a look.
RectSuiteResult run_rect_suite(const RectSuiteOptions& o);

// decode's dock markers (examples/dock.json, marker dock-a) seen by the
// forward example camera from 0.7-1.3 m, within +-bearing_deg of the
// marker's approach axis, looking at it (+-5 deg): the camera's plant
// position and height through the marker against the truth.
struct MarkerSuiteOptions {
  int views = 60;
  bool calibrated = true;     // else no camera file: f from the marker itself (or from the glyphs in view)
  double bearing_deg = 35;
  double min_bearing_deg = 0; // views closer to square on than this are skipped
  double noise = 3, blur = 0.7;
  std::uint64_t seed = 1;
};
struct MarkerSuiteResult {
  int views = 0, found = 0, wrong = 0;  // wrong: another marker's id, or the position off by more than 100 mm
  std::vector<double> position_mm, height_err, focal_err;
  double mean_ms = 0;
};
MarkerSuiteResult run_marker_suite(const std::string& root, const MarkerSuiteOptions& o);
double median(std::vector<double> v);

}  // namespace guidepath::blackbox
