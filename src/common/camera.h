#pragma once
// Pinhole camera with Brown-Conrady distortion in OpenCV's conventions
// (k1, k2, p1, p2, k3), and camera poses in plant or track coordinates.
#include <array>
#include <optional>
#include <string>

namespace guidepath {

struct CameraMount {
  double height_mm = 0;
  double pitch_deg = 90;  // optical axis below the horizontal (90 = straight down)
  double roll_deg = 0;
};

struct Camera {
  int width = 0, height = 0;
  double fx = 0, fy = 0, cx = 0, cy = 0;
  std::array<double, 5> dist{};  // k1, k2, p1, p2, k3
  std::optional<CameraMount> mount;
  std::string source;            // file it came from

  bool distorted() const;
  // Undistorted normalised (x, y) -> distorted normalised (OpenCV model).
  void distort(double x, double y, double& xd, double& yd) const;
  // Undistorted normalised -> pixel.
  void pixel_from_normalized(double x, double y, double& u, double& v) const;
  // Pixel -> undistorted normalised: fixed-point iteration as OpenCV's
  // undistortPoints, then Newton steps until the round trip is < 1e-9 px.
  void normalized_from_pixel(double u, double v, double& x, double& y) const;
  // Throws InputError naming `source` for impossible values.
  void check() const;
};

// camera.json (SPEC §3), OpenCV calibration YAML/XML (camera_matrix,
// distortion_coefficients, image_width, image_height) or ROS camera_info
// YAML. Throws InputError with the file and the key.
Camera read_camera(const std::string& path);
// Writes camera.json.
std::string camera_to_json(const Camera& c);

// A camera pose: position in plant coordinates (z up, the floor near 0)
// and orientation as heading of the forward direction (counter-clockwise
// from +x), pitch below the horizontal and roll about the optical axis.
struct CameraPose {
  double x_mm = 0, y_mm = 0, z_mm = 0;
  double heading_deg = 0, pitch_deg = 90, roll_deg = 0;
};

// Rotation (rows: the camera's x right, y down, z forward axes in plant
// coordinates) and centre: p_cam = R (p_plant - C).
struct CameraFrame {
  double R[3][3];
  double C[3];
  explicit CameraFrame(const CameraPose& pose);
  void cam_from_plant(const double p[3], double out[3]) const;
  void plant_dir_from_cam(const double d[3], double out[3]) const;  // R^T d
};

// The pose whose CameraFrame has rows R (the camera's x, y, z axes in plant
// coordinates) and centre C: the inverse of CameraFrame(pose). Straight
// down or up (pitch +-90) the heading is taken from the x axis, roll 0.
CameraPose pose_from_frame(const double R[3][3], const double C[3]);

// The pose as SPEC §4 reports it: pose_from_frame, except within
// kNadirConeDeg of straight down, where the optical axis's projection on
// the floor is too short to give a direction: there the heading is the
// image's up direction on the floor (SPEC §4's rule for a camera looking
// straight down) and roll the image x axis's tilt from level. (An
// estimated pose 0.1 degree off nadir otherwise splits a turn about the
// vertical between heading and roll at random.) Not an inverse of
// CameraFrame near nadir: for output only.
constexpr double kNadirConeDeg = 2;
CameraPose reported_pose(const double R[3][3], const double C[3]);

}  // namespace guidepath
