#pragma once
// A pinhole camera looking at one rectangle (CLC.md §0 frames): the forward
// model behind the rectangle solvers' tests and benchmarks and behind
// `simulate --rect`, and the random views of CLC.md §8.
#include <opencv2/core.hpp>
#include <random>

#include "common/rectangle.h"

namespace guidepath::rect {

struct Scene {
  double f_px = 1000;
  cv::Vec2d principal_point{640, 480};
  int width_px = 1280, height_px = 960;
  double w = 1.6, h = 1.0;               // rectangle |V0V1|, |V1V2|
  cv::Matx33d R = cv::Matx33d::eye();    // rectangle -> camera (columns: the rectangle's axes)
  cv::Vec3d C{0, 0, 1};                  // camera centre in the rectangle frame
  cv::Vec3d corner(int i) const;         // V_i in the rectangle frame
  cv::Vec3d camera_from_rect(const cv::Vec3d& p) const { return R * (p - C); }
  // Pixel of a rectangle-frame point; false when it is not in front of the camera.
  bool project(const cv::Vec3d& p, cv::Vec2d& px) const;
  Quad quad() const;                     // images of V0..V3
  bool in_front() const;                 // all four corners in front of the camera
  bool inside(double margin_px = 0) const;  // all four corners inside the image
  // Conditioning (CLC.md §9): smallest angle between a side and the image
  // plane, the quad's angular size (its longer image diagonal over f) and the
  // tilt (the optical axis from the plane normal), all in degrees.
  double side_angle_deg() const;
  double angular_size_deg() const;
  double tilt_deg() const;
};

// The camera at C looking at `target` (rectangle frame), turned by roll_rad
// about its optical axis.
cv::Matx33d look_at(const cv::Vec3d& C, const cv::Vec3d& target, double roll_rad);

// CLC.md §8: 1280x960, f ~ U[500, 2500], aspect log-uniform in [1/4, 4]
// (half-diagonal 1), the camera 5..75 degrees from the plane normal with a
// random azimuth and roll, aimed at a random point within half the
// rectangle's size of its centre (at the centre when `centered`), the quad's
// image diagonal 200..900 px with every corner inside the image.
Scene random_view(std::mt19937_64& rng, bool centered = false);

}  // namespace guidepath::rect
