#include "render/floor_shape.h"

#include <cmath>
#include <numbers>

namespace guidepath::render {


double FloorShape::height_at(double x, double y) const {
  double z = 0;
  for (const Ramp& r : ramps) {
    const double a = r.direction_deg * std::numbers::pi / 180;
    const double along = (x - r.x_mm) * std::cos(a) + (y - r.y_mm) * std::sin(a);
    if (along > 0) z += r.grade * along;
  }
  for (const Bump& b : bumps) {
    const double d = std::hypot(x - b.x_mm, y - b.y_mm);
    if (d < b.radius_mm) z += b.height_mm * 0.5 * (1 + std::cos(std::numbers::pi * d / b.radius_mm));
  }
  return z;
}

bool FloorShape::intersect(const double C[3], const double d[3], double max_range, double hit[3]) const {
  // Ray-height-field: march in steps, then bisect the sign change of
  // h(t) = C_z + t d_z - floor(C + t d). Flat floors in closed form.
  if (flat()) {
    if (d[2] >= -1e-12) return false;
    const double t = -C[2] / d[2];
    if (t <= 0 || t * std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]) > max_range) return false;
    for (int k = 0; k < 3; ++k) hit[k] = C[k] + t * d[k];
    hit[2] = 0;
    return true;
  }
  const double len = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
  auto h = [&](double t) { return C[2] + t * d[2] - height_at(C[0] + t * d[0], C[1] + t * d[1]); };
  const double step = 10.0 / len;  // 10 mm along the ray
  double t0 = 0, h0 = h(0);
  if (h0 <= 0) return false;  // camera under the floor
  for (double t1 = step; t1 * len <= max_range; t1 += step) {
    const double h1 = h(t1);
    if (h1 <= 0) {
      for (int it = 0; it < 50; ++it) {
        const double tm = 0.5 * (t0 + t1);
        (h(tm) > 0 ? t0 : t1) = tm;
      }
      const double t = 0.5 * (t0 + t1);
      for (int k = 0; k < 3; ++k) hit[k] = C[k] + t * d[k];
      hit[2] = height_at(hit[0], hit[1]);
      return true;
    }
    t0 = t1;
    h0 = h1;
  }
  return false;
}

}  // namespace guidepath::render
