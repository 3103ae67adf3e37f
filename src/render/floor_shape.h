#pragma once
// The floor: flat (z = 0) unless ramps and bumps are given, so that the
// flat-earth model's error can be measured where the floor is not a plane.
// The tape lies on the floor; glyph positions stay the layout's (x, y).
#include <string>
#include <vector>

namespace guidepath::render {

// z += grade * max(0, (p - start) . direction): a change of slope that
// begins on a line through `start` perpendicular to `direction`.
struct Ramp {
  double x_mm = 0, y_mm = 0;
  double direction_deg = 0;
  double grade = 0;  // rise per run (0.05 = 5 %)
};

// A smooth bump: z += height * (1 + cos(pi r / radius)) / 2 for r < radius.
struct Bump {
  double x_mm = 0, y_mm = 0;
  double height_mm = 0;
  double radius_mm = 100;
};

struct FloorShape {
  std::vector<Ramp> ramps;
  std::vector<Bump> bumps;
  bool flat() const { return ramps.empty() && bumps.empty(); }
  double height_at(double x_mm, double y_mm) const;
  // First hit of the ray C + t d (t > 0) with the floor; false if none
  // within max_range_mm.
  bool intersect(const double C[3], const double d[3], double max_range_mm, double hit[3]) const;
};

}  // namespace guidepath::render
