// `guidepath rect`: detection, the solvers and the trust gate (rect_reader.h).
#include "decode/rect_reader.h"

#include <chrono>
#include <cmath>
#include <numbers>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "common/error.h"
#include "common/format.h"

namespace guidepath::decode {

void RectReadOptions::check() const {
  if (!(width_mm >= 0)) throw InputError("--width-mm: must be positive (the rectangle's V0V1 side in mm)");
  if (!(aspect >= 0)) throw InputError("--aspect: must be positive (|V0V1| / |V1V2|)");
  if (!(corner_sigma_px > 0 && corner_sigma_px < 20)) throw InputError("--corner-sigma: must be in (0, 20) px");
  if (!(max_sigma_f > 0)) throw InputError("--max-sigma-f: must be positive (a fraction of f, e.g. 0.05)");
  detect.check();
}

void check_given_quad(const rect::Quad& q, cv::Size image, const std::string& where) {
  for (int i = 0; i < 4; ++i) {
    const cv::Vec2d& p = q[static_cast<std::size_t>(i)];
    if (!std::isfinite(p[0]) || !std::isfinite(p[1])) throw_input_error(where, "corner " + std::to_string(i) + " is not a number");
    if (image.width > 0 && (p[0] < -0.5 || p[1] < -0.5 || p[0] > image.width - 0.5 || p[1] > image.height - 0.5))
      throw_input_error(where, "corner " + std::to_string(i) + " (" + fmt(p[0], 1) + ", " + fmt(p[1], 1) + ") is outside the " + std::to_string(image.width) + "x" +
                                   std::to_string(image.height) + " image");
  }
  const std::string bad = rect::check_quad(q);
  if (!bad.empty()) throw_input_error(where, bad + "; give the four corners in order around the rectangle");
}

RectReader::RectReader(std::optional<Camera> camera, RectReadOptions options) : camera_(std::move(camera)), o_(std::move(options)) { o_.check(); }

RectResult RectReader::solve(const rect::Quad& corners, cv::Size image_size) const {
  RectResult r;
  r.quad.corners = corners;
  rect::SolveOptions so;
  so.width_mm = o_.width_mm;
  rect::Quad q = corners;
  if (camera_) {
    // Undistorted pixels of an ideal camera with the calibrated fx (fx = fy assumed by the solvers).
    so.principal_point = {camera_->cx, camera_->cy};
    for (auto& p : q) {
      double xn, yn;
      camera_->normalized_from_pixel(p[0], p[1], xn, yn);
      p = cv::Vec2d(camera_->fx * xn + camera_->cx, camera_->fx * yn + camera_->cy);
    }
  } else {
    so.principal_point = {(image_size.width - 1) / 2.0, (image_size.height - 1) / 2.0};  // SPEC §3
  }
  r.principal_point = so.principal_point;
  if (camera_) {
    r.solution = rect::solve_known_focal(q, camera_->fx, so, o_.aspect);
  } else {
    r.self_calibrated = true;
    r.solution = rect::solve_clc(q, so);
    if (r.solution.ok()) {
      r.solution.sigma_f_px = rect::predicted_sigma_f(q, so, o_.corner_sigma_px);
      if (!(r.solution.sigma_f_px <= o_.max_sigma_f * r.solution.f_px)) {
        r.status = "uncertain";
        r.reason = rect::explain(rect::Status::uncertain) + ": predicted sigma of f " +
                   (std::isfinite(r.solution.sigma_f_px) ? fmt(100 * r.solution.sigma_f_px / r.solution.f_px, 2) + " %" : std::string("unbounded")) +
                   " (at most " + fmt(100 * o_.max_sigma_f, 1) + " %); give the camera, or view the rectangle more obliquely";
        return r;
      }
      if (o_.aspect > 0) {
        // The aspect known too: the pose by IPPE at the focal length found.
        const double sf = r.solution.sigma_f_px;
        rect::Solution p = rect::solve_known_focal(q, r.solution.f_px, so, o_.aspect);
        if (p.ok()) {
          p.sigma_f_px = sf;
          r.solution = p;
          r.solution.method = "clc+ippe";
        }
      }
    }
  }
  if (r.solution.ok()) {
    r.status = "ok";
    return r;
  }
  switch (r.solution.status) {
    case rect::Status::fronto_parallel:
    case rect::Status::side_parallel:
    case rect::Status::parallelogram:
    case rect::Status::principal_ray_parallel: r.status = "unobservable"; break;
    default: r.status = "not_a_rectangle";
  }
  r.reason = rect::explain(r.solution.status);
  return r;
}

RectResult RectReader::read(const cv::Mat& grey, const std::optional<rect::Quad>& given) const {
  const auto t0 = std::chrono::steady_clock::now();
  RectResult r;
  QuadCandidate cand;
  if (given) {
    cand.corners = *given;
    if (o_.refine_given) {
      rect::Quad q = *given;
      if (refine_quad(grey, q, 4, &cand)) cand.corners = q;
    }
  } else {
    const auto found = detect_quads(grey, o_.detect);
    if (found.empty()) {
      r.reason = "no rectangle found (no convex quadrilateral with four straight, contrasted sides)";
      r.principal_point = {(grey.cols - 1) / 2.0, (grey.rows - 1) / 2.0};
      r.time_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      return r;
    }
    cand = found.front();
  }
  r = solve(cand.corners, grey.size());
  if (!given && r.status == "ok") {
    // A detected quad has no labels of its own: V0V1 the longer side and
    // the camera on the +Z side of the rectangle (so --width-mm is the long side).
    if (r.solution.camera_rect[2] < 0) {
      const rect::Quad c = cand.corners;
      cand.corners = rect::Quad{c[0], c[3], c[2], c[1]};
      r = solve(cand.corners, grey.size());
    }
    if (r.status == "ok" && r.solution.aspect < 1) {
      const rect::Quad c = cand.corners;
      cand.corners = rect::Quad{c[1], c[2], c[3], c[0]};
      r = solve(cand.corners, grey.size());
    }
  }
  r.quad = cand;
  r.detected = !given;
  r.time_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

nlohmann::json RectResult::to_json(const std::string& image) const {
  nlohmann::json j = {{"image", image}, {"status", status}};
  if (!reason.empty()) j["reason"] = reason;
  if (status == "no_rect") {
    j["time_ms"] = time_ms;
    return j;
  }
  nlohmann::json q = nlohmann::json::array();
  for (const auto& p : quad.corners) q.push_back({p[0], p[1]});
  j["quad"] = q;
  j["detected"] = detected;
  if (detected) {
    j["support"] = quad.support;
    j["contrast"] = quad.contrast;
    j["edge_residual_px"] = quad.residual_px;
  }
  j["principal_point"] = {principal_point[0], principal_point[1]};
  j["self_calibrated"] = self_calibrated;
  const rect::Solution& s = solution;
  if (s.sigma_f_px >= 0 && std::isfinite(s.sigma_f_px)) j["focal_sigma_px"] = s.sigma_f_px;
  if (status != "ok") {
    j["time_ms"] = time_ms;
    return j;
  }
  j["method"] = s.method;
  j["focal_px"] = s.f_px;
  j["aspect"] = s.aspect;
  j["units"] = s.units > 0 ? "mm" : "half-diagonal";
  j["width"] = s.width;
  j["height"] = s.height;
  // The camera in the rectangle's frame (centre, X along V0->V1, Y along V1->V2, Z = X x Y).
  const cv::Vec3d axis = s.R.t() * cv::Vec3d(0, 0, 1);  // optical axis in the rectangle frame
  const double tilt = std::acos(std::min(1.0, std::abs(axis[2]))) * 180 / std::numbers::pi;
  nlohmann::json rot = nlohmann::json::array();
  for (int a = 0; a < 3; ++a) rot.push_back({s.R(a, 0), s.R(a, 1), s.R(a, 2)});
  j["camera"] = {{"x", s.camera_rect[0]},
                 {"y", s.camera_rect[1]},
                 {"z", s.camera_rect[2]},
                 {"distance", s.distance()},
                 {"tilt_deg", tilt},
                 {"optical_axis", {axis[0], axis[1], axis[2]}},
                 {"rect_to_camera", rot}};
  j["time_ms"] = time_ms;
  return j;
}

cv::Mat RectReader::overlay(const cv::Mat& grey, const RectResult& r) const {
  cv::Mat out;
  cv::cvtColor(grey, out, cv::COLOR_GRAY2BGR);
  const cv::Scalar colour = r.status == "ok" ? cv::Scalar(60, 200, 60) : cv::Scalar(40, 160, 230);
  if (r.status != "no_rect") {
    std::vector<cv::Point> pts;
    for (const auto& p : r.quad.corners) pts.emplace_back(static_cast<int>(std::lround(p[0] * 16)), static_cast<int>(std::lround(p[1] * 16)));
    cv::polylines(out, std::vector<std::vector<cv::Point>>{pts}, true, colour, 2, cv::LINE_AA, 4);
    for (int i = 0; i < 4; ++i)
      cv::putText(out, std::to_string(i), cv::Point(pts[static_cast<std::size_t>(i)].x / 16 + 6, pts[static_cast<std::size_t>(i)].y / 16 - 6), cv::FONT_HERSHEY_SIMPLEX, 0.6,
                  colour, 2, cv::LINE_AA);
  }
  cv::drawMarker(out, cv::Point(static_cast<int>(std::lround(r.principal_point[0])), static_cast<int>(std::lround(r.principal_point[1]))), cv::Scalar(230, 80, 80),
                 cv::MARKER_CROSS, 16, 1);
  std::string text = r.status;
  if (r.status == "ok") text += "  f " + fmt(r.solution.f_px, 1) + " px  aspect " + fmt(r.solution.aspect, 3) + "  distance " + fmt(r.solution.distance(), 1);
  cv::putText(out, text, cv::Point(10, 24), cv::FONT_HERSHEY_SIMPLEX, 0.6, colour, 2, cv::LINE_AA);
  return out;
}

cv::Mat RectReader::rectified(const cv::Mat& grey, const RectResult& r, int out_width) const {
  if (r.status != "ok") return {};
  rect::SolveOptions so;
  so.principal_point = r.principal_point;
  const cv::Matx33d H = rect::rectification(r.solution, so, out_width);
  cv::Mat src = grey;
  if (camera_ && (camera_->distorted() || camera_->fy != camera_->fx)) {
    // The solution lives in undistorted pixels with fx on both axes.
    const cv::Matx33d K(camera_->fx, 0, camera_->cx, 0, camera_->fy, camera_->cy, 0, 0, 1);
    const cv::Matx33d Kn(camera_->fx, 0, camera_->cx, 0, camera_->fx, camera_->cy, 0, 0, 1);
    cv::Mat map1, map2;
    cv::initUndistortRectifyMap(K, cv::Mat(1, 5, CV_64F, const_cast<double*>(camera_->dist.data())), cv::noArray(), Kn, grey.size(), CV_32FC1, map1, map2);
    cv::remap(grey, src, map1, map2, cv::INTER_LINEAR);
  }
  cv::Mat out;
  const int h = std::max(1, static_cast<int>(std::lround(out_width / r.solution.aspect)));
  cv::warpPerspective(src, out, cv::Mat(H), cv::Size(out_width, h), cv::INTER_LINEAR | cv::WARP_INVERSE_MAP, cv::BORDER_CONSTANT, cv::Scalar(0));
  return out;
}

}  // namespace guidepath::decode
