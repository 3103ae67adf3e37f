#pragma once
// Camera + pose + floor: plant points to pixels and pixels to floor points.
#include <optional>

#include "common/camera.h"
#include "render/floor_shape.h"

namespace guidepath::render {

class ViewGeometry {
 public:
  ViewGeometry(const Camera& camera, const CameraPose& pose, const FloorShape& floor, double max_range_mm = 0);
  const Camera& camera() const { return cam_; }
  const CameraPose& pose() const { return pose_; }
  const CameraFrame& frame() const { return frame_; }
  const FloorShape& floor() const { return floor_; }
  double max_range_mm() const { return max_range_; }
  // Pixel of a plant point (x, y on the floor, z from the floor shape);
  // nullopt behind the camera.
  bool pixel_of_floor(double x_mm, double y_mm, double& u, double& v) const;
  bool pixel_of(const double p[3], double& u, double& v) const;
  // Floor point seen at pixel (u, v); false if the ray misses the floor.
  bool floor_at_pixel(double u, double v, double hit[3]) const;

 private:
  Camera cam_;
  CameraPose pose_;
  CameraFrame frame_;
  FloorShape floor_;
  double max_range_;
};

}  // namespace guidepath::render
