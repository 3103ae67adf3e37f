#pragma once
// Path segments -> route geometry, with the checks a tape imposes: tangent
// continuity (the tape cannot kink), arc end points on their circle, radii
// the rigid glyphs can follow.
#include "gen/path_file.h"
#include "gen/route_geometry.h"

namespace guidepath::gen {

struct BuildOptions {
  double max_kink_deg = 0.05;          // heading jump tolerated between segments
  double endpoint_tolerance_mm = 0.01; // arc_to: |start - c| vs |end - c|
  double min_radius_mm = 0;            // from the tape geometry (clearance.h)
  void check() const;
};

// Throws InputError naming the route, the segment and the reason.
RouteGeometry build_route_geometry(const RouteSpec& route, const BuildOptions& options);

}  // namespace guidepath::gen
