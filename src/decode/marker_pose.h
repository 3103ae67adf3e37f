#pragma once
// Dock markers (issue 6): the camera's pose relative to a layout's dock
// marker in view. The marker's outer edge is found as a quadrilateral
// (rect_detect.h); each candidate is posed for every marker of the layout
// and every labelling of its corners at a focal length from the camera
// file, from the frame's glyphs (self-calibration), or from the quad itself
// (coupled line cameras); it is accepted only when its frame band reads
// dark, its opening light and its key square (the opening's V0 corner)
// dark where the pose predicts them, which also fixes its orientation.
// The frame's inner edge (the opening) is tried too: it stays whole when
// the outer edge is cut by the image border.
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "common/camera.h"
#include "common/rectangle.h"
#include "decode/rect_detect.h"
#include "gen/layout.h"

namespace guidepath::decode {

struct MarkerOptions {
  double min_contrast = 30;        // frame band vs opening, grey levels
  double max_reprojection_px = 2;  // RMS over the four outer corners
  double max_sigma_f = 0.05;       // the quad's own f (no other source) at most this uncertain
  RectDetectOptions detect;        // LSD off by default: speed (markers are verified by their key)
  MarkerOptions() { detect.use_lsd = false; }
  void check() const;
};

struct MarkerRead {
  std::string id;
  rect::Quad quad;                 // outer corners V0..V3 of the marker (pixels)
  std::string edge;                // the edge read: "outer" or "inner" (the opening, when the frame is cut by the image border)
  std::string focal_source;        // "camera" | "glyphs" | "marker"
  double focal_px = 0;
  cv::Matx33d R = cv::Matx33d::eye();  // marker frame -> camera
  cv::Vec3d camera_marker;         // camera centre in the marker frame (mm; X along its width, Z up)
  double x_mm = 0, y_mm = 0, z_mm = 0, heading_deg = 0, pitch_deg = 0, roll_deg = 0;  // the camera in the plant, through the marker
  double contrast = 0;             // frame band minus opening, grey levels
  double rms_px = 0;
  nlohmann::json to_json() const;
};

// grey CV_8UC1. focal_hint: f from this frame's glyphs (self-calibrated),
// used without a camera file. Returns nothing when no marker is seen.
std::optional<MarkerRead> read_marker(const cv::Mat& grey, const std::vector<gen::Marker>& markers, const std::optional<Camera>& camera,
                                      std::optional<double> focal_hint, const MarkerOptions& o);

}  // namespace guidepath::decode
