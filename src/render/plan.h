#pragma once
// `guidepath plan`: will this camera, mounted like this, read this tape?
// Glyphs in view along the route (worst case on curves), the smallest module
// in pixels, whether n and 2n glyphs are in view, how many glyphs the
// decoder's acceptance rule needs for a fix on this layout and whether they
// are in view, the window distance d(k) for the k in view, and the module
// size range that meets a target.
#include <cstdint>
#include <limits>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "common/window_profile.h"
#include "render/render_view.h"
#include "render/track_pose.h"

namespace guidepath::render {

struct PlanOptions {
  std::string route;          // default: every route
  double step_mm = 0;         // default: one pitch
  double target_module_px = 3;  // smallest module the decoder should see
  double lateral_mm = 0, yaw_deg = 0;
  // The decoder's limits (DecodeOptions' defaults; decode --foreign-limit):
  double max_foreign_match = kDefaultMaxForeignMatch;  // rule (c)
  double max_wrong_fix = 1e-9;                          // rule (b) ...
  double sure_glyph_error = 1e-4;                       // ... for glyphs read surely
  // A camera looking down (pitch 80 degrees or more) is also evaluated
  // turned 90 degrees about the vertical: a frame's long side along the
  // tape sees more of it.
  bool try_turned = true;
  void check() const;
};

struct RoutePlan {
  std::string id;
  int min_glyphs = 0, max_glyphs = 0;
  double s_at_min_mm = 0;
  double min_module_px = 0, s_at_min_module_mm = 0;  // among the fix_reads best-resolved glyphs in view
  double min_module_any_px = 0;                       // among every glyph in view
  int positions = 0;
};

struct PlanReport {
  int order = 0;
  double module_mm = 0;
  std::vector<RoutePlan> routes;
  int min_glyphs = 0;
  double min_module_px = 0;      // smallest module among the fix_reads best-resolved glyphs, worst position
  double min_module_any_px = 0;  // smallest module of any whole glyph in view
  bool sees_n = false, sees_2n = false;
  // Glyphs a fix needs, all read surely and none disagreeing, one tape in
  // view (a frame with more hypotheses splits the limits and needs more):
  std::uint64_t glyphs_in_layout = 0;
  int wrong_fix_reads = -1;  // rule (b), the wrong-fix bound (-1: order > 22, not computed)
  int foreign_reads = 0;     // rule (c), telling this tape from one not in the layout
  int foreign_reads_one_error = 0;  // ... with one glyph misread
  int fix_reads = 0;         // the larger of the two (2n where (b) is not computed)
  bool sees_fix = false;     // fix_reads glyphs in view everywhere
  // try_turned, where turning the camera 90 degrees shows more: its yaw,
  // fewest glyphs in view and whether that holds a fix (turned_yaw_deg NaN:
  // not evaluated or no better).
  double turned_yaw_deg = std::numeric_limits<double>::quiet_NaN();
  int turned_min_glyphs = 0;
  bool turned_sees_fix = false;
  int d_k = -1;                       // window distance of the k = min_glyphs in view (-1: not computed)
  double module_lo_mm = 0, module_hi_mm = 0;  // module sizes meeting the target and fix_reads glyphs
  std::string worst_route;
  double worst_s_mm = 0;
  std::vector<cv::Point2d> footprint; // at the worst position
  nlohmann::json to_json() const;
  std::string summary() const;        // lines for a person
};

// Window distance profile d(k): the least weight of any k consecutive bits
// of the sequence (DESIGN "Trust"); orders up to 26 by a scan of one period.
int window_distance(const gen::Layout& layout, int k);

PlanReport plan_camera(const Scene& scene, const Camera& camera, const FloorShape& floor, const PlanOptions& o);

// The picture: the camera's view at the worst position beside a floor map of
// its footprint over the tape.
cv::Mat plan_picture(const Scene& scene, const Camera& camera, const FloorShape& floor, const PlanReport& report, const PlanOptions& o);

}  // namespace guidepath::render
