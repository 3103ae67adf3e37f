// CLC.md §5, "when the camera is calibrated": with f known the problem is
// over-determined by one, so the minimal solver is not used. The normal comes
// from the vanishing line and K, the corners are back-projected, a rectangle
// is fitted, and the fit is refined over the eight reprojection residuals
// (rotation, translation, aspect; the scale fixed). With the aspect known
// too it is planar PnP: IPPE (Collins & Bartoli 2014), refined.
#include <cmath>
#include <opencv2/calib3d.hpp>

#include "common/rectangle.h"

namespace guidepath::rect {

namespace {

// Rectangle corners in the rectangle frame for aspect r at the solution's scale.
std::array<cv::Vec3d, 4> model_corners(double r, double width_mm) {
  double w, h;
  if (width_mm > 0) {
    w = width_mm;
    h = width_mm / r;
  } else {  // half-diagonal 1
    w = 2 * r / std::sqrt(1 + r * r);
    h = 2 / std::sqrt(1 + r * r);
  }
  return {cv::Vec3d(-w / 2, -h / 2, 0), cv::Vec3d(w / 2, -h / 2, 0), cv::Vec3d(w / 2, h / 2, 0), cv::Vec3d(-w / 2, h / 2, 0)};
}

Solution from_pose(const cv::Matx33d& R, const cv::Vec3d& t, double r, const SolveOptions& o, double f_px) {
  Solution s;
  const auto P = model_corners(r, o.width_mm);
  for (int i = 0; i < 4; ++i) s.corners_cam[static_cast<std::size_t>(i)] = R * P[static_cast<std::size_t>(i)] + t;
  s.R = R;
  s.centre_cam = t;
  s.camera_rect = -(R.t() * t);
  s.aspect = r;
  s.width = 2 * P[1][0];
  s.height = 2 * P[2][1];
  s.units = o.width_mm > 0 ? 1 : 0;
  s.f_px = f_px;
  s.status = Status::ok;
  // A sliver of a quad can drive the fit to a degenerate rectangle: refuse
  // what no camera in front of a real rectangle gives.
  if (!(r > 1e-6 && r < 1e6) || !std::isfinite(t[0]) || !std::isfinite(t[1]) || !std::isfinite(t[2])) s.status = Status::not_a_rectangle;
  for (const auto& v : s.corners_cam)
    if (!(v[2] > 0) || !std::isfinite(v[0]) || !std::isfinite(v[1])) s.status = Status::not_a_rectangle;
  return s;
}

// Reprojection residuals (pixels) of the parameters p = (rvec, t, log r).
void residuals(const double* p, int np, double fixed_r, const Quad& q, double f, const SolveOptions& o, double* out) {
  cv::Matx33d R;
  cv::Rodrigues(cv::Vec3d(p[0], p[1], p[2]), R);
  const cv::Vec3d t(p[3], p[4], p[5]);
  const double r = np == 7 ? std::exp(p[6]) : fixed_r;
  const auto P = model_corners(r, o.width_mm);
  for (int i = 0; i < 4; ++i) {
    const cv::Vec3d X = R * P[static_cast<std::size_t>(i)] + t;
    out[2 * i] = f * X[0] / X[2] + o.principal_point[0] - q[static_cast<std::size_t>(i)][0];
    out[2 * i + 1] = f * X[1] / X[2] + o.principal_point[1] - q[static_cast<std::size_t>(i)][1];
  }
}

// Levenberg-Marquardt with a forward-difference Jacobian: 8 residuals, 6 or 7 parameters.
void refine(double* p, int np, double fixed_r, const Quad& q, double f, const SolveOptions& o) {
  double r0[8], r1[8];
  auto cost = [](const double* r) {
    double c = 0;
    for (int i = 0; i < 8; ++i) c += r[i] * r[i];
    return c;
  };
  residuals(p, np, fixed_r, q, f, o, r0);
  double c0 = cost(r0), lambda = 1e-3;
  for (int it = 0; it < 30 && c0 > 1e-24; ++it) {
    cv::Mat J(8, np, CV_64F);
    for (int k = 0; k < np; ++k) {
      double pk[7];
      std::copy(p, p + np, pk);
      const double h = 1e-7 * std::max(1.0, std::abs(p[k]));
      pk[k] += h;
      residuals(pk, np, fixed_r, q, f, o, r1);
      for (int i = 0; i < 8; ++i) J.at<double>(i, k) = (r1[i] - r0[i]) / h;
    }
    const cv::Mat r(8, 1, CV_64F, r0);
    const cv::Mat A = J.t() * J, b = -(J.t() * r);
    bool improved = false;
    for (int tries = 0; tries < 10; ++tries) {
      cv::Mat Ad = A.clone();
      for (int k = 0; k < np; ++k) Ad.at<double>(k, k) *= 1 + lambda;
      cv::Mat d;
      if (!cv::solve(Ad, b, d, cv::DECOMP_CHOLESKY)) {
        lambda *= 10;
        continue;
      }
      double pn[7];
      for (int k = 0; k < np; ++k) pn[k] = p[k] + d.at<double>(k);
      residuals(pn, np, fixed_r, q, f, o, r1);
      const double c1 = cost(r1);
      if (c1 < c0) {
        std::copy(pn, pn + np, p);
        std::copy(r1, r1 + 8, r0);
        const double gain = c0 - c1;
        c0 = c1;
        lambda = std::max(lambda / 10, 1e-12);
        improved = gain > 1e-15 * (c0 + 1e-30);
        break;
      }
      lambda *= 10;
    }
    if (!improved) break;
  }
}

}  // namespace

Solution solve_known_focal(const Quad& q, double f_px, const SolveOptions& o, double aspect) {
  Solution s;
  s.method = aspect > 0 ? "ippe" : "known_f";
  if (!check_quad(q).empty() || !(f_px > 0)) return s;
  double scale = 0;
  const std::array<cv::Vec3d, 4> g = normalised(q, o, scale);
  const double f = f_px / scale;
  Solution init;
  if (aspect > 0) {
    // IPPE returns the plane pose; a half-diagonal of 1 or the given width fixes the scale.
    const auto P = model_corners(aspect, o.width_mm);
    std::vector<cv::Point3d> obj;
    std::vector<cv::Point2d> img;
    for (int i = 0; i < 4; ++i) {
      obj.emplace_back(P[static_cast<std::size_t>(i)][0], P[static_cast<std::size_t>(i)][1], 0);
      img.emplace_back(q[static_cast<std::size_t>(i)][0], q[static_cast<std::size_t>(i)][1]);
    }
    const cv::Matx33d K(f_px, 0, o.principal_point[0], 0, f_px, o.principal_point[1], 0, 0, 1);
    cv::Vec3d rvec, tvec;
    if (!cv::solvePnP(obj, img, K, cv::noArray(), rvec, tvec, false, cv::SOLVEPNP_IPPE)) return s;
    double p[6] = {rvec[0], rvec[1], rvec[2], tvec[0], tvec[1], tvec[2]};
    refine(p, 6, aspect, q, f_px, o);
    cv::Matx33d R;
    cv::Rodrigues(cv::Vec3d(p[0], p[1], p[2]), R);
    Solution r = from_pose(R, cv::Vec3d(p[3], p[4], p[5]), aspect, o, f_px);
    r.method = "ippe";
    return r;
  }
  cv::Vec3d wa = g[0].cross(g[1]).cross(g[3].cross(g[2]));
  cv::Vec3d wb = g[1].cross(g[2]).cross(g[0].cross(g[3]));
  cv::Vec3d ell = wa.cross(wb);
  cv::Vec3d n(f * ell[0], f * ell[1], ell[2]);
  if (!(cv::norm(n) > 0)) return s;
  init = reconstruct(g, f, n / cv::norm(n), o, scale);
  if (!init.ok()) {
    s.status = init.status;
    return s;
  }
  cv::Vec3d rvec;
  cv::Rodrigues(init.R, rvec);
  double p[7] = {rvec[0], rvec[1], rvec[2], init.centre_cam[0], init.centre_cam[1], init.centre_cam[2], std::log(init.aspect)};
  refine(p, 7, 0, q, f_px, o);
  cv::Matx33d R;
  cv::Rodrigues(cv::Vec3d(p[0], p[1], p[2]), R);
  Solution r = from_pose(R, cv::Vec3d(p[3], p[4], p[5]), std::exp(p[6]), o, f_px);
  r.method = "known_f";
  return r;
}

}  // namespace guidepath::rect
