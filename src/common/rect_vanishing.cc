// §5 of CLC.md: the standard solver. The side vanishing points w_a, w_b
// back-project to orthogonal directions, which fixes f with the principal
// point known (Hartley & Zisserman); the vanishing line and K give the
// plane's normal.
#include <cmath>

#include "common/rectangle.h"

namespace guidepath::rect {

Solution solve_vp(const Quad& q, const SolveOptions& o) {
  Solution s;
  s.method = "vp";
  if (!check_quad(q).empty()) return s;
  double scale = 0;
  const std::array<cv::Vec3d, 4> g = normalised(q, o, scale);
  cv::Vec3d wa = g[0].cross(g[1]).cross(g[3].cross(g[2]));
  cv::Vec3d wb = g[1].cross(g[2]).cross(g[0].cross(g[3]));
  wa /= cv::norm(wa);
  wb /= cv::norm(wb);
  const Status deg = classify_views(wa, wb, g);
  if (deg != Status::ok) {
    s.status = deg;
    return s;
  }
  // K^-1 w_a . K^-1 w_b = 0 with K = diag(f, f, 1) on normalised coordinates.
  const double f2 = -(wa[0] * wb[0] + wa[1] * wb[1]) / (wa[2] * wb[2]);
  if (!(f2 > 0) || !std::isfinite(f2)) {
    s.status = Status::not_a_rectangle;
    return s;
  }
  const double f = std::sqrt(f2);
  const cv::Vec3d ell = wa.cross(wb);
  const cv::Vec3d n(f * ell[0], f * ell[1], ell[2]);  // K^T l
  Solution r = reconstruct(g, f, n / cv::norm(n), o, scale);
  r.method = "vp";
  return r;
}

}  // namespace guidepath::rect
