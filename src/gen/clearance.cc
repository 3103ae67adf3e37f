// Clearances between tapes with CGAL: candidate pairs of centreline pieces by
// box intersection (CGAL::box_self_intersection_d), exact segment distances
// with the EPICK kernel's squared_distance.
#include "gen/clearance.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/box_intersection_d.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <set>
#include <sstream>

#include "common/error.h"
#include "common/format.h"

namespace guidepath::gen {

namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = K::Point_2;
using Segment = K::Segment_2;
using Box = CGAL::Box_intersection_d::Box_with_info_d<double, 2, std::size_t>;

struct Piece2 {
  Segment seg;
  double s0, s1;
  int route;
};

// Corners of a glyph-sized square (side g) centred at pose, rotated to it.
std::array<Point, 4> square(const Pose2& p, double g) {
  const double c = std::cos(p.heading_rad), s = std::sin(p.heading_rad), h = g / 2;
  std::array<Point, 4> q;
  const double du[4] = {-h, h, h, -h}, dv[4] = {-h, -h, h, h};
  for (int k = 0; k < 4; ++k) q[k] = Point(p.x_mm + du[k] * c - dv[k] * s, p.y_mm + du[k] * s + dv[k] * c);
  return q;
}

bool inside_convex(const std::array<Point, 4>& q, const Point& x) {
  for (int k = 0; k < 4; ++k)
    if (CGAL::orientation(q[k], q[(k + 1) % 4], x) == CGAL::RIGHT_TURN) return false;
  return true;
}

double square_segment_distance(const std::array<Point, 4>& q, const Segment& s) {
  if (inside_convex(q, s.source()) || inside_convex(q, s.target())) return 0;
  double best = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 4; ++k)
    best = std::min(best, CGAL::to_double(CGAL::squared_distance(Segment(q[k], q[(k + 1) % 4]), s)));
  return std::sqrt(best);
}

double square_square_distance(const std::array<Point, 4>& a, const std::array<Point, 4>& b) {
  double best = std::numeric_limits<double>::infinity();
  for (int i = 0; i < 4; ++i)
    best = std::min(best, square_segment_distance(b, Segment(a[i], a[(i + 1) % 4])));
  return best;
}

}  // namespace

// Adjacent glyphs on a circle of radius R, one pitch of arc apart, close in
// on the inside of the curve. The limit is the R at which their clear gap is
// one module (and the code band's inner edge still has positive radius).
double minimum_radius_mm(const TapeSpec& tape) {
  const double g = tape.glyph_mm(), p = tape.pitch_mm(), m = tape.module_mm;
  auto gap = [&](double R) {
    const Pose2 a{R, 0, kPi / 2};
    const double phi = p / R;
    const Pose2 b{R * std::cos(phi), R * std::sin(phi), kPi / 2 + phi};
    return square_square_distance(square(a, g), square(b, g));
  };
  double lo = tape.band_mm() / 2, hi = 1000 * p;
  if (gap(lo) >= m) return lo;
  for (int it = 0; it < 100; ++it) {
    const double mid = 0.5 * (lo + hi);
    (gap(mid) >= m ? hi : lo) = mid;
  }
  return hi;
}

void apply_clearances(Layout& layout, const std::vector<CrossingSpec>& crossings, const std::string& file) {
  const double band = layout.tape.band_mm();
  const double g = layout.tape.glyph_mm();
  const double eps = 1e-6;
  std::vector<Piece2> pieces;
  std::vector<Box> boxes;
  for (std::size_t r = 0; r < layout.routes.size(); ++r) {
    const auto samples = layout.routes[r].geometry.polyline(0.01, band / 2);
    for (std::size_t k = 1; k < samples.size(); ++k) {
      const auto& a = samples[k - 1];
      const auto& b = samples[k];
      pieces.push_back({Segment(Point(a.x_mm, a.y_mm), Point(b.x_mm, b.y_mm)), a.s_mm, b.s_mm, static_cast<int>(r)});
      double lo[2] = {std::min(a.x_mm, b.x_mm) - band / 2, std::min(a.y_mm, b.y_mm) - band / 2};
      double hi[2] = {std::max(a.x_mm, b.x_mm) + band / 2, std::max(a.y_mm, b.y_mm) + band / 2};
      boxes.emplace_back(lo, hi, pieces.size() - 1);
    }
  }
  std::set<std::pair<int, int>> declared;
  std::map<std::pair<int, int>, int> top;  // the route laid on top at each declared crossing: its first route
  std::map<std::string, int> by_id;
  for (std::size_t r = 0; r < layout.routes.size(); ++r) by_id[layout.routes[r].id] = static_cast<int>(r);
  for (const auto& c : crossings) {
    const int a = by_id.at(c.a), b = by_id.at(c.b);
    declared.insert({std::min(a, b), std::max(a, b)});
    top.emplace(std::make_pair(std::min(a, b), std::max(a, b)), a);
  }

  std::string error;
  // near[r]: pairs (own piece, other route's piece) at a declared crossing.
  std::vector<std::vector<std::pair<std::size_t, std::size_t>>> near(layout.routes.size());
  auto report = [&](std::size_t i, std::size_t j) {
    const Piece2& A = pieces[i];
    const Piece2& B = pieces[j];
    const double d = std::sqrt(CGAL::to_double(CGAL::squared_distance(A.seg, B.seg)));
    if (d >= band - eps) return;
    if (A.route == B.route) {
      const double L = layout.routes[A.route].geometry.length_mm();
      double gap = std::max(0.0, std::max(A.s0, B.s0) - std::min(A.s1, B.s1));
      if (layout.routes[A.route].geometry.closed())
        gap = std::min(gap, L - (std::max(A.s1, B.s1) - std::min(A.s0, B.s0)));
      // Pieces this close along the route are neighbours, not an overlap
      // (with radii above the limit the band folds onto itself only beyond
      // pi/2 band lengths).
      if (gap < 2 * band) return;
      if (error.empty()) {
        const auto m = CGAL::midpoint(A.seg.source(), A.seg.target());
        error = file + ": route '" + layout.routes[A.route].id + "' overlaps itself near (" + fmt(CGAL::to_double(m.x())) + ", " +
                fmt(CGAL::to_double(m.y())) + ") at s = " + fmt(A.s0) + " and " + fmt(B.s0) + " mm: the centrelines come within " + fmt(d) +
                " mm, the " + fmt(band) + " mm tape needs " + fmt(band) + " mm; reroute it";
      }
      return;
    }
    const int ra = std::min(A.route, B.route), rb = std::max(A.route, B.route);
    if (declared.count({ra, rb})) {
      near[A.route].push_back({i, j});
      near[B.route].push_back({j, i});
      return;
    }
    if (error.empty()) {
      const auto m = CGAL::midpoint(A.seg.source(), A.seg.target());
      error = file + ": routes '" + layout.routes[A.route].id + "' (s = " + fmt(A.s0) + " mm) and '" + layout.routes[B.route].id +
              "' (s = " + fmt(B.s0) + " mm) overlap near (" + fmt(CGAL::to_double(m.x())) + ", " + fmt(CGAL::to_double(m.y())) +
              "): centrelines " + fmt(d) + " mm apart, the tapes need " + fmt(band) +
              " mm; move them apart or declare a crossing {\"routes\": [\"" + layout.routes[A.route].id + "\", \"" +
              layout.routes[B.route].id + "\"]}";
    }
  };
  CGAL::box_self_intersection_d(boxes.begin(), boxes.end(),
                                [&](const Box& a, const Box& b) { report(a.info(), b.info()); });
  if (!error.empty()) throw InputError(error);

  // At a declared crossing the first route's tape is laid on top of the
  // second's: the top tape keeps every glyph (a main line stays readable
  // through its junctions and crossings), and the second route's glyphs that
  // would lie under it are left out. (Leaving out both, as before, blinded a
  // reading head over a branch's whole overlap: bench/decode_suite.)
  const double pitch = layout.tape.pitch_mm();
  for (std::size_t r = 0; r < layout.routes.size(); ++r) {
    RouteLayout& route = layout.routes[r];
    std::set<std::uint64_t> omit(route.omitted.begin(), route.omitted.end());
    for (const auto& [own, other] : near[r]) {
      const int o = pieces[other].route;
      if (top.at({std::min(static_cast<int>(r), o), std::max(static_cast<int>(r), o)}) == static_cast<int>(r)) continue;
      const Piece2& P = pieces[own];
      const double s_lo = P.s0 - g, s_hi = P.s1 + g;
      const double k_lo = std::ceil((s_lo - route.offset_mm) / pitch), k_hi = std::floor((s_hi - route.offset_mm) / pitch);
      for (double k = std::max(0.0, k_lo); k <= k_hi && k < static_cast<double>(route.count); k += 1) {
        const std::uint64_t index = route.first_index + static_cast<std::uint64_t>(k);
        if (omit.count(index)) continue;
        const auto q = square(route.geometry.pose_at(route.s_of(index, pitch)), g);
        if (square_segment_distance(q, pieces[other].seg) < band / 2 - eps) omit.insert(index);
      }
    }
    route.omitted.assign(omit.begin(), omit.end());
  }
}

}  // namespace guidepath::gen
