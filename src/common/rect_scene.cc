// The forward model of a camera and a rectangle (rect_scene.h).
#include "common/rect_scene.h"

#include <cmath>
#include <numbers>

namespace guidepath::rect {

cv::Vec3d Scene::corner(int i) const {
  const double sx = (i == 1 || i == 2) ? 0.5 : -0.5, sy = (i >= 2) ? 0.5 : -0.5;
  return {sx * w, sy * h, 0};
}

bool Scene::project(const cv::Vec3d& p, cv::Vec2d& px) const {
  const cv::Vec3d X = camera_from_rect(p);
  if (!(X[2] > 0)) return false;
  px = cv::Vec2d(f_px * X[0] / X[2] + principal_point[0], f_px * X[1] / X[2] + principal_point[1]);
  return true;
}

Quad Scene::quad() const {
  Quad q;
  for (int i = 0; i < 4; ++i) project(corner(i), q[static_cast<std::size_t>(i)]);
  return q;
}

bool Scene::in_front() const {
  for (int i = 0; i < 4; ++i)
    if (!(camera_from_rect(corner(i))[2] > 0)) return false;
  return true;
}

bool Scene::inside(double margin_px) const {
  if (!in_front()) return false;
  for (const auto& p : quad())
    if (p[0] < margin_px || p[1] < margin_px || p[0] > width_px - 1 - margin_px || p[1] > height_px - 1 - margin_px) return false;
  return true;
}

double Scene::side_angle_deg() const {
  // A side direction d (camera frame) makes asin(|d_z|) with the image plane.
  const double ax = std::asin(std::min(1.0, std::abs(R(2, 0)))), ay = std::asin(std::min(1.0, std::abs(R(2, 1))));
  return std::min(ax, ay) * 180 / std::numbers::pi;
}

double Scene::angular_size_deg() const {
  const Quad q = quad();
  const double d = std::max(cv::norm(q[2] - q[0]), cv::norm(q[3] - q[1]));
  return d / f_px * 180 / std::numbers::pi;
}

double Scene::tilt_deg() const { return std::acos(std::min(1.0, std::abs(R(2, 2)))) * 180 / std::numbers::pi; }

cv::Matx33d look_at(const cv::Vec3d& C, const cv::Vec3d& target, double roll_rad) {
  const cv::Vec3d z = cv::normalize(target - C);
  // Any reference not parallel to the axis; roll turns the result.
  const cv::Vec3d ref = std::abs(z[2]) < 0.9 ? cv::Vec3d(0, 0, 1) : cv::Vec3d(0, 1, 0);
  cv::Vec3d x0 = cv::normalize(ref.cross(z));
  cv::Vec3d y0 = z.cross(x0);
  const cv::Vec3d x = std::cos(roll_rad) * x0 + std::sin(roll_rad) * y0;
  const cv::Vec3d y = z.cross(x);
  return cv::Matx33d(x[0], x[1], x[2], y[0], y[1], y[2], z[0], z[1], z[2]);  // rows: camera axes in the rectangle frame
}

Scene random_view(std::mt19937_64& rng, bool centered) {
  std::uniform_real_distribution<double> U(0, 1);
  const double pi = std::numbers::pi;
  for (;;) {
    Scene s;
    s.f_px = 500 + 2000 * U(rng);
    const double r = std::exp(std::log(0.25) + std::log(16.0) * U(rng));
    s.w = 2 * r / std::sqrt(1 + r * r);
    s.h = 2 / std::sqrt(1 + r * r);
    const double tilt = (5 + 70 * U(rng)) * pi / 180, azimuth = 2 * pi * U(rng), roll = 2 * pi * U(rng);
    const cv::Vec3d target = centered ? cv::Vec3d(0, 0, 0) : cv::Vec3d((U(rng) - 0.5) * s.w, (U(rng) - 0.5) * s.h, 0);
    const double diag_px = 200 + 700 * U(rng);
    const double dist = s.f_px * 2 / diag_px;  // a half-diagonal of 1 spans about diag_px
    const cv::Vec3d dir(std::sin(tilt) * std::cos(azimuth), std::sin(tilt) * std::sin(azimuth), std::cos(tilt));
    s.C = target + dist * dir;
    s.R = look_at(s.C, target, roll);
    if (!s.inside()) continue;
    const Quad q = s.quad();
    const double d = std::max(cv::norm(q[2] - q[0]), cv::norm(q[3] - q[1]));
    if (d < 200 || d > 900) continue;
    return s;
  }
}

}  // namespace guidepath::rect
