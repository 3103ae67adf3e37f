#include "gen/route_geometry.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "gen/layout.h"
#include "gen/path_build.h"
#include "tests/gen/test_util.h"

namespace guidepath::gen {
namespace {

using testing::spec_from;

TEST(RouteGeometry, GlyphCentresOnLinesAndArcsAreAnalytic) {
  // Line 1000 from (100, 200) heading 30 deg, then a left arc R = 400 over
  // 90 deg, then a right arc R = 300 over 45 deg, then a line.
  const auto spec = spec_from(R"({"format": "guidepath-paths/1", "routes": [{"id": "r",
      "start": {"x": 100, "y": 200, "heading": 30},
      "segments": [{"line": 1000}, {"arc": {"radius": 400, "angle": 90}},
                   {"arc": {"radius": 300, "angle": -45}}, {"line": 500}]}]})");
  GenOptions o;
  o.order = 10;
  const Layout layout = build_layout(spec, o);
  const RouteLayout& r = layout.routes[0];
  const double h0 = rad(30), L1 = 1000, R1 = 400, R2 = 300;
  const double L2 = R1 * kPi / 2, L3 = R2 * kPi / 4;
  // Analytic pose at arc length s.
  auto analytic = [&](double s, double& x, double& y, double& h) {
    const double ex = 100 + L1 * std::cos(h0), ey = 200 + L1 * std::sin(h0);
    if (s <= L1) {
      x = 100 + s * std::cos(h0);
      y = 200 + s * std::sin(h0);
      h = h0;
      return;
    }
    // Left arc: centre to the left of the heading.
    const double c1x = ex - R1 * std::sin(h0), c1y = ey + R1 * std::cos(h0);
    if (s <= L1 + L2) {
      const double a = (s - L1) / R1;
      h = h0 + a;
      x = c1x + R1 * std::sin(h);
      y = c1y - R1 * std::cos(h);
      return;
    }
    const double h1 = h0 + kPi / 2;
    const double e2x = c1x + R1 * std::sin(h1), e2y = c1y - R1 * std::cos(h1);
    const double c2x = e2x + R2 * std::sin(h1), c2y = e2y - R2 * std::cos(h1);  // right arc
    if (s <= L1 + L2 + L3) {
      const double a = (s - L1 - L2) / R2;
      h = h1 - a;
      x = c2x - R2 * std::sin(h);
      y = c2y + R2 * std::cos(h);
      return;
    }
    const double h2 = h1 - kPi / 4;
    const double e3x = c2x - R2 * std::sin(h2), e3y = c2y + R2 * std::cos(h2);
    x = e3x + (s - L1 - L2 - L3) * std::cos(h2);
    y = e3y + (s - L1 - L2 - L3) * std::sin(h2);
    h = h2;
  };
  EXPECT_NEAR(r.geometry.length_mm(), L1 + L2 + L3 + 500, 1e-9);
  const auto glyphs = layout_glyphs(layout);
  ASSERT_EQ(glyphs.size(), static_cast<std::size_t>(std::floor((L1 + L2 + L3 + 500) / 24)));
  for (const Glyph& g : glyphs) {
    double x, y, h;
    analytic(g.s_mm, x, y, h);
    ASSERT_NEAR(g.pose.x_mm, x, 1e-6) << "s=" << g.s_mm;
    ASSERT_NEAR(g.pose.y_mm, y, 1e-6) << "s=" << g.s_mm;
    ASSERT_NEAR(wrap_angle(g.pose.heading_rad - h), 0.0, 1e-9);
    EXPECT_NEAR(g.s_mm, 12 + 24.0 * static_cast<double>(g.index), 1e-9);
  }
}

TEST(RouteGeometry, PoseProjectRoundTrip) {
  const auto spec = spec_from(R"({"format": "guidepath-paths/1", "routes": [{"id": "r",
      "start": {"x": 0, "y": 0, "heading": 0},
      "segments": [{"line": 2000}, {"arc": {"radius": 600, "angle": 120}}, {"line_to": [1519.6152422706632, 2632.0508075688772]},
                   {"arc": {"radius": 800, "angle": -70}}]}]})");
  const RouteGeometry g = build_route_geometry(spec.routes[0], BuildOptions{});
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> us(1.0, g.length_mm() - 1.0), ul(-100.0, 100.0);
  int tested = 0;
  for (int t = 0; t < 20000; ++t) {
    const double s = us(rng), lat = ul(rng);
    const Pose2 p = g.pose_at(s);
    const double x = p.x_mm - lat * std::sin(p.heading_rad), y = p.y_mm + lat * std::cos(p.heading_rad);
    const TrackPoint tp = g.project(x, y);
    ++tested;
    ASSERT_NEAR(tp.s_mm, s, 1e-6);
    ASSERT_NEAR(tp.lateral_mm, lat, 1e-6);
  }
  EXPECT_EQ(tested, 20000);
}

TEST(RouteGeometry, TrackCoordinatesContinuePastTheEnds) {
  // A route that starts with a line and ends on a left arc: points past
  // either end continue along the end's tangent (SPEC §4's track frame for
  // a camera standing before the tape), points beside it are project()'s.
  const auto spec = spec_from(R"({"format": "guidepath-paths/1", "routes": [{"id": "r",
      "start": {"x": 100, "y": 50, "heading": 30},
      "segments": [{"line": 1000}, {"arc": {"radius": 500, "angle": 90}}]}]})");
  const RouteGeometry g = build_route_geometry(spec.routes[0], BuildOptions{});
  const double L = g.length_mm();
  for (const double end : {0.0, 1.0}) {
    const Pose2 e = g.pose_at(end * L);
    const double c = std::cos(e.heading_rad), s = std::sin(e.heading_rad);
    for (const double along : {5.0, 300.0, 1200.0})
      for (const double lat : {-80.0, 0.0, 40.0}) {
        const double u = end > 0 ? along : -along;  // outward along the tangent
        const double x = e.x_mm + u * c - lat * s, y = e.y_mm + u * s + lat * c;
        const TrackPoint t = g.track_coordinates(x, y);
        EXPECT_NEAR(t.s_mm, end * L + u, 1e-9) << end << " " << along << " " << lat;
        EXPECT_NEAR(t.lateral_mm, lat, 1e-9);
        EXPECT_NEAR(t.distance_mm, std::hypot(along, lat), 1e-9);  // to the end point
        const TrackPoint p = g.project(x, y);
        EXPECT_NEAR(p.s_mm, end * L, 1e-9);  // project() stays on the route
      }
  }
  // Inside the route and beside an end but not past it: the same as project().
  for (const double s : {0.0, 1.0, 700.0, L - 1, L}) {
    const Pose2 p = g.pose_at(s);
    const double x = p.x_mm - 60 * std::sin(p.heading_rad), y = p.y_mm + 60 * std::cos(p.heading_rad);
    const TrackPoint a = g.track_coordinates(x, y), b = g.project(x, y);
    EXPECT_NEAR(a.s_mm, b.s_mm, 1e-9);  // continuous at the ends
    EXPECT_NEAR(a.lateral_mm, b.lateral_mm, 1e-9);
  }
}

TEST(RouteGeometry, ClosedLoopWraps) {
  const auto spec = spec_from(R"({"format": "guidepath-paths/1", "routes": [{"id": "loop",
      "start": {"x": 0, "y": 0, "heading": 0},
      "segments": [{"line": 3000}, {"arc": {"radius": 500, "angle": 180}}, {"line": 3000}, {"arc": {"radius": 500, "angle": 180}}]}]})");
  const RouteGeometry g = build_route_geometry(spec.routes[0], {});
  EXPECT_TRUE(g.closed());
  EXPECT_NEAR(g.length_mm(), 6000 + 1000 * kPi, 1e-9);
  const Pose2 a = g.pose_at(100), b = g.pose_at(100 + g.length_mm());
  EXPECT_NEAR(a.x_mm, b.x_mm, 1e-9);
  EXPECT_NEAR(a.y_mm, b.y_mm, 1e-9);
  // A loop has no ends to continue past.
  const TrackPoint t = g.track_coordinates(-200, 30), p = g.project(-200, 30);
  EXPECT_DOUBLE_EQ(t.s_mm, p.s_mm);
  EXPECT_DOUBLE_EQ(t.lateral_mm, p.lateral_mm);
}

}  // namespace
}  // namespace guidepath::gen
