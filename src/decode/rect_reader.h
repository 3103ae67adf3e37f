#pragma once
// `guidepath rect` (the source paper's system, CLC.md): one image, the
// dominant rectangle found (rect_detect.h) or its corners given, then the
// focal length, aspect ratio and the camera's pose relative to the
// rectangle by coupled line cameras, gated by the predicted uncertainty of
// f; with a calibrated camera the known-f path (back-projection, or IPPE
// with the aspect known too).
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <optional>
#include <string>

#include "common/camera.h"
#include "common/rectangle.h"
#include "decode/rect_detect.h"

namespace guidepath::decode {

struct RectReadOptions {
  double width_mm = 0;            // |V0V1| in mm: lengths in mm (else half-diagonal = 1)
  double aspect = 0;              // |V0V1| / |V1V2| when known (0: unknown)
  double corner_sigma_px = 0.5;   // corner noise assumed by the uncertainty gate
  double max_sigma_f = 0.05;      // predicted sigma_f / f above this: "uncertain", no f
  bool refine_given = false;      // snap given corners to the edges
  RectDetectOptions detect;
  void check() const;
};

struct RectResult {
  std::string status = "no_rect";  // "ok" | "no_rect" | "uncertain" | "unobservable" | "not_a_rectangle"
  std::string reason;
  bool detected = false;           // corners found by the detector (else given)
  QuadCandidate quad;              // corners (and the detector's scores)
  cv::Vec2d principal_point;
  rect::Solution solution;
  bool self_calibrated = false;    // f from the image (no camera file)
  double time_ms = 0;
  nlohmann::json to_json(const std::string& image) const;
};

class RectReader {
 public:
  RectReader(std::optional<Camera> camera, RectReadOptions options);
  // `grey` CV_8UC1; `given` corners in pixels (checked by the caller).
  // Detected corners are labelled so that V0V1 is the longer side and the
  // camera is on the rectangle's +Z side; given corners keep their labels.
  RectResult read(const cv::Mat& grey, const std::optional<rect::Quad>& given = std::nullopt) const;
  // Solves given corners (pixels, as imaged) without an image.
  RectResult solve(const rect::Quad& corners, cv::Size image_size) const;
  // The detected quad drawn on the image, and the rectified view (empty when not solved).
  cv::Mat overlay(const cv::Mat& grey, const RectResult& r) const;
  cv::Mat rectified(const cv::Mat& grey, const RectResult& r, int out_width = 800) const;
  const std::optional<Camera>& camera() const { return camera_; }

 private:
  std::optional<Camera> camera_;
  RectReadOptions o_;
};

// Throws InputError naming `where` when the corners cannot be a
// rectangle's image in this image: not finite, outside the image, not a
// convex quadrilateral in cyclic order, collinear.
void check_given_quad(const rect::Quad& q, cv::Size image, const std::string& where);

}  // namespace guidepath::decode
