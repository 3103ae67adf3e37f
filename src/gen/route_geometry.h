#pragma once
// A route's centreline: a chain of straight lines and circular arcs with
// arc-length parametrisation both ways (s -> pose, floor point -> s, lateral).
// Plain doubles; CGAL does the construction checks and clearances in
// path_build.cc and clearance.cc.
#include <string>
#include <vector>

namespace guidepath::gen {

struct Pose2 {
  double x_mm = 0;
  double y_mm = 0;
  double heading_rad = 0;  // counter-clockwise from +x (SPEC §3)
};

struct Piece {
  enum class Kind { line, arc };
  Kind kind = Kind::line;
  double s0_mm = 0;      // arc length at the piece's start
  double length_mm = 0;
  Pose2 start;
  // Arcs only: radius, signed sweep (+ = counter-clockwise, a left turn),
  // centre and the angle of the start point seen from the centre.
  double radius_mm = 0;
  double sweep_rad = 0;
  double cx_mm = 0, cy_mm = 0;
  double start_angle_rad = 0;
  int segment = 0;       // index of the path-file segment it came from

  Pose2 pose_at(double u_mm) const;  // u in [0, length]
};

// Track coordinates of a floor point relative to one route.
struct TrackPoint {
  double s_mm = 0;
  double lateral_mm = 0;  // positive to the left of increasing s
  double distance_mm = 0; // |lateral| unless the point lies beyond an end
};

class RouteGeometry {
 public:
  RouteGeometry() = default;
  explicit RouteGeometry(std::vector<Piece> pieces);
  double length_mm() const { return length_; }
  const std::vector<Piece>& pieces() const { return pieces_; }
  bool closed() const { return closed_; }
  // Pose at arc length s (clamped to [0, length]; closed routes wrap).
  Pose2 pose_at(double s_mm) const;
  // Nearest centreline point: s, signed lateral offset and distance.
  TrackPoint project(double x_mm, double y_mm) const;
  // Track coordinates as SPEC §4 reports them: project()'s, except that a
  // point past an open route's end (its nearest centreline point the end,
  // and it lying beyond the end along the end's tangent) has s continued
  // along that tangent (below 0 or above the length) and lateral across
  // it: a vehicle standing a metre before the tape's start is at s = -1000,
  // not at 0. distance_mm stays the distance to the centreline.
  TrackPoint track_coordinates(double x_mm, double y_mm) const;
  // Centreline as a polyline with chord sagitta <= tol (for drawing and
  // clearance tests); each point carries its s.
  struct Sample {
    double s_mm, x_mm, y_mm;
  };
  std::vector<Sample> polyline(double sagitta_mm, double max_step_mm) const;

 private:
  std::size_t piece_at(double s_mm) const;
  std::vector<Piece> pieces_;
  double length_ = 0;
  bool closed_ = false;
};

double wrap_angle(double a);  // to (-pi, pi]
double wrap_deg(double a);    // to [-180, 180)
inline constexpr double kPi = 3.14159265358979323846;
inline double deg(double rad) { return rad * 180.0 / kPi; }
inline double rad(double deg) { return deg * kPi / 180.0; }

}  // namespace guidepath::gen
