// §4 of CLC.md: an off-centered quad becomes centered by translating the
// scene rectangle within its plane until its centre lies on the principal
// ray; in the image that is an elation with the vanishing line as its axis
// (§4.2, the homography form), then §2 on the proxy and back to the real
// rectangle (§4.4).
#include <cmath>

#include "common/rectangle.h"

namespace guidepath::rect {

namespace {
cv::Vec3d unit(const cv::Vec3d& v) {
  const double n = cv::norm(v);
  return n > 0 ? v / n : v;
}
}  // namespace

Proxy centered_proxy(const std::array<cv::Vec3d, 4>& g) {
  Proxy p;
  p.wa = unit(g[0].cross(g[1]).cross(g[3].cross(g[2])));
  p.wb = unit(g[1].cross(g[2]).cross(g[0].cross(g[3])));
  p.ell = unit(p.wa.cross(p.wb));
  p.m = g[0].cross(g[2]).cross(g[1].cross(g[3]));
  if (!(std::abs(p.m[2]) > 0)) return p;  // diagonals parallel: not a convex quad
  p.m /= p.m[2];
  const cv::Vec3d o(0, 0, 1);
  const double ell_o = p.ell.dot(o), ell_m = p.ell.dot(p.m);
  // The proxy lies at infinity when the principal ray is parallel to the plane.
  if (std::abs(ell_o) < 1e-10) {
    p.status = Status::principal_ray_parallel;
    return p;
  }
  if (!(std::abs(ell_m) > 0)) return p;
  // v = o / (kappa l.o) - m / (l.m), E = I + v l^T: E m is on the principal
  // ray. kappa < 1 shrinks the proxy about O' where the translated copy
  // would straddle the camera plane (mixed signs of P_z).
  for (p.kappa = 1; p.kappa > 1e-12; p.kappa /= 2) {
    const cv::Vec3d v = o / (p.kappa * ell_o) - p.m / ell_m;
    std::array<cv::Vec3d, 4> P;
    int negative = 0;
    for (int i = 0; i < 4; ++i) {
      P[static_cast<std::size_t>(i)] = g[static_cast<std::size_t>(i)] + v * p.ell.dot(g[static_cast<std::size_t>(i)]);
      if (P[static_cast<std::size_t>(i)][2] < 0) ++negative;
    }
    if (negative != 0 && negative != 4) continue;
    p.behind = negative == 4;
    for (int i = 0; i < 4; ++i) {
      const cv::Vec3d& Pi = P[static_cast<std::size_t>(i)];
      p.u[static_cast<std::size_t>(i)] = cv::Vec2d(Pi[0] / Pi[2], Pi[1] / Pi[2]);
    }
    p.status = Status::ok;
    return p;
  }
  return p;
}

Solution solve_clc(const Quad& q, const SolveOptions& o) {
  Solution s;
  s.method = "clc";
  if (!check_quad(q).empty()) return s;
  double scale = 0;
  const std::array<cv::Vec3d, 4> g = normalised(q, o, scale);
  s.proxy = centered_proxy(g);
  const Status deg = classify_views(s.proxy.wa, s.proxy.wb, g);
  if (deg != Status::ok) {
    s.status = deg;
    return s;
  }
  if (s.proxy.status == Status::principal_ray_parallel && o.vp_fallback) {
    Solution v = solve_vp(q, o);
    v.method = "vp";
    v.proxy = s.proxy;
    return v;
  }
  if (s.proxy.status != Status::ok) {
    s.status = s.proxy.status;
    return s;
  }
  s.clc = solve_centered(s.proxy.u);
  if (s.clc.status != Status::ok) {
    s.status = s.clc.status;
    return s;
  }
  // The proxy is the same camera seeing a translated (or reflected) copy in
  // the same plane: its normal is the real plane's, up to sign.
  const cv::Vec3d n = unit(s.clc.e0.cross(s.clc.e1));
  Solution r = reconstruct(g, s.clc.f, n, o, scale);
  r.method = "clc";
  r.clc = s.clc;
  r.proxy = s.proxy;
  return r;
}

}  // namespace guidepath::rect
