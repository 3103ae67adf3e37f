// Dock markers in view (marker_pose.h).
#include "decode/marker_pose.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "common/error.h"

namespace guidepath::decode {

void MarkerOptions::check() const {
  if (!(min_contrast >= 0)) throw InputError("markers: min_contrast must be >= 0");
  if (!(max_reprojection_px > 0)) throw InputError("markers: max_reprojection_px must be positive");
  if (!(max_sigma_f > 0)) throw InputError("markers: max_sigma_f must be positive");
  detect.check();
}

namespace {

double sample(const cv::Mat& g, const cv::Vec2d& p) {
  const int x = static_cast<int>(std::lround(p[0])), y = static_cast<int>(std::lround(p[1]));
  if (x < 0 || y < 0 || x >= g.cols || y >= g.rows) return NAN;
  return g.at<unsigned char>(y, x);
}

// Mean grey over a grid of marker-frame points (u, v in mm from the centre).
double mean_at(const cv::Mat& g, const rect::Solution& s, const Camera* cam, double f, const cv::Vec2d& pp, double u0, double v0, double u1, double v1) {
  double sum = 0;
  int n = 0;
  for (int a = 0; a <= 4; ++a)
    for (int b = 0; b <= 4; ++b) {
      const cv::Vec3d X = s.R * cv::Vec3d(u0 + (u1 - u0) * a / 4, v0 + (v1 - v0) * b / 4, 0) + s.centre_cam;
      if (!(X[2] > 0)) return NAN;
      cv::Vec2d px;
      if (cam) {
        double u, v;
        cam->pixel_from_normalized(X[0] / X[2], X[1] / X[2], u, v);
        px = {u, v};
      } else {
        px = {f * X[0] / X[2] + pp[0], f * X[1] / X[2] + pp[1]};
      }
      const double v = sample(g, px);
      if (std::isnan(v)) continue;  // outside the image
      sum += v;
      ++n;
    }
  return n >= 15 ? sum / n : NAN;  // at least 60 % of the grid in view
}

}  // namespace

std::optional<MarkerRead> read_marker(const cv::Mat& grey, const std::vector<gen::Marker>& markers, const std::optional<Camera>& camera,
                                      std::optional<double> focal_hint, const MarkerOptions& o) {
  bool any_frame = false;
  for (const auto& m : markers) any_frame |= m.frame_mm > 0;
  if (!any_frame || grey.empty()) return std::nullopt;
  const auto cands = detect_quads(grey, o.detect);
  const cv::Vec2d pp = camera ? cv::Vec2d(camera->cx, camera->cy) : cv::Vec2d((grey.cols - 1) / 2.0, (grey.rows - 1) / 2.0);
  std::optional<MarkerRead> best;
  for (const QuadCandidate& c : cands) {
    if (c.contrast < o.min_contrast) continue;
    // A dark quad is the frame's outer edge; a light one its opening (the
    // inner edge), which stays whole when the frame is cut by the image border.
    const bool inner = !c.dark_inside;
    // Undistorted corners (with fx on both axes), as the solvers want them.
    rect::Quad q = c.corners;
    if (camera)
      for (auto& p : q) {
        double xn, yn;
        camera->normalized_from_pixel(p[0], p[1], xn, yn);
        p = cv::Vec2d(camera->fx * xn + camera->cx, camera->fx * yn + camera->cy);
      }
    double f = 0;
    std::string source;
    if (camera) {
      f = camera->fx;
      source = "camera";
    } else if (focal_hint && *focal_hint > 0) {
      f = *focal_hint;
      source = "glyphs";
    } else {
      rect::SolveOptions so;
      so.principal_point = pp;
      const rect::Solution s = rect::solve_clc(q, so);
      if (!s.ok() || !(rect::predicted_sigma_f(q, so, 0.5) <= o.max_sigma_f * s.f_px)) continue;
      f = s.f_px;
      source = "marker";
    }
    for (const gen::Marker& m : markers) {
      if (!(m.frame_mm > 0)) continue;
      // Every labelling of the corners: the key square decides.
      for (int shift = 0; shift < 4; ++shift)
        for (int dir : {1, -1}) {
          rect::Quad ql, qraw;
          for (int i = 0; i < 4; ++i) {
            const std::size_t k = static_cast<std::size_t>(((shift + dir * i) % 4 + 4) % 4);
            ql[static_cast<std::size_t>(i)] = q[k];
            qraw[static_cast<std::size_t>(i)] = c.corners[k];
          }
          rect::SolveOptions so;
          so.principal_point = pp;
          const double qw = inner ? m.width_mm - 2 * m.frame_mm : m.width_mm, qh = inner ? m.height_mm - 2 * m.frame_mm : m.height_mm;
          so.width_mm = qw;
          const rect::Solution s = rect::solve_known_focal(ql, f, so, qw / qh);
          if (!s.ok() || !(s.camera_rect[2] > 0)) continue;  // the camera above the floor
          // Corner reprojection.
          double ss = 0;
          for (int i = 0; i < 4; ++i) {
            const cv::Vec3d X = s.corners_cam[static_cast<std::size_t>(i)];
            const cv::Vec2d p(f * X[0] / X[2] + pp[0], f * X[1] / X[2] + pp[1]);
            ss += std::pow(cv::norm(p - ql[static_cast<std::size_t>(i)]), 2);
          }
          const double rms = std::sqrt(ss / 4);
          if (rms > o.max_reprojection_px) continue;
          const double W = m.width_mm / 2, H = m.height_mm / 2, b = m.frame_mm;
          const Camera* cam = camera ? &*camera : nullptr;
          // Frame band (the middle of each side), opening, key square, and the other opening corners.
          double band = 0;
          int sides = 0;
          for (const double bs : {mean_at(grey, s, cam, f, pp, -W + b * 0.3, -H * 0.5, -W + b * 0.7, H * 0.5), mean_at(grey, s, cam, f, pp, W - b * 0.7, -H * 0.5, W - b * 0.3, H * 0.5),
                                  mean_at(grey, s, cam, f, pp, -W * 0.5, -H + b * 0.3, W * 0.5, -H + b * 0.7), mean_at(grey, s, cam, f, pp, -W * 0.5, H - b * 0.7, W * 0.5, H - b * 0.3)})
            if (!std::isnan(bs)) {
              band = std::max(band, bs);  // the lightest visible side must still be dark
              ++sides;
            }
          if (sides < 2) continue;
          const double key = mean_at(grey, s, cam, f, pp, -W + b * 1.25, -H + b * 1.25, -W + b * 1.75, -H + b * 1.75);
          const double other[3] = {mean_at(grey, s, cam, f, pp, W - b * 1.75, -H + b * 1.25, W - b * 1.25, -H + b * 1.75),
                                   mean_at(grey, s, cam, f, pp, W - b * 1.75, H - b * 1.75, W - b * 1.25, H - b * 1.25),
                                   mean_at(grey, s, cam, f, pp, -W + b * 1.25, H - b * 1.75, -W + b * 1.75, H - b * 1.25)};
          const double opening = std::min({other[0], other[1], other[2]});
          if (std::isnan(key) || std::isnan(opening)) continue;
          const double contrast = std::min(opening - band, opening - key);
          if (contrast < o.min_contrast) continue;
          if (best && best->contrast >= contrast) continue;
          MarkerRead r;
          r.id = m.id;
          // The outer corners in the image (through the pose, when the inner edge was read).
          for (int i = 0; i < 4; ++i) {
            const double sx = (i == 1 || i == 2) ? 1 : -1, sy = i >= 2 ? 1 : -1;
            const cv::Vec3d X = s.R * cv::Vec3d(sx * W, sy * H, 0) + s.centre_cam;
            double u = f * X[0] / X[2] + pp[0], v = f * X[1] / X[2] + pp[1];
            if (cam) cam->pixel_from_normalized(X[0] / X[2], X[1] / X[2], u, v);
            r.quad[static_cast<std::size_t>(i)] = inner || cam ? cv::Vec2d(u, v) : qraw[static_cast<std::size_t>(i)];
          }
          r.edge = inner ? "inner" : "outer";
          r.focal_source = source;
          r.focal_px = f;
          r.R = s.R;
          r.camera_marker = s.camera_rect;
          r.contrast = contrast;
          r.rms_px = rms;
          // Through the marker's plant pose: the camera in the plant.
          const double h = m.heading_deg * std::numbers::pi / 180, ch = std::cos(h), sh = std::sin(h);
          const cv::Vec3d& C = s.camera_rect;
          r.x_mm = m.x_mm + C[0] * ch - C[1] * sh;
          r.y_mm = m.y_mm + C[0] * sh + C[1] * ch;
          r.z_mm = C[2];
          const cv::Matx33d plant_from_marker(ch, -sh, 0, sh, ch, 0, 0, 0, 1);
          const cv::Matx33d cam_from_plant = s.R * plant_from_marker.t();
          double Rp[3][3], Cp[3] = {r.x_mm, r.y_mm, r.z_mm};
          for (int i = 0; i < 3; ++i)
            for (int k = 0; k < 3; ++k) Rp[i][k] = cam_from_plant(i, k);
          const CameraPose pose = reported_pose(Rp, Cp);
          r.heading_deg = pose.heading_deg;
          r.pitch_deg = pose.pitch_deg;
          r.roll_deg = pose.roll_deg;
          best = r;
        }
    }
  }
  return best;
}

nlohmann::json MarkerRead::to_json() const {
  nlohmann::json q = nlohmann::json::array();
  for (const auto& p : quad) q.push_back({p[0], p[1]});
  return {{"id", id},
          {"quad", q},
          {"focal_px", focal_px},
          {"focal_source", focal_source},
          {"camera_in_marker", {{"x_mm", camera_marker[0]}, {"y_mm", camera_marker[1]}, {"z_mm", camera_marker[2]}, {"distance_mm", cv::norm(camera_marker)}}},
          {"camera",
           {{"x_mm", x_mm}, {"y_mm", y_mm}, {"height_mm", z_mm}, {"heading_deg", heading_deg}, {"pitch_deg", pitch_deg}, {"roll_deg", roll_deg}}},
          {"edge", edge},
          {"contrast", contrast},
          {"rms_px", rms_px}};
}

}  // namespace guidepath::decode
