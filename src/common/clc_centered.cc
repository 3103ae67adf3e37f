// §2 of CLC.md: coupled line cameras for a centered quad. Each scene
// diagonal is one line camera (§1); both share the centre of projection,
// the principal axis through the rectangle centre, the distance D and the
// focal length, which gives f, D, the tilt of each diagonal and the angle
// between them in closed form.
#include <algorithm>
#include <cmath>

#include "common/rectangle.h"

namespace guidepath::rect {

CenteredClc solve_centered(const Quad& u) {
  CenteredClc r;
  const double l[4] = {cv::norm(u[0]), cv::norm(u[1]), cv::norm(u[2]), cv::norm(u[3])};
  for (double li : l)
    if (!(li > 0) || !std::isfinite(li)) return r;  // a corner at the principal point
  const double scale = (l[0] + l[1] + l[2] + l[3]) / 4;
  r.H0 = 2 * l[0] * l[2] / (l[0] + l[2]);
  r.H1 = 2 * l[1] * l[3] / (l[1] + l[3]);
  r.rho0 = (l[2] - l[0]) / (l[0] + l[2]);
  r.rho1 = (l[3] - l[1]) / (l[1] + l[3]);
  // Differences of squares as products (CLC.md §6, numerical hygiene).
  const double num = (r.H0 - r.H1) * (r.H0 + r.H1);
  const double den = (r.rho1 - r.rho0) * (r.rho1 + r.rho0);
  r.delta = num * den;
  const double eps = 1e-12;
  const bool num0 = std::abs(num) <= eps * scale * scale, den0 = std::abs(den) <= eps;
  if (num0 && den0) {
    // 0/0: the two diagonals are alike; no tilt at all, or a tilt about an
    // axis parallel to a side (the mirror-symmetric case).
    r.status = std::abs(r.rho0) <= 1e-9 && std::abs(r.rho1) <= 1e-9 ? Status::fronto_parallel : Status::side_parallel;
    return r;
  }
  if (den0) {
    r.status = Status::parallelogram;  // f = infinity: an affine view
    return r;
  }
  if (!(r.delta > 0)) {
    r.status = Status::not_a_rectangle;
    return r;
  }
  const double f2 = num / den;
  r.f = std::sqrt(f2);
  r.D = 1 / std::sqrt(r.rho0 * r.rho0 + r.H0 * r.H0 / f2);
  const double H[2] = {r.H0, r.H1}, rho[2] = {r.rho0, r.rho1};
  cv::Vec3d e[2];
  double theta[2];
  for (int k = 0; k < 2; ++k) {
    double c = r.D * rho[k], s = r.D * H[k] / r.f;  // (L3) and (L2)
    const double n = std::hypot(c, s);
    c /= n;
    s /= n;
    theta[k] = std::atan2(s, c);
    const cv::Vec2d d = u[static_cast<std::size_t>(k)] - u[static_cast<std::size_t>(k + 2)];
    const cv::Vec2d t = d / cv::norm(d);
    e[k] = cv::Vec3d(s * t[0], s * t[1], c);
  }
  r.theta0 = theta[0];
  r.theta1 = theta[1];
  r.e0 = e[0];
  r.e1 = e[1];
  r.phi = std::acos(std::clamp(e[0].dot(e[1]), -1.0, 1.0));
  r.aspect = std::tan(r.phi / 2);
  r.status = Status::ok;
  return r;
}

}  // namespace guidepath::rect
