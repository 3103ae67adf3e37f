// The decoder's entry point and its last stage: the floor position of the
// principal point from all glyph corners of the accepted chain (image <->
// floor homography; with a camera file, on undistorted points).
#include "decode/decoder.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "common/homography.h"
#include "common/error.h"
#include "common/format.h"
#include "decode/self_calibrate.h"
#include "decode/stages.h"
#include "decode/thesis.h"

namespace guidepath::decode {


void DecodeOptions::check() const {
  if (pipeline != "default" && pipeline != "thesis") throw_input_error("pipeline", "must be default or thesis");
  thesis.check();
  self_calibration.check();
  markers.check();
  if (!(threshold_offset >= 0 && threshold_offset < 128)) throw_input_error("threshold_offset", "must be in [0, 128)");
  if (flat_block_contrast < 0 || flat_block_contrast > 255) throw_input_error("flat_block_contrast", "must be in [0, 255] (0: every block thresholded)");
  if (flat_block_px < 2 || flat_block_px > 64) throw_input_error("flat_block_px", "must be in [2, 64]");
  if (max_component_holes < 0) throw_input_error("max_component_holes", "must be 0 or more");
  if (split_min_area < 4) throw_input_error("split_min_area", "must be 4 or more");
  if (!(split_min_contrast >= 1 && split_min_contrast <= 255)) throw_input_error("split_min_contrast", "must be in [1, 255]");
  if (!(retry_window_scale >= 0 && retry_window_scale < 1)) throw_input_error("retry_window_scale", "must be in [0, 1) (0: no retry)");
  if (!(coarse_reject >= 0 && coarse_reject <= 1)) throw_input_error("coarse_reject", "must be in [0, 1] (0: no coarse test)");
  if (!(coarse_min_module_px >= 1)) throw_input_error("coarse_min_module_px", "must be 1 or more");
  if (!(min_confidence >= 0 && min_confidence <= 1)) throw_input_error("min_confidence", "must be in [0, 1]");
  if (!(assumed_weak_glyph_error >= assumed_glyph_error && assumed_weak_glyph_error < 0.5))
    throw_input_error("assumed_weak_glyph_error", "must be in [assumed_glyph_error, 0.5)");
  if (!(assumed_masked_glyph_error >= assumed_glyph_error && assumed_masked_glyph_error < 0.5))
    throw_input_error("assumed_masked_glyph_error", "must be in [assumed_glyph_error, 0.5)");
  if (!(weak_confidence >= min_confidence && weak_confidence <= 1)) throw_input_error("weak_confidence", "must be in [min_confidence, 1]");
  if (!(assumed_glyph_error > 0 && assumed_glyph_error < 0.5)) throw_input_error("assumed_glyph_error", "must be in (0, 0.5)");
  if (!(assumed_sure_glyph_error > 0 && assumed_sure_glyph_error <= assumed_glyph_error))
    throw_input_error("assumed_sure_glyph_error", "must be positive and at most assumed_glyph_error");
  if (!(sure_confidence >= min_confidence && sure_confidence <= 1)) throw_input_error("sure_confidence", "must be in [min_confidence, 1]");
  if (!(max_wrong_fix > 0 && max_wrong_fix < 1)) throw_input_error("max_wrong_fix", "must be in (0, 1)");
  if (!(max_foreign_match > 0 && max_foreign_match < 1)) throw_input_error("max_foreign_match", "must be in (0, 1)");
  if (!(fill_enough_foreign_match > 0 && fill_enough_foreign_match < 1)) throw_input_error("fill_enough_foreign_match", "must be in (0, 1)");
  if (detect_scale < 0 || detect_scale > 4) throw_input_error("detect_scale", "must be 0 (auto) or 1..4");
  if (!(fill_covered_contrast >= 0 && fill_covered_contrast <= 1)) throw_input_error("fill_covered_contrast", "must be in [0, 1]");
  if (fill_fit_iterations < 0 || fill_fit_iterations > 50) throw_input_error("fill_fit_iterations", "must be in [0, 50]");
  if (fill_clipped_min_differ < 0 || fill_clipped_min_differ > 25) throw_input_error("fill_clipped_min_differ", "must be in [0, 25]");
  if (fill_max_misses < 0 || fill_max_misses > 50) throw_input_error("fill_max_misses", "must be in [0, 50]");
  if (fill_match_max_misses < 0 || fill_match_max_misses > 50) throw_input_error("fill_match_max_misses", "must be in [0, 50]");
  if (fill_match_below_px < 0 || fill_match_below_px > 20) throw_input_error("fill_match_below_px", "must be in [0, 20]");
  if (blur_weak_modules < 0) throw_input_error("blur_weak_modules", "must be >= 0 (0: no blur rule)");
  if (position_cell_max_blur_modules < 0) throw_input_error("position_cell_max_blur_modules", "must be >= 0 (0: no such limit)");
  if (blur_weak_modules > 0 && !(blur_erase_modules >= blur_weak_modules))
    throw_input_error("blur_erase_modules", "must be at least blur_weak_modules");
  if (!(fill_match_min_px > 0) || fill_match_min_px > 1.5) throw_input_error("fill_match_min_px", "must be in (0, 1.5]");
  if (!(fill_match_min_statistic > 0)) throw_input_error("fill_match_min_statistic", "must be positive");
  if (!(matched_ordinary_statistic > 0)) throw_input_error("matched_ordinary_statistic", "must be positive");
  if (cluster_reads < 0 || cluster_reads > 64) throw_input_error("cluster_reads", "must be in [0, 64]");
  if (cluster_reads > 0 && (max_clustered_errors < 0 || max_clustered_errors >= cluster_reads)) throw_input_error("max_clustered_errors", "must be in [0, cluster_reads)");
  if (fill_match_min_explained < 0 || fill_match_min_explained > 1) throw_input_error("fill_match_min_explained", "must be in [0, 1]");
  if (!(cell_max_shared_wrong_below_px > 0)) throw_input_error("cell_max_shared_wrong_below_px", "must be > 0 (px a module)");
  if (cell_max_shared_wrong < -1 || cell_max_shared_wrong > 3) throw_input_error("cell_max_shared_wrong", "must be in [-1, 3] (-1: no such rule; a cell read with more than 3 is no glyph)");
  if (fill_match_margin_reads < 0 || fill_match_margin_reads > 100) throw_input_error("fill_match_margin_reads", "must be in [0, 100]");
  if (max_window_erasures < 0 || max_window_erasures > 4) throw_input_error("max_window_erasures", "must be in [0, 4]");
  if (fill_extrapolate_glyphs < 1 || fill_extrapolate_glyphs > 64) throw_input_error("fill_extrapolate_glyphs", "must be in [1, 64]");
  if (fill_match_extrapolate_glyphs < 1 || fill_match_extrapolate_glyphs > 64) throw_input_error("fill_match_extrapolate_glyphs", "must be in [1, 64]");
  if (join_fit_pitches < 1 || join_fit_pitches > 100) throw_input_error("join_fit_pitches", "must be in [1, 100]");
  if (!(join_max_lateral > 0 && join_max_lateral <= 10)) throw_input_error("join_max_lateral", "must be in (0, 10] modules");
  if (join_max_gap < 1 || join_max_gap > 200) throw_input_error("join_max_gap", "must be in [1, 200] cells");
  if (join_uncertain_radius < 0 || join_uncertain_radius > 5) throw_input_error("join_uncertain_radius", "must be in [0, 5] cells");
  if (!(join_layout_max_pitches >= 0 && join_layout_max_pitches <= 1)) throw_input_error("join_layout_max_pitches", "must be in [0, 1] pitches (0: no such test)");
  if (!(join_layout_max_step_pitches > 0 && join_layout_max_step_pitches <= 1)) throw_input_error("join_layout_max_step_pitches", "must be in (0, 1] pitches");
  if (far_piece_radius < 0 || far_piece_radius > 5) throw_input_error("far_piece_radius", "must be in [0, 5] cells");
  if (!(context_radius_pitches >= 1 && context_radius_pitches <= 200)) throw_input_error("context_radius_pitches", "must be in [1, 200] pitches");
  if (context_max_placements < 1 || context_max_placements > 10000) throw_input_error("context_max_placements", "must be in [1, 10000]");
  if (context_shift_a < 0 || context_shift_a > 8) throw_input_error("context_shift_a", "must be in [0, 8] cells");
  if (max_image_side < 16) throw_input_error("max_image_side", "must be at least 16");
  if (!(corner_bias_px > 0 && corner_bias_px <= 5)) throw_input_error("corner_bias_px", "must be in (0, 5] px");
  if (!(corner_bias_refined_px > 0 && corner_bias_refined_px <= 5)) throw_input_error("corner_bias_refined_px", "must be in (0, 5] px");
  if (!(corner_bias_sharp_px > 0 && corner_bias_sharp_px <= corner_bias_refined_px))
    throw_input_error("corner_bias_sharp_px", "must be positive and at most corner_bias_refined_px");
  if (!(corner_bias_sharp_below_ratio >= 0 && corner_bias_full_at_ratio > corner_bias_sharp_below_ratio))
    throw_input_error("corner_bias_sharp_below_ratio", "must be at least 0 and below corner_bias_full_at_ratio");
  if (!(corner_bias_sharp_edge_px >= 0)) throw_input_error("corner_bias_sharp_edge_px", "must be at least 0 px (0: never)");
  if (!(refine_guard_ratio >= 1)) throw_input_error("refine_guard_ratio", "must be at least 1");
  if (!(pose_position_max_rms_ratio >= 1)) throw_input_error("pose_position_max_rms_ratio", "must be at least 1");
  if (!(nominal_pose_min_f > 0 && nominal_pose_max_f >= nominal_pose_min_f && nominal_pose_max_f <= 100))
    throw_input_error("nominal_pose_min_f", "must be positive and at most nominal_pose_max_f (at most 100 frame widths)");
  if (!(lens_min_z > 0)) throw_input_error("lens_min_z", "must be positive (standard deviations)");
  if (!(lens_max_shift > 0 && lens_max_shift <= 0.5)) throw_input_error("lens_max_shift", "must be in (0, 0.5] (a fraction of the frame corner's radius)");
  if (nominal_pose_steps < 2 || nominal_pose_steps > 64) throw_input_error("nominal_pose_steps", "must be in [2, 64]");
  for (const double d : nominal_pose_distortions)
    if (!(std::abs(d) <= 0.5)) throw_input_error("nominal_pose_distortions", "each must be in [-0.5, 0.5] (the corner's radial shift, a fraction of its radius)");
  if (!(nominal_pose_first_bias_ratio >= 0)) throw_input_error("nominal_pose_first_bias_ratio", "must be at least 0");
  if (!(nominal_pose_max_tilt_deg >= 0 && nominal_pose_max_tilt_deg <= 90)) throw_input_error("nominal_pose_max_tilt_deg", "must be in [0, 90] degrees");
  if (!(max_position_bias > 0)) throw_input_error("max_position_bias", "must be positive");
  if (!(max_outline_dilation_px >= 0 && max_outline_dilation_px <= 10)) throw_input_error("max_outline_dilation_px", "must be in [0, 10] px");
  if (!(max_dilation_sigma_px > 0)) throw_input_error("max_dilation_sigma_px", "must be positive");
  if (!(dilation_deadband_px >= 0 && dilation_deadband_px <= 5)) throw_input_error("dilation_deadband_px", "must be in [0, 5] px");
  if (!(max_position_sigma > 0)) throw_input_error("max_position_sigma", "must be positive");
}

nlohmann::json Fix::to_json(const std::string& image) const {
  nlohmann::json j = {{"image", image}, {"status", status}, {"reason", reason}};
  if (status == "fix") {
    j["route"] = route;
    j["index"] = index;
    j["s_mm"] = s_mm;
    j["lateral_mm"] = lateral_mm;
    j["x_mm"] = x_mm;
    j["y_mm"] = y_mm;
    j["track_angle_deg"] = track_angle_deg;
    j["wrong_fix_bound"] = wrong_fix_bound;
    j["position_sigma_mm"] = position_sigma_mm;
    j["position_bias_mm"] = position_bias_mm;
    j["outline_growth_px"] = outline_growth_px;
    if (motion_blur_px >= 0) j["motion_blur_px"] = motion_blur_px;
    if (lens_shift != 0) j["lens_shift"] = lens_shift;
    if (!other_routes.empty()) j["other_routes"] = other_routes;
    if (camera)
      j["camera"] = {{"s_mm", camera->s_mm},         {"lateral_mm", camera->lateral_mm}, {"x_mm", camera->x_mm},
                     {"y_mm", camera->y_mm},         {"height_mm", camera->height_mm},   {"yaw_deg", camera->yaw_deg},
                     {"pitch_deg", camera->pitch_deg}, {"roll_deg", camera->roll_deg},  {"focal_px", camera->focal_px},
                     {"self_calibrated", camera->self_calibrated}};
    if (camera && camera->rotation_sigma_deg >= 0) {
      j["camera"]["rotation_sigma_deg"] = camera->rotation_sigma_deg;
      j["camera"]["nadir_sigma_mm"] = camera->nadir_sigma_mm;
      j["camera"]["height_sigma_mm"] = camera->height_sigma_mm;
    }
    if (camera && camera->self_calibrated) {
      j["camera"]["focal_sigma_px"] = camera->focal_sigma_px;
      j["camera"]["focal_source"] = camera->focal_source;
    }
    if (!self_calibration.empty()) j["self_calibration"] = self_calibration;
    if (flat_earth)
      j["flat_earth"] = {{"s_mm", flat_earth->s_mm}, {"lateral_mm", flat_earth->lateral_mm}, {"x_mm", flat_earth->x_mm},
                         {"y_mm", flat_earth->y_mm}, {"yaw_deg", flat_earth->yaw_deg},       {"rms_mm", flat_earth_rms_mm}};
    if (!profile_frame.empty()) {
      nlohmann::json pts = nlohmann::json::array();
      for (const auto& p : profile) {
        nlohmann::json q = {{"index", p.index}, {"s_mm", p.s_mm}, {"x_mm", p.x_mm}, {"y_mm", p.y_mm}, {"z_mm", p.z_mm}};
        if (p.flat_earth_mm) q["flat_earth_mm"] = {p.flat_earth_mm->x, p.flat_earth_mm->y};
        pts.push_back(q);
      }
      j["profile"] = {{"frame", profile_frame}, {"points", pts}};
    }
  }
  if (marker) j["marker"] = marker->to_json();
  j["window"] = window;
  j["symbols"] = symbols;
  if (!pipeline.empty()) j["pipeline"] = pipeline;
  j["corrected"] = corrected;
  j["time_ms"] = time_ms;
  nlohmann::json st = nlohmann::json::object();
  for (const auto& [name, ms] : stage_ms) st[name] = ms;
  j["stage_ms"] = st;
  return j;
}

namespace {

// The offset of (x, y) from the floor points' mean across their major axis
// (for the reason of a no_fix).
double across_mm_of(const std::vector<cv::Point2f>& pts, double x, double y) {
  double mx = 0, my = 0;
  for (const auto& p : pts) {
    mx += p.x;
    my += p.y;
  }
  const double n = static_cast<double>(pts.size());
  mx /= n;
  my /= n;
  double sxx = 0, syy = 0, sxy = 0;
  for (const auto& p : pts) {
    sxx += (p.x - mx) * (p.x - mx);
    syy += (p.y - my) * (p.y - my);
    sxy += (p.x - mx) * (p.y - my);
  }
  const double theta = 0.5 * std::atan2(2 * sxy, sxx - syy);  // major axis
  return (x - mx) * -std::sin(theta) + (y - my) * std::cos(theta);
}

// chain_geometry's floor -> image fit (floor relative to the points' mean)
// with the floor in units of kFitScale mm (conditioning), H(2, 2) = 1.
constexpr double kFitScale = 100;
struct ScaledFit {
  double mx = 0, my = 0;  // the floor points' mean
  cv::Matx33d G;
  bool ok = false;
};
ScaledFit scaled_fit(const std::vector<cv::Point2f>& floor, const cv::Matx33d& fitted) {
  ScaledFit f;
  for (const auto& p : floor) {
    f.mx += p.x;
    f.my += p.y;
  }
  f.mx /= static_cast<double>(floor.size());
  f.my /= static_cast<double>(floor.size());
  f.G = fitted * cv::Matx33d(kFitScale, 0, 0, 0, kFitScale, 0, 0, 0, 1);
  f.ok = std::abs(f.G(2, 2)) > 1e-300;
  if (f.ok) f.G *= 1 / f.G(2, 2);
  return f;
}

// A = (dG/dp)^-1 dG/dg at the scaled floor point (x, y): how the floor point
// that one image point maps to moves with G's eight entries.
cv::Matx<double, 2, 8> floor_point_sensitivity(const cv::Matx33d& G, double x, double y) {
  double pu, pv, Ju[8], Jv[8];
  homography_point_jacobian(G, x, y, pu, pv, Ju, Jv);
  const double w = G(2, 0) * x + G(2, 1) * y + 1;
  const cv::Matx22d Dp((G(0, 0) - pu * G(2, 0)) / w, (G(0, 1) - pu * G(2, 1)) / w, (G(1, 0) - pv * G(2, 0)) / w, (G(1, 1) - pv * G(2, 1)) / w);
  cv::Matx<double, 2, 8> Dg;
  for (int k = 0; k < 8; ++k) {
    Dg(0, k) = Ju[k];
    Dg(1, k) = Jv[k];
  }
  return Dp.inv() * Dg;
}

// The systematic corner error the guard assumes of a glyph (bias_modes'
// magnitude). The outline's corners: corner_bias_px. Refined ones:
// corner_bias_refined_px, or, on a sharp frame whose edge blur was
// measured (TapeBlur::edge_across_px, the optics' blur alone, at most
// corner_bias_sharp_edge_px) and whose refinement was not for a motion
// blur, by each glyph's ratio of that edge width to
// its module: a 1-module bar's outer edge is pulled outwards by its inner
// edge's lobe as the blur nears the bar (corner_refine.cc), so refined
// glyphs grow by about half of (ratio - 0.38) px, and by next to nothing
// below it (bench/corner_bias 0 and 0.5, each glyph's mean outward shift
// along and across by module size: 0.17 px at 1.5-2 px a module and edges
// 1.6 px wide, 0.005 px at 4-6 px; at edges 1.9 px wide 0.25 and 0.005).
// The sharp figure holds where the ratio is at most sharp_below, then
// rises linearly to the refined figure at full_at, at least twice the
// growth measured at every ratio below that (docs/DECISIONS.md, "The
// guard's corner error by the frame's blur").
struct CornerBias {
  double px = 0.5;      // the figure where no model applies, and the model's largest
  double edge_px = -1;  // the frame's edge width (< 0: no model)
  double sharp_px = 0, sharp_below = 0, full_at = 1;
  int modules = 5;
  double at(double module_px) const {
    if (edge_px < 0 || !(module_px > 0)) return px;
    const double r = edge_px / module_px;
    if (r <= sharp_below) return sharp_px;
    if (r >= full_at) return px;
    return sharp_px + (px - sharp_px) * (r - sharp_below) / (full_at - sharp_below);
  }
  // The figure for the glyph whose corners start at pts[g].
  double of_glyph(const std::vector<cv::Point2f>& pts, std::size_t g) const {
    if (edge_px < 0) return px;
    return at(quad_module_px({pts[g], pts[g + 1], pts[g + 2], pts[g + 3]}, modules));
  }
};
std::string corner_error_text(const CornerBias& b) {
  return b.edge_px < 0 ? fmt(b.px, 2) : fmt(b.sharp_px, 2) + " to " + fmt(b.px, 2) + " (by module, edges " + fmt(b.edge_px, 2) + " px wide)";
}

// The three systematic displacements of corner i (four a glyph, module-
// square order) that the guard linearises: its glyph's outline grown by
// bias_px along the glyph's column axis, across it, or both. False where
// the glyph is degenerate.
bool bias_modes(const std::vector<cv::Point2f>& pts, std::size_t i, double bias_px, cv::Point2d d[3]) {
  static const double sgn[4][2] = {{-1, -1}, {1, -1}, {1, 1}, {-1, 1}};
  const std::size_t g = i - i % 4, k = i % 4;
  // The glyph's column and row axes in the image.
  const cv::Point2d col = 0.5 * (cv::Point2d(pts[g + 1] - pts[g]) + cv::Point2d(pts[g + 2] - pts[g + 3]));
  const cv::Point2d row = 0.5 * (cv::Point2d(pts[g + 3] - pts[g]) + cv::Point2d(pts[g + 2] - pts[g + 1]));
  const double lc = cv::norm(col), lr = cv::norm(row);
  if (!(lc > 0 && lr > 0)) return false;
  const cv::Point2d along = sgn[k][0] * bias_px / lc * col, across = sgn[k][1] * bias_px / lr * row;
  d[0] = along;
  d[1] = across;
  d[2] = along + across;
  return true;
}

// The same with the glyph's own figure, by its module.
bool bias_modes(const std::vector<cv::Point2f>& pts, std::size_t i, const CornerBias& bias, cv::Point2d d[3]) {
  return bias_modes(pts, i, bias.of_glyph(pts, i - i % 4), d);
}

// Every corner's three modes (empty where a glyph is degenerate).
std::vector<std::array<cv::Point2d, 3>> corner_bias_modes(const std::vector<cv::Point2f>& pts, const CornerBias& bias) {
  std::vector<std::array<cv::Point2d, 3>> out;
  if (pts.size() % 4 != 0) return out;
  out.reserve(pts.size());
  for (std::size_t g = 0; g < pts.size(); g += 4) {
    const double px = bias.of_glyph(pts, g);  // once for its four corners
    for (std::size_t k = g; k < g + 4; ++k) {
      std::array<cv::Point2d, 3> d;
      if (!bias_modes(pts, k, px, d.data())) return {};
      out.push_back(d);
    }
  }
  return out;
}

// How well the floor point (x_mm, y_mm) that an image point maps to is
// known, from the fit of the floor -> image homography G to the chain's
// corners (`fitted`: chain_geometry's, floor relative to the points' mean;
// the fit minimises image residuals, so rescaling the floor only
// reparametrises it). Both figures linearise the fit through one J^T J over
// G's 8 parameters and A = (dG/dp)^-1 dG/dg at the point:
//  - sigma_mm, the predicted standard deviation (largest axis; Gauss-Newton
//    covariance, DESIGN "Position"): Sigma_g = s^2 (J^T J)^-1 with s the
//    corners' residual RMS (at least 0.05 px), Sigma_p = A Sigma_g A^T.
//    Small inside the glyphs, growing the further the point is from them.
//  - bias_mm, the largest shift a systematic error of bias_px in every
//    glyph's corners would cause: blur and the threshold grow or shrink each
//    glyph's outline, along its column axis, across it, or both (dilation);
//    the fit's change dg = (J^T J)^-1 J^T d for the corners' displacement d,
//    the point's A dg. A straight strip's corners fix the homography across
//    it only by the glyphs' own width, which such a bias changes: far off it
//    the point moves by tens of millimetres where sigma_mm predicts a tenth.
// 1e9 where a figure cannot be had (too few points, a degenerate fit).
struct FloorErrors {
  double sigma_mm = 1e9, bias_mm = 1e9;
};
FloorErrors floor_errors_mm(const std::vector<cv::Point2f>& floor, const std::vector<cv::Point2f>& image, double x_mm, double y_mm,
                            const cv::Matx33d& fitted, const CornerBias& bias_px) {
  FloorErrors out;
  const std::size_t n = floor.size();
  if (n < 5) return out;
  const ScaledFit fit = scaled_fit(floor, fitted);
  if (!fit.ok) return out;
  // The bias needs whole glyphs (four corners each, module-square order).
  bool with_bias = n >= 8 && n % 4 == 0;
  cv::Matx<double, 8, 8> JtJ = cv::Matx<double, 8, 8>::zeros();
  cv::Matx<double, 8, 3> Jtd = cv::Matx<double, 8, 3>::zeros();  // one column per bias mode
  double ssr = 0;
  for (std::size_t i = 0; i < n; ++i) {
    cv::Point2d d[3];
    with_bias = with_bias && bias_modes(image, i, bias_px, d);
    double pu, pv, Ju[8], Jv[8];
    homography_point_jacobian(fit.G, (floor[i].x - fit.mx) / kFitScale, (floor[i].y - fit.my) / kFitScale, pu, pv, Ju, Jv);
    ssr += std::pow(pu - image[i].x, 2) + std::pow(pv - image[i].y, 2);
    for (int r = 0; r < 8; ++r)  // the upper triangle (mirrored below: the same products)
      for (int c = r; c < 8; ++c) JtJ(r, c) += Ju[r] * Ju[c] + Jv[r] * Jv[c];
    if (!with_bias) continue;
    for (int r = 0; r < 8; ++r)
      for (int m = 0; m < 3; ++m) Jtd(r, m) += Ju[r] * d[m].x + Jv[r] * d[m].y;
  }
  mirror_upper(JtJ);
  cv::Matx<double, 8, 8> inv;
  if (!invert_normal_matrix(JtJ, inv)) return out;
  const cv::Matx<double, 2, 8> A = floor_point_sensitivity(fit.G, (x_mm - fit.mx) / kFitScale, (y_mm - fit.my) / kFitScale);
  const double s2 = std::max(0.05 * 0.05, ssr / std::max<double>(1, 2.0 * static_cast<double>(n) - 8));
  const cv::Matx22d Sp = A * (inv * s2) * A.t();
  const double tr = Sp(0, 0) + Sp(1, 1), det = Sp(0, 0) * Sp(1, 1) - Sp(0, 1) * Sp(1, 0);
  const double lmax = 0.5 * tr + std::sqrt(std::max(0.0, 0.25 * tr * tr - det));
  out.sigma_mm = std::sqrt(std::max(0.0, lmax)) * kFitScale;
  if (with_bias) {
    const cv::Matx<double, 2, 3> shift = A * (inv * Jtd);
    double worst = 0;
    for (int m = 0; m < 3; ++m) worst = std::max(worst, std::hypot(shift(0, m), shift(1, m)));
    out.bias_mm = worst * kFitScale;
  }
  return out;
}

// The glyph outlines' common growth, in pixels: ink spread in print, blur
// and the threshold grow (or shrink) every glyph's outline alike, each
// corner outwards along its glyph's column and row axes (bias_modes' third
// mode, per pixel of growth). Across a straight strip a homography takes
// such a growth for a wider strip: the floor point beside it moves by the
// guard's bias figure (SPEC-drawn views with cv::fillConvexPoly's half-pixel
// growth, 2.7-3.9 px modules, the principal point 9-42 mm off the tape:
// 0.4-2.1 mm, twice their figure at corner_bias_refined_px, bench/spec_sweep).
// Along the strip it is seen: the glyphs' centres are a pitch apart
// whatever their outlines do, their length is not. So the growth is the
// part of the residual along that mode that no homography explains: the
// linearised fit of G's 8 entries and the growth together (Jacobian J of
// the fit, mode d), delta = d_perp^T r / |d_perp|^2 with d_perp = d - J
// (J^T J)^-1 J^T d, its sigma s / |d_perp| (s the residual RMS after it).
// `px` is the estimate less deadband_px towards 0 (0 within it), what is
// taken off; `sigma_px` the whole estimate's.
// `moved`: the fit after px is taken off the corners (one Gauss-
// Newton step from `fitted`; the same frame as fitted: floor relative to
// the points' mean). Corners with outline 0 (sampled cells' grid corners,
// glyphs cut by the border) do not grow.
struct Dilation {
  bool ok = false;
  double px = 0, sigma_px = 1e9;
  cv::Matx33d moved;
};
Dilation outline_dilation(const std::vector<cv::Point2f>& floor, const std::vector<cv::Point2f>& image, const std::vector<unsigned char>& outline,
                          const cv::Matx33d& fitted, double deadband_px) {
  Dilation out;
  const std::size_t n = floor.size();
  if (n < 12 || n % 4 != 0 || image.size() != n || outline.size() != n) return out;
  const ScaledFit fit = scaled_fit(floor, fitted);
  if (!fit.ok) return out;
  cv::Matx<double, 8, 8> JtJ = cv::Matx<double, 8, 8>::zeros();
  cv::Matx<double, 8, 1> Jtd = cv::Matx<double, 8, 1>::zeros(), Jtr = cv::Matx<double, 8, 1>::zeros();
  double dtd = 0, dtr = 0, rtr = 0;
  int grown = 0;
  for (std::size_t i = 0; i < n; ++i) {
    double pu, pv, Ju[8], Jv[8];
    homography_point_jacobian(fit.G, (floor[i].x - fit.mx) / kFitScale, (floor[i].y - fit.my) / kFitScale, pu, pv, Ju, Jv);
    const double ru = image[i].x - pu, rv = image[i].y - pv;
    cv::Point2d d[3];
    cv::Point2d di(0, 0);
    if (outline[i] && bias_modes(image, i, 1.0, d)) {
      di = d[2];
      ++grown;
    }
    for (int r = 0; r < 8; ++r) {
      for (int c = r; c < 8; ++c) JtJ(r, c) += Ju[r] * Ju[c] + Jv[r] * Jv[c];  // mirrored below
      Jtd(r) += Ju[r] * di.x + Jv[r] * di.y;
      Jtr(r) += Ju[r] * ru + Jv[r] * rv;
    }
    dtd += di.dot(di);
    dtr += di.x * ru + di.y * rv;
    rtr += ru * ru + rv * rv;
  }
  // Three whole glyphs at least.
  if (grown < 12) return out;
  mirror_upper(JtJ);
  cv::Matx<double, 8, 8> inv;
  if (!invert_normal_matrix(JtJ, inv)) return out;
  const cv::Matx<double, 8, 1> iJtd = inv * Jtd, iJtr = inv * Jtr;
  const double perp2 = dtd - (Jtd.t() * iJtd)(0), num = dtr - (Jtd.t() * iJtr)(0);
  // Unseen where the fit explains the mode (under a thousandth of its size).
  if (!(perp2 > 1e-3 * dtd) || !(dtd > 0)) return out;
  out.px = num / perp2;
  // The residual after both: r^T r - r^T J (J^T J)^-1 J^T r - delta num.
  const double ssr = std::max(0.0, rtr - (Jtr.t() * iJtr)(0) - out.px * num);
  const double s = std::sqrt(std::max(0.05 * 0.05, ssr / std::max(1.0, 2.0 * static_cast<double>(n) - 9)));
  out.sigma_px = s / std::sqrt(perp2);
  // The part over the deadband is taken off; the fit's step for the
  // corners moved by -delta d: (J^T J)^-1 J^T (r - delta d).
  out.px = std::copysign(std::max(0.0, std::abs(out.px) - deadband_px), out.px);
  const cv::Matx<double, 8, 1> dg = iJtr - out.px * iJtd;
  cv::Matx33d G = fit.G;
  for (int k = 0; k < 8; ++k) G(k / 3, k % 3) += dg(k);
  out.moved = G * cv::Matx33d(1 / kFitScale, 0, 0, 0, 1 / kFitScale, 0, 0, 0, 1);
  out.ok = true;
  return out;
}

// The corners with outline set moved inwards by px along their glyph's
// growth mode (outline_dilation), four a glyph.
void take_off_dilation(std::vector<cv::Point2f>& pts, const std::vector<unsigned char>& outline, double px) {
  if (pts.size() != outline.size() || pts.size() % 4 != 0) return;
  std::vector<cv::Point2f> moved = pts;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    cv::Point2d d[3];
    if (outline[i] && bias_modes(pts, i, px, d)) moved[i] = cv::Point2f(static_cast<float>(pts[i].x - d[2].x), static_cast<float>(pts[i].y - d[2].y));
  }
  pts = std::move(moved);
}

// The corners' residual RMS under a fitted floor -> image homography
// (floor relative to floor_mean), in the image's pixels.
double homography_rms_px(const std::vector<cv::Point2f>& floor, const std::vector<cv::Point2f>& image, const cv::Matx33d& image_from_floor,
                         const cv::Point2d& floor_mean) {
  if (floor.empty() || floor.size() != image.size()) return 1e9;
  double ssr = 0;
  for (std::size_t i = 0; i < floor.size(); ++i) {
    const cv::Vec3d q = image_from_floor * cv::Vec3d(floor[i].x - floor_mean.x, floor[i].y - floor_mean.y, 1);
    ssr += std::pow(q[0] / q[2] - image[i].x, 2) + std::pow(q[1] / q[2] - image[i].y, 2);
  }
  return std::sqrt(ssr / static_cast<double>(floor.size()));
}

// The principal point's floor point from the camera's pose (a camera file:
// K and the lens known), with floor_errors_mm's two figures for it. The
// pose has 6 parameters where the free homography has 8: the two it lacks
// are the floor's stretch across the strip against along it and their
// shear, which a straight strip's corners fix only by the glyphs' own width
// and which the outline's systematic error changes. The pose takes the
// scale across from the scale along, which the pitch fixes over the whole
// strip whatever the outlines do: beside a straight tape the point is held
// where the homography extrapolates (a downward camera 900 mm up, 3 px a
// module, 100 mm off the tape: bias 3.34 mm at 0.25 px from the homography,
// 0.004 mm from the pose; Decode.PoseHoldsThePrincipalPointBesideAStraightTape),
// and wherever the lens is known the point is several times more accurate
// (docs/DECISIONS.md). The same linearisation: J over (rvec, tvec) from
// cv::projectPoints, the bias modes' shift A (J^T J)^-1 J^T d, sigma from s^2
// (J^T J)^-1; A, the floor point's derivative, by central differences.
// `raw` are the corners as seen (distorted pixels), four a glyph in module-
// square order; the homography returned maps undistorted pixels (K times
// the normalised point, chain_geometry's `image`) to the floor.
// Where a pose's optical axis meets the floor (z = 0), in the floor
// coordinates the pose is relative to; R, t: camera from floor. False where
// the axis runs parallel to the floor or meets it behind the camera.
bool optical_axis_floor_point(const cv::Matx33d& R, const cv::Vec3d& t, cv::Point2d& out) {
  const cv::Vec3d C = -(R.t() * t), d = R.t() * cv::Vec3d(0, 0, 1);
  if (std::abs(d[2]) < 1e-9) return false;
  const double lambda = -C[2] / d[2];
  if (!(lambda > 0)) return false;  // the axis does not meet the floor ahead
  out = cv::Point2d(C[0] + lambda * d[0], C[1] + lambda * d[1]);
  return true;
}

struct PosePosition {
  cv::Matx33d H;  // undistorted image px -> floor
  FloorErrors errors;
  double rms_px = 1e9;  // the corners' residual RMS under the pose
  cv::Matx33d R;        // the pose: camera from floor, the floor relative to `mean`
  cv::Vec3d t;
  cv::Point2d mean;
  cv::Vec3d rvec;       // R as a Rodrigues vector, and the covariance of (rvec, t)
  cv::Matx66d covariance;
};
std::optional<PosePosition> pose_position(const std::vector<cv::Point2f>& floor, const std::vector<cv::Point2f>& raw, const std::vector<double>& sigma_px,
                                          const Camera& cam, const CornerBias& bias_px) {
  const std::size_t n = floor.size();
  if (n < 8 || n % 4 != 0 || raw.size() != n || sigma_px.size() != n) return std::nullopt;
  double mx = 0, my = 0;
  for (const auto& p : floor) {
    mx += p.x;
    my += p.y;
  }
  mx /= static_cast<double>(n);
  my /= static_cast<double>(n);
  std::vector<cv::Point3f> obj;
  for (const auto& p : floor) obj.emplace_back(static_cast<float>(p.x - mx), static_cast<float>(p.y - my), 0.f);
  const cv::Matx33d K(cam.fx, 0, cam.cx, 0, cam.fy, cam.cy, 0, 0, 1);
  const cv::Mat D(1, 5, CV_64F, const_cast<double*>(cam.dist.data()));
  cv::Vec3d rvec, tvec;
  cv::Matx66d pose_cov;
  const std::vector<std::array<cv::Point2d, 3>> modes = corner_bias_modes(raw, bias_px);
  if (!camera_pose_weighted(obj, raw, sigma_px, K, D, rvec, tvec, &pose_cov, &modes)) return std::nullopt;
  // The optical axis' floor point (relative to the mean) for a pose.
  auto axis_point = [](const cv::Vec3d& r, const cv::Vec3d& t, cv::Point2d& out) {
    cv::Matx33d R;
    cv::Rodrigues(r, R);
    return optical_axis_floor_point(R, t, out);
  };
  if (cv::Point2d at; !axis_point(rvec, tvec, at)) return std::nullopt;  // the position itself comes from H below
  cv::Matx<double, 2, 6> A;
  for (int k = 0; k < 6; ++k) {
    const double h = k < 3 ? 1e-6 : 1e-4 * std::max(1.0, cv::norm(tvec));
    cv::Vec3d r1 = rvec, r2 = rvec, t1 = tvec, t2 = tvec;
    if (k < 3) {
      r1[k] += h;
      r2[k] -= h;
    } else {
      t1[k - 3] += h;
      t2[k - 3] -= h;
    }
    cv::Point2d a, b;
    if (!axis_point(r1, t1, a) || !axis_point(r2, t2, b)) return std::nullopt;
    A(0, k) = (a.x - b.x) / (2 * h);
    A(1, k) = (a.y - b.y) / (2 * h);
  }
  std::vector<cv::Point3d> obj_d(obj.begin(), obj.end());
  std::vector<cv::Point2d> proj;
  cv::Mat J;
  cv::projectPoints(obj_d, rvec, tvec, K, D, proj, J);
  cv::Matx66d JtJ = cv::Matx66d::zeros();
  cv::Matx<double, 6, 3> Jtd = cv::Matx<double, 6, 3>::zeros();
  double ssr = 0;
  for (std::size_t i = 0; i < n; ++i) {
    cv::Point2d d[3];
    if (!bias_modes(raw, i, bias_px, d)) return std::nullopt;
    ssr += std::pow(proj[i].x - raw[i].x, 2) + std::pow(proj[i].y - raw[i].y, 2);
    const double* ju = J.ptr<double>(static_cast<int>(2 * i));
    const double* jv = J.ptr<double>(static_cast<int>(2 * i + 1));
    for (int r = 0; r < 6; ++r)
      for (int c = r; c < 6; ++c) JtJ(r, c) += ju[r] * ju[c] + jv[r] * jv[c];  // mirrored below
    for (int r = 0; r < 6; ++r)
      for (int m = 0; m < 3; ++m) Jtd(r, m) += ju[r] * d[m].x + jv[r] * d[m].y;
  }
  mirror_upper(JtJ);
  cv::Matx66d inv;
  if (!invert_normal_matrix(JtJ, inv)) return std::nullopt;
  PosePosition out;
  out.rms_px = std::sqrt(ssr / static_cast<double>(n));
  const double s2 = std::max(0.05 * 0.05, ssr / std::max<double>(1, 2.0 * static_cast<double>(n) - 6));
  const cv::Matx22d Sp = A * (inv * s2) * A.t();
  const double tr = Sp(0, 0) + Sp(1, 1), det = Sp(0, 0) * Sp(1, 1) - Sp(0, 1) * Sp(1, 0);
  out.errors.sigma_mm = std::sqrt(std::max(0.0, 0.5 * tr + std::sqrt(std::max(0.0, 0.25 * tr * tr - det))));
  const cv::Matx<double, 2, 3> shift = A * (inv * Jtd);
  double worst = 0;
  for (int m = 0; m < 3; ++m) worst = std::max(worst, std::hypot(shift(0, m), shift(1, m)));
  out.errors.bias_mm = worst;
  // K [r1 r2 t]: the floor (relative to the mean) -> undistorted pixels.
  cv::Matx33d R;
  cv::Rodrigues(rvec, R);
  const cv::Matx33d P = K * cv::Matx33d(R(0, 0), R(0, 1), tvec[0], R(1, 0), R(1, 1), tvec[1], R(2, 0), R(2, 1), tvec[2]);
  if (std::abs(cv::determinant(P)) < 1e-300) return std::nullopt;
  out.H = cv::Matx33d(1, 0, mx, 0, 1, my, 0, 0, 1) * P.inv();
  out.R = R;
  out.t = tvec;
  out.mean = {mx, my};
  out.rvec = rvec;
  out.covariance = pose_cov;
  return out;
}

// Without a camera file, the principal point's floor point from a pinhole
// pose all the same: the principal point at the image centre, square
// pixels, and f and the lens unknown, so the pose is fitted at each f of a
// geometric sweep over [min_f, max_f] times the frame's width (a 118-degree
// to a 19-degree lens across) and, at each, with the radial distortion
// that moves the frame's corner by each of `distortions`
// (nominal_pose_distortions, or none where the lens was fitted from the
// tape and taken off the corners: lens_estimate.cc) (a
// barrel lens -8 and -4 %, none, a pincushion +4 %). Neither is
// observable in most frames (a downward view shows no perspective to tell
// f by), but they need not be: beside a straight strip the pose takes the
// scale across from the pitch along at every f, where the free homography
// has only the glyphs' width, and the position is used only where it does
// not depend on them: the floor points of all the tries whose fit is
// within pose_position_max_rms_ratio times the best one's (+ 0.1 px), and
// of the best one's Huber refit by pose_position, lie within a spread of
// the best one's, and that spread joins the refit's bias figure, which the
// guard tests. Nothing where the pose's tilt (the optical axis from the
// floor's normal, at the best f without distortion) is over
// nominal_pose_max_tilt_deg: no downward view.

// One try of the sweep: the pose at a given f and k1 by Gauss-Newton on the
// corners' reprojection, each weighted by its expected error, with the
// Jacobian written out for this model (pinhole, radial k1 only, the floor's
// z = 0), started from `R`, `t`; the floor relative to `mean`. Returns the
// corners' residual RMS (px), or a negative number where the fit fails.
// Plain least squares: a wrong model's residuals are pixels, beyond a
// Huber weight's knee, and reweighting them converged a step in two; the
// best try is fitted again by pose_position (Huber) for its figures. Each
// try costs tens of microseconds where cv::solvePnP and cv::projectPoints
// cost 0.4 ms, and the sweep makes 20 (five f, four distortions).
double fit_planar_pose(const std::vector<cv::Point2f>& floor, const std::vector<cv::Point2f>& raw, const std::vector<double>& sigma_px, const cv::Point2d& mean,
                       double f, double k1, double cx, double cy, cv::Matx33d& R, cv::Vec3d& t) {
  const std::size_t n = floor.size();
  double rms = -1;
  for (int it = 0; it < 12; ++it) {
    cv::Matx66d A = cv::Matx66d::zeros();
    cv::Vec6d b = cv::Vec6d::all(0);
    double ssr = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const cv::Vec3d P(floor[i].x - mean.x, floor[i].y - mean.y, 0), RP = R * P, c = RP + t;
      if (!(c[2] > 1e-9)) return -1;
      const double x = c[0] / c[2], y = c[1] / c[2], r2 = x * x + y * y, g = 1 + k1 * r2;
      const double eu = f * x * g + cx - raw[i].x, ev = f * y * g + cy - raw[i].y;
      ssr += eu * eu + ev * ev;
      // d(u, v)/d(x, y), then d(x, y)/dc, dc/d(omega) = -[RP]x, dc/dt = I.
      const double dux = f * (g + 2 * k1 * x * x), duy = f * 2 * k1 * x * y, dvx = duy, dvy = f * (g + 2 * k1 * y * y);
      const double iz = 1 / c[2];
      const cv::Vec3d dxdc(iz, 0, -x * iz), dydc(0, iz, -y * iz);
      const cv::Vec3d dudc = dux * dxdc + duy * dydc, dvdc = dvx * dxdc + dvy * dydc;
      double ju[6], jv[6];
      // (d/dc) . (omega x RP) = omega . (RP x d/dc)
      const cv::Vec3d wu = RP.cross(dudc), wv = RP.cross(dvdc);
      for (int k = 0; k < 3; ++k) {
        ju[k] = wu[k];
        jv[k] = wv[k];
        ju[k + 3] = dudc[k];
        jv[k + 3] = dvdc[k];
      }
      const double w = 1 / (sigma_px[i] * sigma_px[i]);
      for (int a = 0; a < 6; ++a) {
        b[a] += w * (ju[a] * eu + jv[a] * ev);
        for (int k = 0; k < 6; ++k) A(a, k) += w * (ju[a] * ju[k] + jv[a] * jv[k]);
      }
    }
    rms = std::sqrt(ssr / static_cast<double>(n));
    cv::Vec6d d;
    if (!cv::solve(A, -b, d, cv::DECOMP_CHOLESKY)) return -1;
    cv::Matx33d dR;
    cv::Rodrigues(cv::Vec3d(d[0], d[1], d[2]), dR);
    R = dR * R;
    t += cv::Vec3d(d[3], d[4], d[5]);
    // Converged: the step moves no corner by more than some 0.01 px.
    if (std::abs(d[0]) + std::abs(d[1]) + std::abs(d[2]) < 1e-2 / f && std::abs(d[3]) + std::abs(d[4]) + std::abs(d[5]) < 1e-2 / f * t[2]) break;
  }
  return std::isfinite(rms) ? rms : -1;
}

std::optional<PosePosition> nominal_pose_position(const std::vector<cv::Point2f>& floor, const std::vector<cv::Point2f>& raw, const std::vector<double>& sigma_px,
                                                 const cv::Matx33d& image_from_floor, const cv::Point2d& fitted_mean, int width, int height, double cx,
                                                 double cy, const CornerBias& bias_px, const DecodeOptions& o, const std::vector<double>& distortions) {
  const std::size_t n = floor.size();
  if (n < 8 || raw.size() != n || sigma_px.size() != n) return std::nullopt;
  cv::Point2d mean(0, 0);
  for (const auto& p : floor) mean += cv::Point2d(p.x, p.y);
  mean *= 1.0 / static_cast<double>(n);
  struct Try {
    double f, d, rms;
    cv::Matx33d R;
    cv::Vec3d t;
    cv::Point2d at;
  };
  std::vector<Try> tries;
  // k1 r^2 = d at the frame's corner, r = half diagonal / f (normalised).
  const double half_diagonal_px = 0.5 * std::hypot(width, height);
  auto k1_of = [&](double f, double d) { return d / std::pow(half_diagonal_px / f, 2); };
  auto attempt = [&](double f, double d, cv::Matx33d R, cv::Vec3d t) {
    const double rms = fit_planar_pose(floor, raw, sigma_px, mean, f, k1_of(f, d), cx, cy, R, t);
    cv::Point2d at;
    if (rms >= 0 && optical_axis_floor_point(R, t, at)) tries.push_back({f, d, rms, R, t, at + mean});
  };
  // The chain's homography (floor relative to fitted_mean -> pixels) as
  // floor relative to mean -> pixels relative to the principal point.
  const cv::Matx33d from_mean = cv::Matx33d(1, 0, -cx, 0, 1, -cy, 0, 0, 1) * image_from_floor *
                                cv::Matx33d(1, 0, mean.x - fitted_mean.x, 0, 1, mean.y - fitted_mean.y, 0, 0, 1);
  const int steps = o.nominal_pose_steps;
  std::vector<double> fs;
  for (int k = 0; k < steps; ++k) fs.push_back(width * o.nominal_pose_min_f * std::pow(o.nominal_pose_max_f / o.nominal_pose_min_f, k / (steps - 1.0)));
  for (const double f : fs) {
    cv::Matx33d R;
    cv::Vec3d t;
    if (pose_from_homography(from_mean, f, R, t)) attempt(f, 0, R, t);
  }
  if (tries.empty()) return std::nullopt;
  auto best = [&] {
    std::size_t b = 0;
    for (std::size_t i = 1; i < tries.size(); ++i)
      if (tries[i].rms < tries[b].rms) b = i;
    return b;
  };
  {
    // R: camera from floor; the optical axis (camera z) in the floor's frame.
    const cv::Vec3d axis = tries[best()].R.t() * cv::Vec3d(0, 0, 1);
    if (std::acos(std::min(1.0, std::abs(axis[2]))) * 180 / CV_PI > o.nominal_pose_max_tilt_deg) return std::nullopt;  // not a downward view
  }
  const std::size_t undistorted = tries.size();
  for (const double d : distortions)
    if (d != 0)
      for (std::size_t i = 0; i < undistorted; ++i) attempt(tries[i].f, d, tries[i].R, tries[i].t);  // started from the same f's undistorted pose
  const std::size_t b = best();
  double spread_mm = 0;
  for (const Try& t : tries)
    if (t.rms <= o.pose_position_max_rms_ratio * tries[b].rms + 0.1) spread_mm = std::max(spread_mm, cv::norm(t.at - tries[b].at));
  // The best try's figures (sigma, bias) by pose_position's linearisation.
  Camera cam;
  cam.width = width;
  cam.height = height;
  cam.fx = cam.fy = tries[b].f;
  cam.cx = cx;
  cam.cy = cy;
  cam.dist[0] = k1_of(tries[b].f, tries[b].d);
  auto out = pose_position(floor, raw, sigma_px, cam, bias_px);
  if (!out) return std::nullopt;
  const cv::Vec3d q = out->H * cv::Vec3d(cx, cy, 1);
  spread_mm = std::max(spread_mm, cv::norm(cv::Point2d(q[0] / q[2], q[1] / q[2]) - tries[b].at));  // the two fits of one model agree
  out->errors.bias_mm = std::max(out->errors.bias_mm, spread_mm);
  return out;
}

}  // namespace

static int route_index_of(const gen::Layout& layout, const std::string& id) {
  for (std::size_t r = 0; r < layout.routes.size(); ++r)
    if (layout.routes[r].id == id) return static_cast<int>(r);
  return -1;
}

struct Decoder::Impl {
  gen::Layout layout;
  std::optional<Camera> camera;
  DecodeOptions options;
  const GlyphTemplate* tmpl = nullptr;
  std::unique_ptr<WindowMatcher> matcher;
  std::unique_ptr<PlaceIndex> places;  // a tape beside another (tape_context.cc)
  thesis::ThesisContext thesis;  // --pipeline thesis
};

bool frame_grey(const cv::Mat& image, cv::Mat& grey) {
  cv::Mat g8 = image;
  if (image.depth() == CV_16U) image.convertTo(g8, CV_8U, 255.0 / 65535.0);
  else if (image.depth() == CV_16S) image.convertTo(g8, CV_8U, 255.0 / 32767.0);
  else if (image.depth() == CV_32F || image.depth() == CV_64F) {
    double lo = 0, hi = 0;
    cv::minMaxLoc(image.reshape(1), &lo, &hi);
    image.convertTo(g8, CV_8U, hi <= 1.0 ? 255.0 : 1.0);
  } else if (image.depth() != CV_8U) image.convertTo(g8, CV_8U);
  switch (g8.channels()) {
    case 1: grey = g8; return true;
    case 2: cv::extractChannel(g8, grey, 0); return true;
    case 3: cv::cvtColor(g8, grey, cv::COLOR_BGR2GRAY); return true;
    case 4: cv::cvtColor(g8, grey, cv::COLOR_BGRA2GRAY); return true;
    default: return false;
  }
}

// The camera block's sigmas from the covariance of a pose's (rvec, tvec)
// (camera_pose_weighted, self_calibrate): carried by central differences
// to the camera's turn, the small rotation R(rvec + d) R(rvec)^T (its
// Jacobian in rvec is not the identity far from rvec = 0, and a camera
// looking down is near a half turn), and to its centre C = -R^T t (the
// same in any floor origin). Gives the largest standard deviation over the
// turn's axes and over the centre's floor directions, and the height's.
namespace {
void set_pose_sigmas(const cv::Vec3d& rvec, const cv::Vec3d& tvec, const cv::Matx66d& cov, Fix::CameraPoseOut& out) {
  cv::Matx33d R0;
  cv::Rodrigues(rvec, R0);
  cv::Matx66d J;  // rows: the turn (3), the centre (3); columns: rvec, tvec
  for (int k = 0; k < 6; ++k) {
    const double h = k < 3 ? 1e-6 : 1e-4 * std::max(1.0, cv::norm(tvec));
    cv::Vec3d turn[2], centre[2];
    for (int side = 0; side < 2; ++side) {
      cv::Vec3d r = rvec, t = tvec;
      (k < 3 ? r[k] : t[k - 3]) += side == 0 ? h : -h;
      cv::Matx33d R;
      cv::Rodrigues(r, R);
      // The small turn's vector from the skew part of R R0^T (cv::Rodrigues
      // returns 0 for turns under 1e-5 rad).
      const cv::Matx33d D = R * R0.t();
      turn[side] = cv::Vec3d(D(2, 1) - D(1, 2), D(0, 2) - D(2, 0), D(1, 0) - D(0, 1)) * 0.5;
      centre[side] = -(R.t() * t);
    }
    for (int m = 0; m < 3; ++m) {
      J(m, k) = (turn[0][m] - turn[1][m]) / (2 * h);
      J(3 + m, k) = (centre[0][m] - centre[1][m]) / (2 * h);
    }
  }
  const cv::Matx66d S = J * cov * J.t();
  cv::Matx33d St;
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) St(a, b) = S(a, b);
  cv::Vec3d ev;
  cv::eigen(St, ev);
  out.rotation_sigma_deg = std::sqrt(std::max(0.0, ev[0])) * 180 / std::numbers::pi;
  // The centre's floor block (plant x, y: the floor frame's first two axes).
  const double a = S(3, 3), b = S(3, 4), d = S(4, 4), tr = a + d, det = a * d - b * b;
  out.nadir_sigma_mm = std::sqrt(std::max(0.0, 0.5 * tr + std::sqrt(std::max(0.0, 0.25 * tr * tr - det))));
  out.height_sigma_mm = std::sqrt(std::max(0.0, S(5, 5)));
}
// The same for a pose given as R (the covariance still over its Rodrigues vector).
void set_pose_sigmas(const cv::Matx33d& R, const cv::Vec3d& tvec, const cv::Matx66d& cov, Fix::CameraPoseOut& out) {
  cv::Vec3d rvec;
  cv::Rodrigues(R, rvec);
  set_pose_sigmas(rvec, tvec, cov, out);
}
}  // namespace

// A camera pose (camera from floor: rotation R, translation t, the floor
// relative to the fix) as SPEC §4's camera fields: the nadir in track
// coordinates, the height, and yaw, pitch and roll relative to the track.
namespace {
std::optional<Fix::CameraPoseOut> track_camera_pose(const cv::Matx33d& R, const cv::Vec3d& tvec, const Fix& fix, const gen::RouteLayout& route) {
  const cv::Vec3d C = -(R.t() * tvec);
  // The floor frame is the plant's (x, y on the floor, z up), shifted to the fix.
  double Rp[3][3], Cp[3] = {fix.x_mm + C[0], fix.y_mm + C[1], C[2]};
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) Rp[a][b] = R(a, b);
  const CameraPose pose = reported_pose(Rp, Cp);  // SPEC §4's angles (near nadir: by the image's up direction)
  Fix::CameraPoseOut cp;
  cp.x_mm = pose.x_mm;
  cp.y_mm = pose.y_mm;
  cp.height_mm = pose.z_mm;
  if (!(cp.height_mm > 0)) return std::nullopt;
  const gen::TrackPoint nad = route.geometry.track_coordinates(cp.x_mm, cp.y_mm);  // before the tape's start: s < 0
  cp.s_mm = nad.s_mm;
  cp.lateral_mm = nad.lateral_mm;
  cp.yaw_deg = gen::wrap_deg(pose.heading_deg - gen::deg(route.geometry.pose_at(nad.s_mm).heading_rad));
  cp.pitch_deg = pose.pitch_deg;
  cp.roll_deg = pose.roll_deg;
  return cp;
}
}  // namespace

// The weight of a detected glyph's corner in the camera pose, as the
// standard deviation expected of it: 0.15 px (3.5 px / module)^2 below
// 3.5 px modules, twice that for the outline's corners where a side was not
// found again (their bias is 0.1-0.3 px), thirty times for a glyph cut by
// the image border (2-3 px off there; it stays in the position's
// homography, whose strip would be shorter without it). Chosen by the pose
// it gives (bench/selfcal_suite, calibrated, clean, yaw +-10 degrees: yaw
// RMS 0.034-0.035 degrees; 0.046-0.048 with equal weights, 0.037-0.038 with
// (3.5 / module)^1 and without the border factor). The refined corners' own
// error is nearly flat over module size (bench/corner_bias: 0.11-0.15 px
// from 1.5 to 4 px modules): a small glyph's four corners err together.
namespace {
double corner_sigma_px(const GlyphRead& g) {
  const double r = 3.5 / std::max(g.module_px, 0.5);
  return 0.15 * std::max(1.0, r * r) * (g.fine ? 1 : 2) * (g.clipped ? 30 : 1);
}
}  // namespace

// Image corners of a chain's glyphs (undistorted with a camera; as read, for
// PnP) and the floor (plant) coordinates of the same corners, unfitted
// (match_geometry fits the image -> floor homography through all of them,
// with the other tape's where there is one). Glyphs at omitted indices are
// left out.
Decoder::ChainGeometry Decoder::chain_geometry(const std::vector<GlyphRead>& glyphs, const Chain& chain, const WindowMatch& match, bool with_sampled) const {
  const gen::Layout& layout = impl_->layout;
  const gen::RouteLayout& route = layout.routes[static_cast<std::size_t>(match.route)];
  const int span = chain.offset.back() + 1;
  ChainGeometry cg;
  for (std::size_t k = 0; k < chain.glyph.size(); ++k) {
    const GlyphRead& g = glyphs[static_cast<std::size_t>(chain.glyph[k])];
    const int p = match.reversed ? span - 1 - chain.offset[k] : chain.offset[k];
    const std::uint64_t index = match.first_index + static_cast<std::uint64_t>(p);
    // Sampled cells' corners are the prediction moved by the grid's
    // alignment (to a quarter module): only where asked (with_sampled), and
    // not where the read is unsure or the image border cuts the cell.
    if (route.is_omitted(index) || (g.sampled && (!with_sampled || g.confidence < impl_->options.min_confidence || g.clipped || g.far_piece))) continue;
    // A cell blurred over position_cell_max_blur_modules of its modules is
    // read, but its grid is not aligned well enough to place the tape.
    if (g.sampled && impl_->options.position_cell_max_blur_modules > 0 && g.blur_modules > impl_->options.position_cell_max_blur_modules) continue;
    const auto floor = glyph_floor_corners(layout, route, index, impl_->tmpl->modules);
    const double sigma_px = corner_sigma_px(g);
    for (int c = 0; c < 4; ++c) {
      const int ci = match.reversed ? (c + 2) % 4 : c;
      if (c == 0) cg.index.push_back(index);
      cg.sigma_px.push_back(sigma_px);
      cg.outline.push_back(!g.sampled && !g.clipped);
      cg.floor.emplace_back(static_cast<float>(floor[static_cast<std::size_t>(c)].x), static_cast<float>(floor[static_cast<std::size_t>(c)].y));
      cv::Point2d ip = (g.fine ? g.fine_corners : g.corners)[static_cast<std::size_t>(ci)];
      cg.raw.emplace_back(ip);
      if (impl_->camera) {
        double xn, yn;
        impl_->camera->normalized_from_pixel(ip.x, ip.y, xn, yn);
        ip = cv::Point2d(impl_->camera->fx * xn + impl_->camera->cx, impl_->camera->fy * yn + impl_->camera->cy);
      }
      cg.image.emplace_back(ip);
    }
  }
  cg.own_glyphs = cg.index.size();
  return cg;
}

// Fitted floor -> image, where the corner errors are (a far glyph's
// half-pixel error is many millimetres on the floor: fitting image ->
// floor would let the far glyphs pull the fit), then inverted.
// Floor points relative to their mean (plant coordinates reach tens of
// metres; float precision and conditioning).
// With correct_outline_dilation, the outlines' common growth
// (outline_dilation) is then taken off the corners and the fit moved with
// them.
void Decoder::fit_geometry(ChainGeometry& cg, const DecodeOptions& o) {
  cg.H = cv::Mat();
  cg.dilation_px = 0;
  cg.image_seen.clear();
  if (cg.image.size() >= 4) {
    double mx = 0, my = 0;
    for (const auto& p : cg.floor) {
      mx += p.x;
      my += p.y;
    }
    mx /= static_cast<double>(cg.floor.size());
    my /= static_cast<double>(cg.floor.size());
    std::vector<cv::Point2d> f, im;
    for (const auto& p : cg.floor) f.emplace_back(p.x - mx, p.y - my);
    for (const auto& p : cg.image) im.emplace_back(p.x, p.y);
    cv::Matx33d G;
    if (fit_homography(f.data(), im.data(), f.size(), G) && std::abs(cv::determinant(G)) > 1e-300) {
      if (o.correct_outline_dilation) {
        const Dilation dl = outline_dilation(cg.floor, cg.image, cg.outline, G, o.dilation_deadband_px);
        if (dl.ok && std::abs(dl.px) <= o.max_outline_dilation_px && dl.sigma_px <= o.max_dilation_sigma_px &&
            std::abs(cv::determinant(dl.moved)) > 1e-300) {
          cg.image_seen = cg.image;
          cg.image_from_floor_seen = G;
          take_off_dilation(cg.image, cg.outline, dl.px);
          take_off_dilation(cg.raw, cg.outline, dl.px);
          G = dl.moved;
          cg.dilation_px = dl.px;
        }
      }
      cg.H = cv::Mat(cv::Matx33d(1, 0, mx, 0, 1, my, 0, 0, 1) * G.inv());
      cg.image_from_floor = G;
      cg.floor_mean = {mx, my};
    }
  }
}

// A chain's geometry, with the glyphs of the other tape it was read beside
// (match_context) where there is one: two tapes span the floor across as
// well as along, so the principal point's floor point is no longer an
// extrapolation across one narrow strip. Fitted once, over both tapes'
// corners (their outlines' growth is one estimate).
Decoder::ChainGeometry Decoder::match_geometry(const std::vector<GlyphRead>& glyphs, const std::vector<Chain>& chains, std::size_t c,
                                               const WindowMatch& match, bool with_sampled) const {
  ChainGeometry cg = chain_geometry(glyphs, chains[c], match, with_sampled);
  if (match.beside_chain < 0 || static_cast<std::size_t>(match.beside_chain) >= chains.size()) {
    fit_geometry(cg, impl_->options);
    return cg;
  }
  WindowMatch mb;
  mb.route = match.beside_route;
  mb.first_index = match.beside_first;
  mb.reversed = match.beside_reversed;
  const ChainGeometry b = chain_geometry(glyphs, chains[static_cast<std::size_t>(match.beside_chain)], mb, with_sampled);
  cg.image.insert(cg.image.end(), b.image.begin(), b.image.end());
  cg.floor.insert(cg.floor.end(), b.floor.begin(), b.floor.end());
  cg.raw.insert(cg.raw.end(), b.raw.begin(), b.raw.end());
  cg.index.insert(cg.index.end(), b.index.begin(), b.index.end());
  cg.sigma_px.insert(cg.sigma_px.end(), b.sigma_px.begin(), b.sigma_px.end());
  cg.outline.insert(cg.outline.end(), b.outline.begin(), b.outline.end());
  fit_geometry(cg, impl_->options);
  return cg;
}

Decoder::Decoder(const gen::Layout& layout, std::optional<Camera> camera, DecodeOptions options) : impl_(std::make_unique<Impl>()) {
  options.check();
  impl_->layout = layout;
  impl_->camera = std::move(camera);
  impl_->options = options;
  impl_->tmpl = &glyph_template(layout.tape.template_name);
  impl_->matcher = std::make_unique<WindowMatcher>(impl_->layout, impl_->options);
  if (impl_->options.tape_context)
    impl_->places = std::make_unique<PlaceIndex>(impl_->layout, impl_->options.context_radius_pitches * impl_->layout.tape.pitch_mm());
  thesis::ThesisContext& tc = impl_->thesis;
  tc.tmpl = impl_->tmpl;
  tc.models = thesis::build_models(*impl_->tmpl);
  tc.camera = impl_->camera ? &*impl_->camera : nullptr;
  tc.pitch_mm = impl_->layout.tape.pitch_mm();
  tc.module_mm = impl_->layout.tape.module_mm;
  tc.order = impl_->layout.order;
}

Decoder::~Decoder() = default;

const gen::Layout& Decoder::layout() const { return impl_->layout; }

CellRead Decoder::read_cell(const cv::Mat& grey, const std::array<cv::Point2d, 4>& corners, double min_contrast, int max_shift_quarters) const {
  return read_cell_at(grey, corners, *impl_->tmpl, {min_contrast, max_shift_quarters, false, -1, 1});
}

Fix Decoder::decode(const cv::Mat& image) const {
  Fix f = decode_impl(image, nullptr);
  add_marker(image, f, std::nullopt);
  return f;
}

void Decoder::reread_marker(const cv::Mat& image, Fix& fix, double f_px) const {
  if (fix.marker || impl_->camera) return;
  add_marker(image, fix, f_px);
  if (fix.marker) fix.marker->focal_source = "running";
}

void Decoder::add_marker(const cv::Mat& image, Fix& fix, std::optional<double> focal_hint) const {
  const DecodeOptions& o = impl_->options;
  if (!o.read_markers || impl_->layout.markers.empty() || image.empty() || image.cols > o.max_image_side || image.rows > o.max_image_side) return;
  if (fix.status == "fix") {
    bool near = false;
    for (const auto& m : impl_->layout.markers) near |= std::hypot(m.x_mm - fix.x_mm, m.y_mm - fix.y_mm) < o.marker_range_mm;
    if (!near) return;
  }
  const auto t0 = std::chrono::steady_clock::now();
  cv::Mat grey;
  if (!frame_grey(image, grey)) return;
  std::optional<double> hint = focal_hint;
  if (!hint && fix.camera && fix.camera->self_calibrated) hint = fix.camera->focal_px;
  fix.marker = read_marker(grey, impl_->layout.markers, impl_->camera, hint, o.markers);
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  fix.stage_ms.emplace_back("markers", ms);
  fix.time_ms += ms;
}

Fix Decoder::decode_near(const cv::Mat& image, const Prior& prior) const {
  const int r = route_index_of(impl_->layout, prior.route);
  if (r < 0) {
    Fix f;
    f.reason = "no route '" + prior.route + "' in the layout";
    return f;
  }
  Fix f = decode_impl(image, &prior);
  add_marker(image, f, std::nullopt);
  return f;
}

Fix Decoder::decode_impl(const cv::Mat& image, const Prior* prior) const {
  const auto t0 = std::chrono::steady_clock::now();
  Fix fix;
  auto t_lap = t0;
  // Per-stage wall time (Fix::stage_ms), summed over both polarity passes.
  auto lap = [&](const char* stage) {
    const auto now = std::chrono::steady_clock::now();
    const double ms = std::chrono::duration<double, std::milli>(now - t_lap).count();
    t_lap = now;
    for (auto& [name, t] : fix.stage_ms)
      if (name == stage) {
        t += ms;
        return;
      }
    fix.stage_ms.emplace_back(stage, ms);
  };
  cv::Mat grey;
  auto done = [&]() {
    fix.time_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    // The overlay after the clock stops (the stages' pictures before it are
    // timed as the stage "debug"), over the frame as given where it is 8-bit
    // grey or colour, else over its grey.
    if (impl_->options.debug && !grey.empty()) {
      const bool as_given = image.depth() == CV_8U && (image.channels() == 1 || image.channels() == 3);
      fix.debug_images.emplace_back("fix", debug_overlay(as_given ? image : grey, fix));
    }
    return fix;
  };
  const DecodeOptions& o = impl_->options;
  const gen::Layout& layout = impl_->layout;
  if (image.empty() || image.cols < 16 || image.rows < 16) {
    fix.reason = "empty or tiny image (" + std::to_string(image.cols) + "x" + std::to_string(image.rows) + ")";
    return done();
  }
  if (image.cols > o.max_image_side || image.rows > o.max_image_side) {
    fix.reason = "image " + std::to_string(image.cols) + "x" + std::to_string(image.rows) + " exceeds the limit of " +
                 std::to_string(o.max_image_side) + " px a side";
    return done();
  }
  if (!frame_grey(image, grey)) {
    fix.reason = "image with " + std::to_string(image.channels()) + " channels (grey, grey and alpha, colour or colour and alpha expected)";
    return done();
  }

  // Dark-on-light first (or the layout's polarity), then the other one.
  const bool light_first = layout.tape.polarity == "light-on-dark";
  std::vector<GlyphRead> glyphs;
  std::vector<Chain> chains;
  cv::Mat read_grey;  // the image the glyphs were detected in (inverted for light-on-dark)
  DetectSeen detect_seen;  // DecodeOptions::debug: what detection saw in the pass kept
  thesis::ThesisSeen thesis_seen;  // ... and the thesis' steps
  std::vector<WindowMatch> thesis_matches;  // --pipeline thesis: its windows, located
  const bool thesis = o.pipeline == "thesis";
  if (thesis) fix.pipeline = "thesis";
  std::string thesis_reason;
  for (int pass = 0; thesis && pass < (o.both_polarities ? 2 : 1); ++pass) {
    const bool dark_objects = (pass == 1) == light_first;  // the ink is the thesis' "object"
    lap("grey");
    thesis::ThesisSeen pass_seen;
    thesis::ThesisRead tr = thesis::read_thesis(grey, dark_objects, impl_->thesis, o.thesis, lap, o.debug ? &pass_seen : nullptr);
    if (pass == 0 || tr.glyphs.size() > glyphs.size()) {
      thesis_seen = std::move(pass_seen);
      glyphs = std::move(tr.glyphs);
      chains = std::move(tr.windows);
      thesis_matches.clear();
      for (std::size_t c = 0; c < chains.size(); ++c) thesis_matches.push_back(impl_->matcher->locate_window(glyphs, chains[c], tr.reversed[c]));
      thesis_reason = tr.reason;
    }
    lap("window");
    if (!chains.empty()) break;
  }
  for (int pass = 0; !thesis && pass < (o.both_polarities ? 2 : 1); ++pass) {
    const bool invert = (pass == 1) != light_first;
    cv::Mat g;  // a new buffer: the caller's image stays untouched
    if (invert) cv::bitwise_not(grey, g);
    else g = grey;
    lap("grey");
    DetectSeen pass_seen;
    std::vector<GlyphRead> gl = detect_glyphs(g, *impl_->tmpl, o, layout.order, o.debug ? &pass_seen : nullptr);
    lap("detect");
    std::vector<Chain> ch = chain_glyphs(gl, *impl_->tmpl);
    lap("chain");
    fill_chains(g, gl, ch, *impl_->tmpl, o, impl_->matcher->foreign_min_reads(o.fill_enough_foreign_match) + o.fill_match_margin_reads);
    lap("fill");
    const std::size_t have = chains.empty() ? 0 : chains.front().glyph.size();
    if (pass == 0 || (!ch.empty() && ch.front().glyph.size() > have)) {
      glyphs = std::move(gl);
      chains = std::move(ch);
      read_grey = g;
      detect_seen = std::move(pass_seen);
    }
    // A chain of n glyphs in the layout's polarity: the tape is there as printed;
    // the other polarity (a tape printed inverted) is not tried.
    if (!chains.empty() && static_cast<int>(chains.front().glyph.size()) >= layout.order) break;
  }
  if (o.debug) {
    if (thesis) add_thesis_pictures(grey, thesis_seen, fix.debug_images);
    else add_detect_pictures(grey, detect_seen, fix.debug_images);
    add_glyph_pictures(grey, glyphs, chains, o.min_confidence, fix.debug_images);
    lap("debug");
  }
  if (glyphs.empty()) {
    fix.reason = thesis && !thesis_reason.empty() ? thesis_reason : "no glyphs found";
    return done();
  }
  // Cells read at their predicted place get the frame's blur along the
  // tape in their own modules, which acceptance_class weighs, and those
  // past blur_erase_modules are erasures (blur_measure.cc). The blur is
  // measured in pixels on the largest glyphs and taken as the same on the
  // far cells: so it is in the sweep's views, and a real forward motion
  // blurs far cells by fewer pixels, so their reads are demoted sooner than
  // they need be, never later. Not measured for cells cut by the image
  // border alone (most frames of a head have one or two, and their class
  // is the scratch's already). The same figure keeps the cells blurred
  // most out of the position's fit (position_cell_max_blur_modules) and
  // tells the corners' refinement where edges stay in place.
  double edge_across_px = -1;  // the optics' edge width where the blur was measured (CornerBias)
  auto measure_blur = [&] {
    const TapeBlur blur = measure_tape_blur(read_grey, glyphs, *impl_->tmpl);
    fix.motion_blur_px = blur.measured ? blur.along_px : -1;
    edge_across_px = blur.measured ? blur.edge_across_px : -1;
    return blur;
  };
  if (!thesis && (o.blur_weak_modules > 0 || o.position_cell_max_blur_modules > 0 || o.refine_for_blur) &&
      std::any_of(glyphs.begin(), glyphs.end(), [](const GlyphRead& g) { return g.sampled && !g.clipped && g.confidence > 0; })) {
    const TapeBlur blur = measure_blur();
    if (blur.measured)
      for (GlyphRead& g : glyphs)
        if (g.sampled && g.module_px > 0) {
          g.blur_modules = blur.along_px / g.module_px;
          if (o.blur_weak_modules > 0 && g.blur_modules > o.blur_erase_modules) g.confidence = 0;
        }
  }
  lap("blur");
  if (thesis && chains.empty()) {
    fix.glyphs = glyphs;
    fix.reason = thesis_reason;
    return done();
  }
  // Match every chain; the fix is on the tape nearest the principal point:
  // for each accepted chain, the principal point's floor position through
  // the homography of that chain's glyph corners, and its distance to the route.
  const double cx = impl_->camera ? impl_->camera->cx : (grey.cols - 1) / 2.0;
  const double cy = impl_->camera ? impl_->camera->cy : (grey.rows - 1) / 2.0;
  int best_chain = -1;
  double best_dist = 1e300;
  std::string first_reason;
  // Every chain matched under one per-frame budget, pieces of one tape
  // joined across gaps (chain_join.cc). With a prior each chain is matched
  // on its own by match_near, which needs no n-window in each piece.
  std::vector<WindowMatch> matches;
  if (thesis) matches = std::move(thesis_matches);
  else if (!prior) matches = match_chains(glyphs, chains, *impl_->tmpl, *impl_->matcher, o, impl_->places.get());
  else matches.resize(chains.size());
  fix.glyphs = glyphs;  // after match_chains, which turns a joined piece's glyphs into its chain's frame
  std::vector<ChainGeometry> geometry(chains.size());
  for (std::size_t c = 0; c < chains.size(); ++c) {
    if (prior && !thesis) {
      // The chain's offset 0 lies within its span (plus the prior's radius)
      // before the principal point's cell.
      const int r = route_index_of(layout, prior->route);
      const auto& rl = layout.routes[static_cast<std::size_t>(r)];
      const double pitch = layout.tape.pitch_mm();
      const double k = std::round((prior->s_mm - rl.offset_mm) / pitch), rad = std::ceil(prior->radius_mm / pitch);
      const double span = chains[c].offset.back() + 1;
      const double lo = std::max(0.0, k - span - rad), hi = std::max(0.0, k + rad);
      matches[c] = impl_->matcher->match_near(glyphs, chains[c], r, rl.first_index + static_cast<std::uint64_t>(lo), rl.first_index + static_cast<std::uint64_t>(hi));
    }
    lap("match");
    if (!matches[c].accepted) {
      if (first_reason.empty()) first_reason = matches[c].reason;
      continue;
    }
    // The acceptance rule takes misreads as independent. A chain whose
    // offsets slipped by a cell past a gap, or that runs onto another tape
    // past an occluder, reads a stretch that disagrees with the true
    // position half the time: the best position may then follow that
    // stretch and the errors gather elsewhere. Misreads cluster so rarely
    // (three of eight consecutive reads at the weak class's 2e-2: 5e-4
    // per stretch) that a match whose errors cluster is refused: of 2,300
    // forward hard views, 12 accepted matches had 3-7 errors in 8
    // consecutive reads, four of them wrong fixes by 17-31 mm, and the
    // other 2,148 at most one (docs/DECISIONS.md). Not with a prior
    // (decode_near): there the candidates are the few positions the prior
    // allows, and verify reads a swapped or foreign piece of tape by just
    // such a cluster of errors at the position expected.
    if (o.cluster_reads > 0 && !prior) {
      const WindowMatch& m = matches[c];
      int worst = impl_->matcher->clustered_errors(glyphs, chains[c], m.route, m.first_index, m.reversed, o.cluster_reads);
      if (m.beside_chain >= 0 && static_cast<std::size_t>(m.beside_chain) < chains.size())
        worst = std::max(worst, impl_->matcher->clustered_errors(glyphs, chains[static_cast<std::size_t>(m.beside_chain)], m.beside_route, m.beside_first,
                                                                  m.beside_reversed, o.cluster_reads));
      if (worst > o.max_clustered_errors) {
        matches[c].accepted = false;
        matches[c].reason = "the glyphs disagree with the best position in " + std::to_string(worst) + " of " + std::to_string(o.cluster_reads) +
                            " consecutive reads (a chain slipped by a cell or run onto another tape)";
        if (first_reason.empty()) first_reason = matches[c].reason;
        continue;
      }
    }
    geometry[c] = match_geometry(glyphs, chains, c, matches[c]);
    lap("geometry");
    if (geometry[c].H.empty()) continue;
    const cv::Vec3d q = cv::Matx33d(geometry[c].H) * cv::Vec3d(cx, cy, 1);
    const double dist = layout.routes[static_cast<std::size_t>(matches[c].route)].geometry.project(q[0] / q[2], q[1] / q[2]).distance_mm;
    if (dist < best_dist) {
      best_dist = dist;
      best_chain = static_cast<int>(c);
    }
  }
  if (best_chain < 0) {
    fix.reason = first_reason.empty() ? "no chain of glyphs" : first_reason;
    if (std::any_of(matches.begin(), matches.end(), [](const WindowMatch& m) { return m.accepted; }))
      fix.reason = "degenerate glyph geometry";
    if (!chains.empty()) fix.symbols = matches.front().symbols;
    return done();
  }
  for (std::size_t c = 0; c < chains.size(); ++c)
    if (static_cast<int>(c) != best_chain && matches[c].accepted) fix.other_routes.push_back(layout.routes[static_cast<std::size_t>(matches[c].route)].id);
  // The tape the fix was read beside is placed by the same match.
  if (const int rb = matches[static_cast<std::size_t>(best_chain)].beside_route; rb >= 0) {
    const std::string& id = layout.routes[static_cast<std::size_t>(rb)].id;
    if (std::find(fix.other_routes.begin(), fix.other_routes.end(), id) == fix.other_routes.end()) fix.other_routes.push_back(id);
  }

  // Where a camera pose is wanted (a camera file, or self-calibration on a
  // view with perspective: glyphs of different sizes; a downward head's are
  // all one size and its f is unobservable), the fix's glyph corners are
  // refined (corner_refine.cc: 0.22 ms on a forward view of 40-odd glyphs,
  // bench_decode BM_DecodeForward, so not for every frame) and
  // its geometry fitted again; so too on a view with a motion blur along
  // the tape (below).
  const Chain& ch = chains[static_cast<std::size_t>(best_chain)];
  const WindowMatch& wm = matches[static_cast<std::size_t>(best_chain)];
  bool refined = false, refined_for_blur = false;
  auto refine_chain = [&]() {
    const double blur_px = o.refine_for_blur ? std::max(0.0, fix.motion_blur_px) : 0.0;
    for (const int gi : ch.glyph) {
      GlyphRead& g = glyphs[static_cast<std::size_t>(gi)];
      if (g.sampled || g.confidence < o.min_confidence) continue;
      g.fine_corners = g.corners;
      g.fine = refine_corners(read_grey, square_to_quad(g.corners, impl_->tmpl->modules), *impl_->tmpl, g.bit, g.ink, g.paper, g.fine_corners, blur_px);
      fix.glyphs[static_cast<std::size_t>(gi)] = g;
    }
    ChainGeometry fine = match_geometry(glyphs, chains, static_cast<std::size_t>(best_chain), wm);
    if (!fine.H.empty()) {
      geometry[static_cast<std::size_t>(best_chain)] = std::move(fine);
      refined = true;
    }
    lap("refine_corners");
  };
  if (o.refine_corners && !thesis) {
    double smallest = 1e300, largest = 0;
    for (const int gi : ch.glyph) {
      const GlyphRead& g = glyphs[static_cast<std::size_t>(gi)];
      // A clipped glyph's outline is cut by the image border: its size says
      // nothing of perspective (on a downward head's views they alone
      // started the refinement, for a self-calibration that finds f
      // unobservable there).
      if (g.sampled || g.clipped) continue;
      smallest = std::min(smallest, g.module_px);
      largest = std::max(largest, g.module_px);
    }
    const bool for_pose = (impl_->camera || o.self_calibrate) && (impl_->camera || largest > 1.25 * smallest);
    // A frame refined for its pose whose blur was not measured (no cell
    // read at its place) is measured now, for the refinement (9 us).
    if (for_pose && o.refine_for_blur && fix.motion_blur_px < 0) measure_blur();
    // Under a motion blur along the tape the outline's corners are off by
    // the blur's share that the threshold sees (an E's front and back by
    // +0.6 and -0.9 px at 8 px of blur on the forward camera, bench/
    // corner_bias 0 8), so the position is taken from refined corners,
    // which are found where the blur leaves the edges in place
    // (corner_refine.cc), on any view where some glyph is blurred by half a
    // module or more.
    const bool for_blur = o.refine_for_blur && smallest < 1e300 && blur_moves_sides(fix.motion_blur_px, smallest);
    refined_for_blur = for_blur;
    if (for_pose || for_blur) refine_chain();
  }
  const double max_sigma = o.max_position_sigma * layout.tape.pitch_mm(), max_bias = o.max_position_bias * layout.tape.pitch_mm();
  // The guard's corner error (CornerBias): by the glyphs' module against
  // the frame's edge width where the corners were refined, the blur
  // measured and the refinement not for a motion blur.
  const bool bias_by_blur = o.corner_bias_by_blur && edge_across_px > 0 && edge_across_px <= o.corner_bias_sharp_edge_px && !refined_for_blur;
  auto bias_px = [&] {
    CornerBias b;
    b.px = refined ? o.corner_bias_refined_px : o.corner_bias_px;
    b.modules = impl_->tmpl->modules;
    if (refined && bias_by_blur) {
      b.edge_px = edge_across_px;
      b.sharp_px = std::min(o.corner_bias_sharp_px, b.px);
      b.sharp_below = o.corner_bias_sharp_below_ratio;
      b.full_at = o.corner_bias_full_at_ratio;
    }
    return b;
  };
  // The extrapolation guard's figures (below) for a chain geometry: how far
  // a systematic corner error would move the principal point's floor
  // point, and its predicted sigma.
  auto guard_errors = [&](const ChainGeometry& g) {
    const cv::Vec3d q = cv::Matx33d(g.H) * cv::Vec3d(cx, cy, 1);
    return floor_errors_mm(g.floor, g.image, q[0] / q[2], q[1] / q[2], g.image_from_floor, bias_px());
  };
  // The same for the corners as seen, before the outlines' growth was
  // taken off (the geometry itself where none was).
  auto seen_errors = [&](const ChainGeometry& g) {
    if (g.image_seen.empty()) return guard_errors(g);
    const cv::Matx33d H_seen = cv::Matx33d(1, 0, g.floor_mean.x, 0, 1, g.floor_mean.y, 0, 0, 1) * g.image_from_floor_seen.inv();
    const cv::Vec3d q = H_seen * cv::Vec3d(cx, cy, 1);
    return floor_errors_mm(g.floor, g.image_seen, q[0] / q[2], q[1] / q[2], g.image_from_floor_seen, bias_px());
  };
  auto guarded = [&](const FloorErrors& e) { return e.bias_mm <= max_bias && e.sigma_mm <= max_sigma; };
  FloorErrors errors = guard_errors(geometry[static_cast<std::size_t>(best_chain)]);
  // Where the outlines' corners would extrapolate the position past the
  // guard's limits (the principal point off a straight tape: a downward
  // camera beside it), the refined corners, whose systematic error is half
  // the outline's, are a second chance, paid only by such frames. Only
  // where they refine the same geometry: the outline's sensitivity within
  // refine_guard_ratio times the limit (at half the corner error the
  // refined one can then pass), and the refined position within that
  // sensitivity of the outline's. A forward hard frame whose outlines gave
  // a degenerate fit (sensitivity 1e9 mm) was refined into a plausible one
  // (1.4 mm) that erred 12.7 mm: a wrong fix (bench/decode_suite 2300).
  // The outline's sensitivity is the lesser of the corners' as seen and
  // with their growth taken off (outline_dilation: the glyphs shrunk, their
  // width holds the scale across a little less), so that taking it off
  // does not keep a view from its refinement.
  // Only asked of a frame the guard refuses (a second fit's figures).
  auto near_enough_to_refine = [&] {
    const FloorErrors seen = seen_errors(geometry[static_cast<std::size_t>(best_chain)]);
    return std::min(seen.bias_mm, errors.bias_mm) <= o.refine_guard_ratio * max_bias &&
           std::min(seen.sigma_mm, errors.sigma_mm) <= o.refine_guard_ratio * max_sigma;
  };
  if (o.refine_corners && o.refine_when_extrapolated && !thesis && !refined && !guarded(errors) && near_enough_to_refine()) {
    ChainGeometry& g0 = geometry[static_cast<std::size_t>(best_chain)];
    const ChainGeometry outline = g0;
    struct Kept {
      int gi;
      GlyphRead read, reported;
    };
    std::vector<Kept> outline_glyphs;
    for (const int gi : ch.glyph) outline_glyphs.push_back({gi, glyphs[static_cast<std::size_t>(gi)], fix.glyphs[static_cast<std::size_t>(gi)]});
    refine_chain();
    double moved_mm = 1e300;
    if (refined) {
      const cv::Vec3d a = cv::Matx33d(outline.H) * cv::Vec3d(cx, cy, 1), b = cv::Matx33d(g0.H) * cv::Vec3d(cx, cy, 1);
      moved_mm = std::hypot(a[0] / a[2] - b[0] / b[2], a[1] / a[2] - b[1] / b[2]);
    }
    if (moved_mm <= errors.bias_mm) errors = guard_errors(g0);
    else {
      // No refined fit, or not the same geometry refined: the outline's
      // corners and fit, refused below.
      g0 = outline;
      for (const Kept& k : outline_glyphs) {
        glyphs[static_cast<std::size_t>(k.gi)] = k.read;
        fix.glyphs[static_cast<std::size_t>(k.gi)] = k.reported;
      }
      refined = false;
    }
  }
  // The position from the detected glyphs' outlines alone; where the
  // extrapolation guard would refuse it, with the cells the chain fill read
  // too. Those cells' corners are the prediction moved by the grid's
  // alignment (to a quarter module), a measurement where the cell was read
  // surely enough to be a read; far ahead on a curve they are most of the
  // strip, whose span across the floor is what holds a principal point far
  // off it (forward hard: the guard refused 74 of 2,300 views with the
  // principal point 80-200 mm off the curve; docs/DECISIONS.md). Only as a
  // second chance: on the head's and the clean views the outlines alone
  // place the tape more accurately than with the cells' quarter modules
  // (bench/decode_suite 300: forward clean s RMS 0.099 -> 0.140 mm with the
  // cells in every fit).
  if (o.position_from_fill_cells && !thesis && !guarded(errors)) {
    ChainGeometry& g0 = geometry[static_cast<std::size_t>(best_chain)];
    ChainGeometry g1 = match_geometry(glyphs, chains, static_cast<std::size_t>(best_chain), wm, true);
    if (!g1.H.empty() && g1.image.size() > g0.image.size()) {
      const FloorErrors e1 = guard_errors(g1);
      if (guarded(e1)) {
        g0 = std::move(g1);
        errors = e1;
      }
    }
    lap("geometry");
  }
  // Without a camera file, the lens's radial distortion from the tape
  // (lens_estimate.cc): a barrel lens bends the chain's corners off one
  // homography of their floor points, most where the tape crosses the
  // frame at a slant or off its centre (the head's k1 = -0.12 moved the
  // position by up to 0.27 mm there, tests/blackbox/printed_tape_test.cc).
  // Where the fit tells a distortion from none, it is taken off the
  // corners and the homography fitted with it is the chain's; its
  // uncertainty moves the position by (its shift) sigma_d / |d|, added to
  // the sigma (docs/DECISIONS.md, "A lens without its camera file").
  if (o.estimate_lens && !impl_->camera && !thesis) {
    ChainGeometry& g0 = geometry[static_cast<std::size_t>(best_chain)];
    const cv::Point2d centre(cx, cy);
    const double half_diagonal = 0.5 * std::hypot(grey.cols, grey.rows);
    const LensEstimate lens =
        g0.H.empty() ? LensEstimate{} : estimate_radial_distortion(g0.floor, g0.image, g0.sigma_px, g0.floor_mean, g0.image_from_floor, centre, half_diagonal);
    if (lens.ok && std::abs(lens.d) >= o.lens_min_z * lens.sigma_d && std::abs(lens.d) <= o.lens_max_shift &&
        std::abs(cv::determinant(lens.image_from_floor)) > 1e-300) {
      // The corners (their outlines' growth already off) with the lens
      // taken off, and the homography fitted with it.
      ChainGeometry g1 = g0;
      g1.image = undistort_radial(g0.image, lens.d, centre, half_diagonal);
      g1.image_seen.clear();
      g1.image_from_floor = lens.image_from_floor;
      g1.H = cv::Mat(cv::Matx33d(1, 0, g0.floor_mean.x, 0, 1, g0.floor_mean.y, 0, 0, 1) * lens.image_from_floor.inv());
      FloorErrors e1 = guard_errors(g1);
      const cv::Vec3d a = cv::Matx33d(g0.H) * cv::Vec3d(cx, cy, 1), b = cv::Matx33d(g1.H) * cv::Vec3d(cx, cy, 1);
      const double shift_mm = std::hypot(a[0] / a[2] - b[0] / b[2], a[1] / a[2] - b[1] / b[2]);
      e1.sigma_mm = std::hypot(e1.sigma_mm, shift_mm * lens.sigma_d / std::abs(lens.d));
      // Only where it passes the guard: else the chain's own fit goes on to
      // the nominal pose below, whose sweep has lenses of its own.
      if (guarded(e1)) {
        g0 = std::move(g1);
        errors = e1;
        fix.lens_shift = lens.d;
      }
    }
    lap("geometry");
  }
  // With a camera file, the position from the camera's pose: beside a
  // straight tape the free homography's scale across the strip rests on the
  // glyphs' width, the pose's on the pitch along it (pose_position), and
  // with the lens known it is the floor's exact model. Wherever the pose
  // fits the corners about as well as the homography does (a wrong camera
  // file does not) and passes the guard; with pose_position_first off, only
  // where the homography is refused (the last chance).
  std::optional<PosePosition> position_pose;  // the pose the position was taken from (the camera's below is the same fit)
  if (o.position_from_pose && impl_->camera && !thesis && (!guarded(errors) || o.pose_position_first)) {
    ChainGeometry& g0 = geometry[static_cast<std::size_t>(best_chain)];
    const auto pp = pose_position(g0.floor, g0.raw, g0.sigma_px, *impl_->camera, bias_px());
    if (pp && guarded(pp->errors) && pp->rms_px <= o.pose_position_max_rms_ratio * homography_rms_px(g0.floor, g0.image, g0.image_from_floor, g0.floor_mean) + 0.1) {
      g0.H = cv::Mat(pp->H);
      errors = pp->errors;
      position_pose = pp;
    }
    lap("geometry");
  }
  // Without one, a pinhole pose at an f that does not matter
  // (nominal_pose_position): where the homography's position would be
  // refused as extrapolated, and on a downward view where its sensitivity
  // to the outlines' corner error is a sizeable part of the limit and the
  // pose's is smaller (a principal point beside a straight tape: the
  // homography takes the scale across from the glyphs' width alone).
  if (o.position_from_nominal_pose && !impl_->camera && !thesis) {
    ChainGeometry& g0 = geometry[static_cast<std::size_t>(best_chain)];
    const bool refused = !guarded(errors), sizeable = errors.bias_mm > o.nominal_pose_first_bias_ratio * max_bias;
    if (refused || sizeable) {
      // Where the lens was fitted from the tape (above), the pose is fitted
      // to the corners with it taken off, and the sweep needs no lenses.
      static const std::vector<double> none{0};
      const bool lens_off = fix.lens_shift != 0;
      const auto np = nominal_pose_position(g0.floor, lens_off ? g0.image : g0.raw, g0.sigma_px, g0.image_from_floor, g0.floor_mean, grey.cols, grey.rows, cx, cy,
                                            bias_px(), o, lens_off ? none : o.nominal_pose_distortions);
      if (np && guarded(np->errors) &&
          np->rms_px <= o.pose_position_max_rms_ratio * homography_rms_px(g0.floor, g0.image, g0.image_from_floor, g0.floor_mean) + 0.1 &&
          (refused || np->errors.bias_mm < errors.bias_mm)) {
        g0.H = cv::Mat(np->H);
        errors = np->errors;
      }
      lap("geometry");
    }
  }
  // Position: the chosen chain's image -> floor homography.
  const ChainGeometry& cg = geometry[static_cast<std::size_t>(best_chain)];
  const std::vector<cv::Point2f>& floor_pts = cg.floor;
  const std::vector<cv::Point2f>& raw_pts = cg.raw;
  const gen::RouteLayout& read_route = layout.routes[static_cast<std::size_t>(wm.route)];
  const double pitch = layout.tape.pitch_mm();
  const int span = ch.offset.back() + 1;
  fix.window.assign(static_cast<std::size_t>(span), '-');
  for (std::size_t k = 0; k < ch.glyph.size(); ++k) {
    const GlyphRead& g = glyphs[static_cast<std::size_t>(ch.glyph[k])];
    const int p = wm.reversed ? span - 1 - ch.offset[k] : ch.offset[k];
    if (g.confidence >= o.min_confidence) fix.window[static_cast<std::size_t>(p)] = static_cast<char>('0' + g.bit);
  }
  const cv::Matx33d H(cg.H);
  const cv::Vec3d pp = H * cv::Vec3d(cx, cy, 1);
  fix.x_mm = pp[0] / pp[2];
  fix.y_mm = pp[1] / pp[2];
  // The fix is on the tape nearest the principal point's floor point (SPEC
  // §4): near a branch or a crossing that may be a route whose glyphs are
  // left out there, and the floor point read on the other tape is then
  // given in its coordinates (the tape read is listed in other_routes).
  int route_i = wm.route;
  gen::TrackPoint tp = read_route.geometry.project(fix.x_mm, fix.y_mm);
  for (std::size_t r = 0; o.nearest_route && r < layout.routes.size(); ++r) {
    if (static_cast<int>(r) == wm.route) continue;
    const gen::RouteLayout& other = layout.routes[r];
    const gen::TrackPoint t = other.geometry.project(fix.x_mm, fix.y_mm);
    const double k = std::floor((t.s_mm - other.offset_mm) / pitch + 0.5);
    if (t.distance_mm < tp.distance_mm && k >= 0 && k < static_cast<double>(other.count)) {
      route_i = static_cast<int>(r);
      tp = t;
    }
  }
  const gen::RouteLayout& route = layout.routes[static_cast<std::size_t>(route_i)];
  if (route_i != wm.route) fix.other_routes.insert(fix.other_routes.begin(), read_route.id);
  tp = route.geometry.track_coordinates(fix.x_mm, fix.y_mm);  // past a route's end: along its tangent
  fix.s_mm = tp.s_mm;
  fix.lateral_mm = tp.lateral_mm;
  // Extrapolation guard. One straight tape is a narrow strip of points: far
  // off it the homography extrapolates its corner errors many times over
  // (measured: 79 mm at 409 mm and 3 mm at 110 mm lateral off a 570 mm
  // strip, where the fit's own covariance predicts 0.1 mm), because the
  // errors that matter are not independent: blur and the threshold grow or
  // shrink every glyph's outline alike, and across a straight strip only the
  // glyphs' own width fixes the fit. A curved strip's glyph centres span
  // the floor in two directions and hold a point far off it (a forward
  // camera on a 1 m bend looks 100-140 mm past the tape it reads). So the
  // position must be insensitive to such an error: floor_errors_mm's bias at
  // corner_bias_px (the outline's corners: the downward view 110 mm off a
  // straight strip predicts 3.4 mm at 0.5 px and errs 3.2 mm) or
  // corner_bias_refined_px (refined corners: the bend views err at most a
  // third of their sensitivity at 0.5 px), at most max_position_bias
  // pitches; and its predicted standard deviation (its sigma) at most
  // max_position_sigma pitches. This replaced three limits on the distance
  // across the strip (code bands, the corners' spread, the strip's length):
  // bench/decode_suite 500 forward moderate 96.6 -> 98.0 % read, none
  // wrong, lateral RMS 0.20 -> 0.16 mm (docs/DECISIONS.md).
  fix.position_sigma_mm = errors.sigma_mm;
  fix.position_bias_mm = errors.bias_mm;
  fix.outline_growth_px = cg.dilation_px;
  if (!guarded(errors)) {
    const double across_mm = across_mm_of(floor_pts, fix.x_mm, fix.y_mm);
    fix.reason = "the principal point is " + std::to_string(static_cast<int>(std::lround(std::abs(across_mm)))) +
                 " mm off the tape read: a corner error of " + corner_error_text(bias_px()) + " px would move its position by " +
                 fmt(fix.position_bias_mm, 2) + " mm (at most " + fmt(max_bias, 2) + "), its position uncertain by " + fmt(fix.position_sigma_mm, 2) + " mm (at most " +
                 fmt(max_sigma, 2) + " mm): the position would be extrapolated";
    fix.symbols = wm.symbols;
    return done();
  }
  if (prior && (route.id != prior->route || std::abs(tp.s_mm - prior->s_mm) > prior->radius_mm + pitch)) {
    fix.reason = "the position read (" + route.id + ", s = " + fmt(tp.s_mm, 6) + " mm) is outside the expected " + prior->route + ", s = " + fmt(prior->s_mm, 6) +
                 " +- " + fmt(prior->radius_mm, 3) + " mm";
    fix.symbols = wm.symbols;
    return done();
  }
  const double kcell = std::floor((tp.s_mm - route.offset_mm) / pitch + 0.5);
  fix.index = route.first_index + static_cast<std::uint64_t>(std::clamp(kcell, 0.0, static_cast<double>(route.count - 1)));
  const gen::Pose2 tpose = route.geometry.pose_at(tp.s_mm);
  const cv::Matx33d Hinv = H.inv();
  const cv::Vec3d a = Hinv * cv::Vec3d(fix.x_mm, fix.y_mm, 1);
  const cv::Vec3d b = Hinv * cv::Vec3d(fix.x_mm + std::cos(tpose.heading_rad), fix.y_mm + std::sin(tpose.heading_rad), 1);
  fix.track_angle_deg = std::atan2(-(b[1] / b[2] - a[1] / a[2]), b[0] / b[2] - a[0] / a[2]) * 180 / std::numbers::pi;
  lap("position");
  // The chain's corners relative to the fix (plant coordinates reach tens of metres).
  for (std::size_t k = 0; k < floor_pts.size(); ++k) {
    fix.corners_floor_mm.emplace_back(floor_pts[k].x - fix.x_mm, floor_pts[k].y - fix.y_mm);
    fix.corners_image_px.emplace_back(cg.image[k].x, cg.image[k].y);
    fix.corners_sigma_px.push_back(cg.sigma_px[k]);
  }
  // With a calibrated camera: its pose from all glyph corners (planar PnP,
  // IPPE, then Gauss-Newton over all of them, weighted: pose_refine.cc), as
  // SPEC §4's track frame at the nadir.
  if (impl_->camera) {
    const Camera& cam = *impl_->camera;
    cv::Vec3d tvec;
    cv::Matx33d R;
    bool posed = false;
    Fix::CameraPoseOut sigmas;
    if (position_pose) {
      // The same corners and weights: the position's pose, its floor moved
      // from their mean to the fix (X_mean = X_fix + fix - mean).
      R = position_pose->R;
      tvec = position_pose->t + R * cv::Vec3d(fix.x_mm - position_pose->mean.x, fix.y_mm - position_pose->mean.y, 0);
      posed = true;
      set_pose_sigmas(position_pose->rvec, position_pose->t, position_pose->covariance, sigmas);
    } else {
      std::vector<cv::Point3f> obj;
      for (const auto& p : floor_pts) obj.emplace_back(p.x - static_cast<float>(fix.x_mm), p.y - static_cast<float>(fix.y_mm), 0.f);
      const cv::Matx33d K(cam.fx, 0, cam.cx, 0, cam.fy, cam.cy, 0, 0, 1);
      const cv::Mat D(1, 5, CV_64F, const_cast<double*>(cam.dist.data()));
      cv::Vec3d rvec;
      cv::Matx66d cov;
      const std::vector<std::array<cv::Point2d, 3>> modes = corner_bias_modes(raw_pts, bias_px());
      if (camera_pose_weighted(obj, raw_pts, cg.sigma_px, K, D, rvec, tvec, &cov, &modes)) {
        cv::Rodrigues(rvec, R);
        posed = true;
        set_pose_sigmas(rvec, tvec, cov, sigmas);
      }
    }
    if (posed) {
      const auto cp = track_camera_pose(R, tvec, fix, route);
      if (cp) {
        fix.camera = *cp;
        fix.camera->focal_px = cam.fx;
        fix.camera->rotation_sigma_deg = sigmas.rotation_sigma_deg;
        fix.camera->nadir_sigma_mm = sigmas.nadir_sigma_mm;
        fix.camera->height_sigma_mm = sigmas.height_sigma_mm;
      }
    }
  } else if (o.self_calibrate) {
    // Without one: f from the glyphs themselves (self_calibrate.h), where observable.
    // The chain's homography, from the corners relative to the fix.
    const cv::Matx33d from_fix = cg.image_from_floor * cv::Matx33d(1, 0, fix.x_mm - cg.floor_mean.x, 0, 1, fix.y_mm - cg.floor_mean.y, 0, 0, 1);
    fix.corners_bias_px = corner_bias_modes(cg.image, bias_px());  // the corners fix.corners_image_px holds
    const SelfCalibration sc =
        self_calibrate(fix.corners_floor_mm, fix.corners_image_px, cv::Vec2d(cx, cy), o.self_calibration, std::nullopt, from_fix, fix.corners_sigma_px,
                       fix.corners_bias_px);
    std::optional<Fix::CameraPoseOut> cp;
    if (sc.ok()) cp = track_camera_pose(sc.R, sc.t, fix, route);
    if (cp) {
      fix.camera = *cp;
      if (sc.has_pose_covariance) set_pose_sigmas(sc.R, sc.t, sc.pose_covariance, *fix.camera);
      fix.camera->focal_px = sc.f_px;
      fix.camera->focal_sigma_px = sc.sigma_f_px;
      fix.camera->self_calibrated = true;
      fix.camera->focal_source = "frame";
    } else {
      fix.self_calibration = sc.reason.empty() ? "no camera pose fits the glyphs" : sc.reason;
    }
    lap("self_calibration");
  }
  if (impl_->camera) {
    lap("camera_pose");
    const Camera& cam = *impl_->camera;
    ChainCorners cc;
    cc.image_px = raw_pts;
    for (const auto& p : floor_pts) cc.floor_mm.emplace_back(static_cast<float>(p.x - fix.x_mm), static_cast<float>(p.y - fix.y_mm));
    cc.index = cg.index;
    if (const auto fe = flat_earth_pose(cc, cam)) {
      Fix::CameraPoseOut out;
      out.x_mm = fix.x_mm + fe->x_mm;
      out.y_mm = fix.y_mm + fe->y_mm;
      const gen::TrackPoint nad = route.geometry.track_coordinates(out.x_mm, out.y_mm);
      out.s_mm = nad.s_mm;
      out.lateral_mm = nad.lateral_mm;
      out.yaw_deg = gen::wrap_deg(gen::deg(fe->heading_rad - route.geometry.pose_at(nad.s_mm).heading_rad));
      out.height_mm = cam.mount->height_mm;
      out.pitch_deg = cam.mount->pitch_deg;
      out.roll_deg = cam.mount->roll_deg;
      out.focal_px = cam.fx;
      fix.flat_earth = out;
      fix.flat_earth_rms_mm = fe->rms_mm;
      lap("flat_earth");
    }
    if (o.profile) {
      // The profile follows the tape read: its own glyphs only.
      cc.index.resize(cg.own_glyphs);
      cc.image_px.resize(4 * cg.own_glyphs);
      cc.floor_mm.resize(4 * cg.own_glyphs);
      for (const ProfilePoint& p : track_profile(cc, cam, o.profile_patch_glyphs)) {
        Fix::ProfileOut q;
        q.index = p.index;
        q.s_mm = read_route.s_of(p.index, pitch);
        q.x_mm = p.position_mm.x;
        q.y_mm = p.position_mm.y;
        q.z_mm = p.position_mm.z;
        q.flat_earth_mm = p.flat_earth_mm;
        fix.profile.push_back(q);
      }
      fix.profile_frame = "floor";
      lap("profile");
    }
  }
  fix.status = "fix";
  fix.route = route.id;
  fix.route_index = route_i;
  fix.floor_from_image = H;
  fix.principal_point = cv::Vec2d(cx, cy);
  fix.symbols = wm.symbols;
  fix.corrected = wm.errors;
  fix.wrong_fix_bound = wm.bound;
  return done();
}

bool Decoder::repose(Fix& fix, double f_px, double sigma_f_px) const {
  if (impl_->camera || fix.status != "fix" || fix.route_index < 0) return false;
  const double cx = fix.principal_point[0], cy = fix.principal_point[1];
  const SelfCalibration sc =
      self_calibrate(fix.corners_floor_mm, fix.corners_image_px, cv::Vec2d(cx, cy), impl_->options.self_calibration, f_px, std::nullopt, fix.corners_sigma_px,
                     fix.corners_bias_px);
  if (!sc.ok()) return false;
  const auto cp = track_camera_pose(sc.R, sc.t, fix, impl_->layout.routes[static_cast<std::size_t>(fix.route_index)]);
  if (!cp) return false;
  fix.camera = *cp;
  // At the running f, its own uncertainty left out (it is the video's, far smaller than a frame's).
  if (sc.has_pose_covariance) set_pose_sigmas(sc.R, sc.t, sc.pose_covariance, *fix.camera);
  fix.camera->focal_px = f_px;
  fix.camera->focal_sigma_px = sigma_f_px;
  fix.camera->self_calibrated = true;
  fix.camera->focal_source = "running";
  fix.self_calibration.clear();
  return true;
}

cv::Mat Decoder::debug_overlay(const cv::Mat& image, const Fix& fix) const {
  cv::Mat out;
  if (image.channels() == 1) cv::cvtColor(image, out, cv::COLOR_GRAY2BGR);
  else out = image.clone();
  for (const GlyphRead& g : fix.glyphs) {
    const cv::Scalar colour = glyph_colour(g, impl_->options.min_confidence);
    draw_glyph(out, g, colour, g.sampled ? 1 : 2);
    cv::putText(out, g.bit ? "E" : "H", g.centre + cv::Point2d(4, -4), cv::FONT_HERSHEY_SIMPLEX, 0.4, colour, 1, cv::LINE_AA);
  }
  const std::string line = fix.status == "fix" ? fix.route + " #" + std::to_string(fix.index) + "  s=" + std::to_string(fix.s_mm).substr(0, 9) +
                                                     " mm  lat=" + std::to_string(fix.lateral_mm).substr(0, 6) + " mm"
                                               : "no_fix: " + fix.reason;
  cv::putText(out, line, cv::Point(8, 22), cv::FONT_HERSHEY_SIMPLEX, 0.6, fix.status == "fix" ? cv::Scalar(0, 180, 0) : cv::Scalar(0, 0, 230), 2, cv::LINE_AA);
  cv::putText(out, fix.window, cv::Point(8, 46), cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 140, 0), 1, cv::LINE_AA);
  return out;
}

}  // namespace guidepath::decode
