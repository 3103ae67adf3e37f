// Construction of routes with CGAL's kernel: vectors, orientations and
// angles of the absolute segments are evaluated with its predicates.
#include "gen/path_build.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>

#include <cmath>
#include <sstream>

#include "common/error.h"
#include "common/format.h"

namespace guidepath::gen {

namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = K::Point_2;
using Vector = K::Vector_2;

// Signed angle from a to b in (-pi, pi].
double signed_angle(const Vector& a, const Vector& b) {
  const double cross = CGAL::to_double(a.x() * b.y() - a.y() * b.x());
  const double dot = CGAL::to_double(a * b);
  return std::atan2(cross, dot);
}

Vector unit(double heading) { return Vector(std::cos(heading), std::sin(heading)); }

void check_radius(double r, const BuildOptions& o, const SegmentSpec& seg) {
  if (r < o.min_radius_mm)
    throw_input_error(seg.where, "radius " + fmt(r, 1) + " mm is too small for the tape: the rigid glyphs need at least " +
                                     fmt(o.min_radius_mm, 1) +
                                     " mm (adjacent glyphs keep a one-module gap on the inside of the curve); "
                                     "use a larger radius or a smaller module");
}

}  // namespace

void BuildOptions::check() const {
  if (!(max_kink_deg >= 0 && max_kink_deg < 10)) throw_input_error("max_kink_deg", "must be in [0, 10) degrees");
  if (!(endpoint_tolerance_mm > 0)) throw_input_error("endpoint_tolerance_mm", "must be positive");
}

RouteGeometry build_route_geometry(const RouteSpec& route, const BuildOptions& o) {
  std::vector<Piece> pieces;
  Point p(route.x_mm, route.y_mm);
  double heading = rad(route.heading_deg);
  const double max_kink = rad(o.max_kink_deg);
  for (std::size_t k = 0; k < route.segments.size(); ++k) {
    const SegmentSpec& seg = route.segments[k];
    Piece piece;
    piece.segment = static_cast<int>(k);
    piece.start = {CGAL::to_double(p.x()), CGAL::to_double(p.y()), heading};
    switch (seg.kind) {
      case SegmentSpec::Kind::line:
        piece.kind = Piece::Kind::line;
        piece.length_mm = seg.length_mm;
        break;
      case SegmentSpec::Kind::line_to: {
        const Point q(seg.x_mm, seg.y_mm);
        const Vector v = q - p;
        const double len = std::sqrt(CGAL::to_double(v.squared_length()));
        if (len < 1e-6) throw_input_error(seg.where, "line_to ends where it starts; remove it");
        const double kink = signed_angle(unit(heading), v);
        if (std::abs(kink) > max_kink)
          throw_input_error(seg.where, "tangent kink of " + fmt(deg(kink), 2) + " degrees at (" + fmt(piece.start.x_mm, 3) +
                                           ", " + fmt(piece.start.y_mm, 3) +
                                           "): the tape cannot bend there; insert an arc or fix the point");
        heading += kink;  // follow the line exactly (the kink is below tolerance)
        piece.start.heading_rad = heading;
        piece.kind = Piece::Kind::line;
        piece.length_mm = len;
        break;
      }
      case SegmentSpec::Kind::arc: {
        check_radius(seg.radius_mm, o, seg);
        const double sweep = rad(seg.angle_deg);
        const double k_sense = sweep > 0 ? 1.0 : -1.0;
        const Vector left(-std::sin(heading), std::cos(heading));
        const Point c = p + left * (k_sense * seg.radius_mm);
        piece.kind = Piece::Kind::arc;
        piece.radius_mm = seg.radius_mm;
        piece.sweep_rad = sweep;
        piece.cx_mm = CGAL::to_double(c.x());
        piece.cy_mm = CGAL::to_double(c.y());
        piece.start_angle_rad = std::atan2(CGAL::to_double(p.y() - c.y()), CGAL::to_double(p.x() - c.x()));
        piece.length_mm = std::abs(sweep) * seg.radius_mm;
        break;
      }
      case SegmentSpec::Kind::arc_to: {
        const Point c(seg.cx_mm, seg.cy_mm), q(seg.x_mm, seg.y_mm);
        const double r0 = std::sqrt(CGAL::to_double(CGAL::squared_distance(p, c)));
        const double r1 = std::sqrt(CGAL::to_double(CGAL::squared_distance(q, c)));
        if (r0 < 1e-6) throw_input_error(seg.where, "arc_to centre coincides with the current point");
        if (std::abs(r0 - r1) > o.endpoint_tolerance_mm)
          throw_input_error(seg.where, "arc_to end point is " + fmt(r1, 3) + " mm from the centre but the arc starts " + fmt(r0, 3) +
                                           " mm from it; put the end point on the circle");
        check_radius(r0, o, seg);
        // The centre must lie on the normal of the current heading: the arc
        // leaves tangentially, to the left (counter-clockwise) or the right.
        const CGAL::Orientation side = CGAL::orientation(p, p + unit(heading), c);
        if (side == CGAL::COLLINEAR)
          throw_input_error(seg.where, "arc_to centre lies on the current heading: the arc would start with a 90 degree kink");
        const double k_sense = side == CGAL::LEFT_TURN ? 1.0 : -1.0;
        const Vector radial = p - c;
        const Vector tangent(-k_sense * CGAL::to_double(radial.y()) / r0, k_sense * CGAL::to_double(radial.x()) / r0);
        const double kink = signed_angle(unit(heading), tangent);
        if (std::abs(kink) > max_kink)
          throw_input_error(seg.where, "tangent kink of " + fmt(deg(kink), 2) + " degrees at the start of arc_to: the centre (" +
                                           fmt(seg.cx_mm, 3) + ", " + fmt(seg.cy_mm, 3) +
                                           ") is not on the normal of the current heading; move it");
        heading += kink;
        piece.start.heading_rad = heading;
        // Sweep from the start radius to the end radius in the arc's sense, in (0, 2 pi].
        double a = k_sense * signed_angle(radial, q - c);
        if (a <= 1e-12) a += 2 * kPi;
        piece.kind = Piece::Kind::arc;
        piece.radius_mm = r0;
        piece.sweep_rad = k_sense * a;
        piece.cx_mm = seg.cx_mm;
        piece.cy_mm = seg.cy_mm;
        piece.start_angle_rad = std::atan2(CGAL::to_double(radial.y()), CGAL::to_double(radial.x()));
        piece.length_mm = a * r0;
        break;
      }
    }
    pieces.push_back(piece);
    const Pose2 end = piece.pose_at(piece.length_mm);
    p = Point(end.x_mm, end.y_mm);
    heading = end.heading_rad;
  }
  return RouteGeometry(std::move(pieces));
}

}  // namespace guidepath::gen
