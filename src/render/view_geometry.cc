#include "render/view_geometry.h"

#include <cmath>

namespace guidepath::render {

ViewGeometry::ViewGeometry(const Camera& camera, const CameraPose& pose, const FloorShape& floor, double max_range_mm)
    : cam_(camera), pose_(pose), frame_(pose), floor_(floor), max_range_(max_range_mm) {
  if (max_range_ <= 0) max_range_ = std::max(5000.0, 60.0 * std::abs(pose.z_mm));
}

bool ViewGeometry::pixel_of(const double p[3], double& u, double& v) const {
  double c[3];
  frame_.cam_from_plant(p, c);
  if (c[2] <= 1.0) return false;  // behind or at the lens
  cam_.pixel_from_normalized(c[0] / c[2], c[1] / c[2], u, v);
  return true;
}

bool ViewGeometry::pixel_of_floor(double x, double y, double& u, double& v) const {
  const double p[3] = {x, y, floor_.height_at(x, y)};
  return pixel_of(p, u, v);
}

bool ViewGeometry::floor_at_pixel(double u, double v, double hit[3]) const {
  double x, y;
  cam_.normalized_from_pixel(u, v, x, y);
  const double dc[3] = {x, y, 1};
  double d[3];
  frame_.plant_dir_from_cam(dc, d);
  return floor_.intersect(frame_.C, d, max_range_, hit);
}

}  // namespace guidepath::render
