// §1 of CLC.md: the line camera, a segment whose midpoint lies on the
// principal axis, seen in the plane of the segment and the axis.
#include <cmath>

#include "common/rectangle.h"

namespace guidepath::rect {

LineCamera project_line_camera(double f, double D, double theta, double s) {
  LineCamera lc;
  lc.a = f * s * std::sin(theta) / (D + s * std::cos(theta));
  lc.b = f * s * std::sin(theta) / (D - s * std::cos(theta));
  return lc;
}

// (L1): 1/a - 1/b = 2 cos(theta) / (f sin(theta)) (with s = 1), hence cot = f (b - a) / (2ab) = f rho / H.
double LineCamera::cot_theta(double f) const { return f * rho() / harmonic(); }

// (L2): 1/a + 1/b = 2 D / (f s sin(theta)).
double LineCamera::distance(double f) const {
  const double c = cot_theta(f);
  return f / (harmonic() * std::sqrt(1 + c * c));
}

// (L3) cos(theta) = D rho fixes D for each theta: the admissible camera
// centres, (-D cos(theta), D sin(theta)) in the segment frame, lie on the
// circle x^2 + y^2 + x / rho = 0 through M (CLC.md writes y = -D sin(theta)
// for the opposite orientation of y).
cv::Vec2d LineCamera::centre_on_locus(double theta) const {
  const double D = std::cos(theta) / rho();
  return {-D * std::cos(theta), D * std::sin(theta)};
}

}  // namespace guidepath::rect
