// What the rectangle solvers share: input checks, the degenerate views of
// CLC.md §6, the reconstruction from a plane normal (§4.4) and the
// rectification homography (§4.5).
#include <algorithm>
#include <cmath>
#include <numbers>

#include "common/rectangle.h"

namespace guidepath::rect {

const char* to_string(Status s) {
  switch (s) {
    case Status::ok: return "ok";
    case Status::invalid_quad: return "invalid_quad";
    case Status::fronto_parallel: return "fronto_parallel";
    case Status::side_parallel: return "side_parallel";
    case Status::parallelogram: return "parallelogram";
    case Status::principal_ray_parallel: return "principal_ray_parallel";
    case Status::not_a_rectangle: return "not_a_rectangle";
    case Status::uncertain: return "uncertain";
  }
  return "?";
}

std::string explain(Status s) {
  switch (s) {
    case Status::ok: return "solved";
    case Status::invalid_quad: return "the corners are not a convex quadrilateral in cyclic order";
    case Status::fronto_parallel: return "the rectangle is seen face on: the focal length is unobservable (give the camera, or tilt it)";
    case Status::side_parallel: return "a side of the rectangle is parallel to the image plane: the focal length is unobservable (turn the camera about its axis, or give the camera)";
    case Status::parallelogram: return "the image is a parallelogram (an affine view): the focal length is unobservable";
    case Status::principal_ray_parallel: return "the principal ray is parallel to the rectangle's plane: the centered proxy is at infinity";
    case Status::not_a_rectangle: return "no rectangle with this principal point projects to these corners (a wrong corner, or a cropped image)";
    case Status::uncertain: return "the focal length is too uncertain in this view (a weak perspective, a side nearly parallel to the image)";
  }
  return "?";
}

std::string check_quad(const Quad& q) {
  for (int i = 0; i < 4; ++i)
    if (!std::isfinite(q[static_cast<std::size_t>(i)][0]) || !std::isfinite(q[static_cast<std::size_t>(i)][1]))
      return "corner " + std::to_string(i) + " is not a finite number";
  double size = 0;
  for (int i = 0; i < 4; ++i)
    for (int j = i + 1; j < 4; ++j) size = std::max(size, cv::norm(q[static_cast<std::size_t>(i)] - q[static_cast<std::size_t>(j)]));
  for (int i = 0; i < 4; ++i)
    for (int j = i + 1; j < 4; ++j)
      if (!(cv::norm(q[static_cast<std::size_t>(i)] - q[static_cast<std::size_t>(j)]) > 1e-9 * std::max(size, 1.0)))
        return "corners " + std::to_string(i) + " and " + std::to_string(j) + " coincide";
  int sign = 0;
  for (int i = 0; i < 4; ++i) {
    const cv::Vec2d a = q[static_cast<std::size_t>((i + 3) % 4)], b = q[static_cast<std::size_t>(i)], c = q[static_cast<std::size_t>((i + 1) % 4)];
    const cv::Vec2d e1 = b - a, e2 = c - b;
    const double cr = e1[0] * e2[1] - e1[1] * e2[0];
    if (std::abs(cr) <= 1e-9 * cv::norm(e1) * cv::norm(e2))
      return "corners " + std::to_string((i + 3) % 4) + ", " + std::to_string(i) + " and " + std::to_string((i + 1) % 4) + " are collinear";
    const int sg = cr > 0 ? 1 : -1;
    if (sign == 0) sign = sg;
    else if (sg != sign) {
      // A convex quad turns the same way at every corner; a bow tie
      // alternates, a non-convex quad turns once the other way.
      int same = 0;
      for (int k = 0; k < 4; ++k) {
        const cv::Vec2d ak = q[static_cast<std::size_t>((k + 3) % 4)], bk = q[static_cast<std::size_t>(k)], ck = q[static_cast<std::size_t>((k + 1) % 4)];
        const cv::Vec2d f1 = bk - ak, f2 = ck - bk;
        if ((f1[0] * f2[1] - f1[1] * f2[0] > 0) == (sign > 0)) ++same;
      }
      return same == 2 ? "the quadrilateral crosses itself (corners not in cyclic order)" : "the quadrilateral is not convex (at corner " + std::to_string(i) + ")";
    }
  }
  return {};
}

Quad cyclic_order(const Quad& q) {
  cv::Vec2d c(0, 0);
  for (const auto& p : q) c += p / 4.0;
  std::array<std::pair<double, int>, 4> a;
  for (int i = 0; i < 4; ++i) {
    const cv::Vec2d d = q[static_cast<std::size_t>(i)] - c;
    a[static_cast<std::size_t>(i)] = {std::atan2(d[1], d[0]), i};
  }
  std::sort(a.begin(), a.end());
  Quad r;
  // Start at the input's q0 so a quad already in order keeps its labels.
  int start = 0;
  for (int i = 0; i < 4; ++i)
    if (a[static_cast<std::size_t>(i)].second == 0) start = i;
  for (int i = 0; i < 4; ++i) r[static_cast<std::size_t>(i)] = q[static_cast<std::size_t>(a[static_cast<std::size_t>((start + i) % 4)].second)];
  return r;
}

std::array<cv::Vec3d, 4> normalised(const Quad& q, const SolveOptions& o, double& scale) {
  scale = o.norm_scale > 0 ? o.norm_scale : 1000;
  std::array<cv::Vec3d, 4> g;
  for (int i = 0; i < 4; ++i) {
    const cv::Vec2d d = (q[static_cast<std::size_t>(i)] - o.principal_point) / scale;
    g[static_cast<std::size_t>(i)] = cv::Vec3d(d[0], d[1], 1);
  }
  return g;
}

Status classify_views(const cv::Vec3d& wa, const cv::Vec3d& wb, const std::array<cv::Vec3d, 4>& g) {
  // A vanishing point at infinity: the two image sides are parallel. wa and
  // wb are unit vectors, so |w_z| is about the sine of the angle between
  // the sides (for sides of normalised length about 1).
  const double eps = 1e-10;
  const bool a_inf = std::abs(wa[2]) < eps, b_inf = std::abs(wb[2]) < eps;
  if (a_inf && b_inf) {
    const cv::Vec3d s01 = g[1] - g[0], s12 = g[2] - g[1];
    const double c = s01.dot(s12) / (cv::norm(s01) * cv::norm(s12));
    return std::abs(c) < 1e-9 ? Status::fronto_parallel : Status::parallelogram;
  }
  if (a_inf || b_inf) return Status::side_parallel;
  return Status::ok;
}

Solution reconstruct(const std::array<cv::Vec3d, 4>& g, double f_norm, const cv::Vec3d& n, const SolveOptions& o, double norm_scale) {
  Solution s;
  std::array<cv::Vec3d, 4> V;
  for (int i = 0; i < 4; ++i) {
    const cv::Vec3d r(g[static_cast<std::size_t>(i)][0], g[static_cast<std::size_t>(i)][1], f_norm);
    const double d = n.dot(r);
    if (!(std::abs(d) > 0)) {
      s.status = Status::principal_ray_parallel;
      return s;
    }
    V[static_cast<std::size_t>(i)] = r / d;  // on n.X = 1
  }
  // All four corners on one side of the camera, in front after the sign fix
  // (a reflected proxy gives the normal's opposite sign).
  if (V[0][2] < 0)
    for (auto& v : V) v = -v;
  for (const auto& v : V)
    if (!(v[2] > 0)) {
      s.status = Status::not_a_rectangle;
      return s;
    }
  cv::Vec3d X = (V[1] - V[0]) + (V[2] - V[3]);
  const cv::Vec3d Yraw = (V[2] - V[1]) + (V[3] - V[0]);
  X /= cv::norm(X);
  cv::Vec3d Z = X.cross(Yraw);
  Z /= cv::norm(Z);
  const cv::Vec3d Y = Z.cross(X);
  double width = ((V[1] - V[0]) + (V[2] - V[3])).dot(X) / 2;
  double height = ((V[2] - V[1]) + (V[3] - V[0])).dot(Y) / 2;
  const double half_diag = (cv::norm(V[2] - V[0]) + cv::norm(V[3] - V[1])) / 4;
  const double k = o.width_mm > 0 ? o.width_mm / width : 1 / half_diag;
  s.units = o.width_mm > 0 ? 1 : 0;
  cv::Vec3d M(0, 0, 0);
  for (int i = 0; i < 4; ++i) {
    s.corners_cam[static_cast<std::size_t>(i)] = V[static_cast<std::size_t>(i)] * k;
    M += s.corners_cam[static_cast<std::size_t>(i)] / 4.0;
  }
  s.width = width * k;
  s.height = height * k;
  s.aspect = width / height;
  s.R = cv::Matx33d(X[0], Y[0], Z[0], X[1], Y[1], Z[1], X[2], Y[2], Z[2]);
  s.centre_cam = M;
  s.camera_rect = -(s.R.t() * M);
  s.f_px = f_norm * norm_scale;
  s.status = Status::ok;
  return s;
}

cv::Matx33d rectification(const Solution& s, const SolveOptions& o, int out_width) {
  const double out_height = out_width / s.aspect;
  const cv::Matx33d K(s.f_px, 0, o.principal_point[0], 0, s.f_px, o.principal_point[1], 0, 0, 1);
  const cv::Vec3d a = (s.corners_cam[1] - s.corners_cam[0]) / out_width, b = (s.corners_cam[3] - s.corners_cam[0]) / out_height;
  const cv::Vec3d& c = s.corners_cam[0];
  const cv::Matx33d B(a[0], b[0], c[0], a[1], b[1], c[1], a[2], b[2], c[2]);
  return K * B;
}

double rotation_error_deg(const cv::Matx33d& a, const cv::Matx33d& b) {
  const cv::Matx33d d = a.t() * b;
  const double sx = d(2, 1) - d(1, 2), sy = d(0, 2) - d(2, 0), sz = d(1, 0) - d(0, 1);
  const double sn = std::sqrt(sx * sx + sy * sy + sz * sz) / 2;
  const double cs = (d(0, 0) + d(1, 1) + d(2, 2) - 1) / 2;
  return std::atan2(sn, cs) * 180 / std::numbers::pi;
}

}  // namespace guidepath::rect
