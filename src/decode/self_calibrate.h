#pragma once
// Self-calibration of the focal length from the glyphs of one frame (issue 6,
// CLC.md): every glyph is a square of known size and all are coplanar.
//   1. the minimal solver per square (coupled line cameras, rect::solve_clc),
//      a robust median over the glyphs: the start where 2 has none;
//   2. the joint estimate: the floor -> image homography of all glyph corners
//      with their known floor positions (sizes and aspects known, so every
//      rectangle the glyphs span is in it: over-determined), f in closed
//      form from its two rotation constraints, then
//      Levenberg-Marquardt over f and the pose on every corner's
//      reprojection error, with sigma_f from the fit's covariance as the gate;
//      a fit that leaves more than max_fit_rms_px (an uncorrected lens, a
//      ramp) gives no f, nor does a view where even the least corner noise
//      leaves f several times too uncertain at the start (no LM run).
//      (A fitted growth of the glyph outlines, isotropic or per edge
//      direction, was tried against the corners' blur-dependent bias and
//      made f worse on blurred views: docs/DECISIONS.md.)
// With f known (a running estimate over a video), only the pose (IPPE + LM).
// The principal point is the image centre (SPEC §3).
#include <array>
#include <optional>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace guidepath::decode {

struct SelfCalibrationOptions {
  double max_focal_sigma = 0.02;  // predicted sigma_f / f above this: f not reported
  double min_corner_sigma_px = 0.15;  // floor of the corner noise behind sigma_f (the residuals of one frame underestimate it)
  double max_fit_rms_px = 1.6;        // the pinhole fit's reprojection RMS above this: the model does not hold (distortion), no f
  void check() const;
};

struct SelfCalibration {
  std::string status = "unobservable";  // "ok" | "unobservable" | "uncertain" | "known"
  std::string reason;
  double f_px = 0, sigma_f_px = -1;
  cv::Matx33d R = cv::Matx33d::eye();   // camera from floor (floor: plant mm relative to the given origin, z up)
  cv::Vec3d t{0, 0, 0};
  double rms_px = 0;                    // reprojection error of the fit
  double glyph_f_px = 0;                // 1. median of the per-square solutions (0: none)
  int glyph_n = 0;
  // Where f was fitted ("ok") or given ("known"): the covariance of the
  // pose's (Rodrigues vector of R, t) at the fit's corner noise, the fitted
  // f's uncertainty included (a given f's not).
  cv::Matx66d pose_covariance = cv::Matx66d::zeros();
  bool has_pose_covariance = false;
  bool ok() const { return status == "ok" || status == "known"; }
};

// floor_mm: corners on the floor (z = 0), image_px: the same corners in the
// image, four per glyph in the glyph's corner order; pp: principal point.
// `image_from_floor`: the homography of these points, already fitted (the
// decoder's chain fit), floor_mm -> image pixels. `corner_sigma_px`: each
// corner's standard deviation, for the pose's covariance (empty: the fit's
// residual, at least min_corner_sigma_px, for every corner);
// `corner_bias_px`: each corner's three systematic displacements (its
// glyph's outline grown along, across, both), added to that covariance.
SelfCalibration self_calibrate(const std::vector<cv::Point2d>& floor_mm, const std::vector<cv::Point2d>& image_px, const cv::Vec2d& pp,
                               const SelfCalibrationOptions& o, std::optional<double> known_f = std::nullopt,
                               std::optional<cv::Matx33d> image_from_floor = std::nullopt, const std::vector<double>& corner_sigma_px = {},
                               const std::vector<std::array<cv::Point2d, 3>>& corner_bias_px = {});

// The camera's pose (camera from floor: R, t) for focal length f from a
// floor -> image homography H whose image coordinates are relative to the
// principal point: K^-1 H = s [r1 r2 t], r1 and r2 scaled to unit length on
// average and R made orthonormal (SVD). False where no proper rotation
// comes out or the floor would lie behind the camera.
bool pose_from_homography(const cv::Matx33d& H, double f, cv::Matx33d& R, cv::Vec3d& t);

// The running estimate of f over a video: frames' estimates combined by
// their variances, those more than 4 combined sigmas away rejected; its
// sigma never below floor_fraction of f (the frames' errors are correlated).
class FocalTracker {
 public:
  explicit FocalTracker(double floor_fraction = 0.002) : floor_(floor_fraction) {}
  bool add(double f_px, double sigma_px);  // false when rejected
  int frames() const { return n_; }
  int rejected() const { return rejected_; }
  double f_px() const { return f_; }
  double sigma_px() const;
 private:
  double floor_;
  double f_ = 0, var_ = 0;
  int n_ = 0, rejected_ = 0;
};

}  // namespace guidepath::decode
