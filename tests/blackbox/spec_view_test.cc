// Views of tapes made from SPEC §1-§4 alone, as another program would make
// them: this file's own sequence generator, the SPEC's glyph pictures as
// text, glyph placement and the camera written out here, and a layout file
// holding only the keys SPEC §3 lists (with the fill abbreviated as its
// example writes it). Nothing of gen's or render's drawing is used, so a
// convention that the decoder and our renderer share but the SPEC does not
// (a mirrored glyph, the fill, the offset, a sign) fails here.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <numbers>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "common/camera.h"
#include "decode/decoder.h"
#include "gen/layout.h"

namespace {

using guidepath::decode::Decoder;
using guidepath::decode::DecodeOptions;
using guidepath::decode::Fix;

constexpr double kPi = std::numbers::pi;
double rad(double deg) { return deg * kPi / 180; }

// SPEC §1: a(0) .. a(n-2) = 0, a(n-1) = 1, a(i+n) = XOR of a(i+k) over the
// polynomial's coefficients c_k = 1, k = 0 .. n-1 (bit k of the mask).
std::vector<int> spec_sequence(int n, std::uint64_t mask, std::size_t count) {
  std::vector<int> a(count + static_cast<std::size_t>(n), 0);
  a[static_cast<std::size_t>(n - 1)] = 1;
  for (std::size_t i = 0; i + static_cast<std::size_t>(n) < a.size(); ++i) {
    int next = 0;
    for (int k = 0; k < n; ++k)
      if ((mask >> k) & 1) next ^= a[i + static_cast<std::size_t>(k)];
    a[i + static_cast<std::size_t>(n)] = next;
  }
  a.resize(count);
  return a;
}

// SPEC §2's pictures: column 0 on the left (towards lower indices), row 0 on top.
const char* const kE[5] = {"#####", "#....", "#####", "#....", "#####"};
const char* const kH[5] = {"#...#", "#...#", "#####", "#...#", "#...#"};

// A route of SPEC §3's turtle segments: a line, then an arc (angle > 0
// counter-clockwise).
struct SpecRoute {
  double x0, y0, heading_deg, line_mm, radius_mm, arc_deg;
  double length() const { return line_mm + radius_mm * rad(std::abs(arc_deg)); }
  // The point at arc length s and the tangent's heading (radians).
  cv::Point2d at(double s, double* heading) const {
    const double h0 = rad(heading_deg);
    const cv::Point2d t0(std::cos(h0), std::sin(h0)), n0(-std::sin(h0), std::cos(h0));
    if (s <= line_mm || radius_mm <= 0) {
      *heading = h0;
      return cv::Point2d(x0, y0) + s * t0;
    }
    const double side = arc_deg >= 0 ? 1 : -1;  // the centre lies left (counter-clockwise) or right
    const cv::Point2d end = cv::Point2d(x0, y0) + line_mm * t0, centre = end + side * radius_mm * n0;
    const double turned = side * (s - line_mm) / radius_mm;
    *heading = h0 + turned;
    const cv::Point2d from_centre = end - centre;
    return centre + cv::Point2d(from_centre.x * std::cos(turned) - from_centre.y * std::sin(turned),
                                from_centre.x * std::sin(turned) + from_centre.y * std::cos(turned));
  }
  // Track coordinates (s, lateral: positive left of increasing s) of a floor point.
  cv::Point2d track(const cv::Point2d& p) const {
    double best_s = 0, best_d = 1e300;
    for (double s = 0; s <= length(); s += 0.5) {
      double h;
      const double d = cv::norm(p - at(s, &h));
      if (d < best_d) best_d = d, best_s = s;
    }
    double s = best_s;
    for (int it = 0; it < 20; ++it) {  // the foot of the perpendicular
      double h;
      const cv::Point2d q = at(s, &h);
      s += (p - q).dot(cv::Point2d(std::cos(h), std::sin(h)));
    }
    double h;
    const cv::Point2d q = at(s, &h);
    return {s, (p - q).dot(cv::Point2d(-std::sin(h), std::cos(h)))};
  }
};

// A pinhole camera at height h over floor point (x, y), its forward
// direction at heading yaw, its optical axis pitch degrees below the
// horizontal, roll 0; principal point at the image centre (SPEC §3) unless
// given, and OpenCV's lens model (k1, k2, p1, p2, k3) where dist is.
struct SpecCamera {
  int width = 1280, height = 720;
  double f_px, x, y, h_mm, yaw_deg, pitch_deg;
  double cx = -1, cy = -1;       // -1: the image centre
  std::array<double, 5> dist{};  // k1, k2, p1, p2, k3
  double ppx() const { return cx >= 0 ? cx : (width - 1) / 2.0; }
  double ppy() const { return cy >= 0 ? cy : (height - 1) / 2.0; }
  cv::Vec3d right() const { return {std::sin(rad(yaw_deg)), -std::cos(rad(yaw_deg)), 0}; }
  cv::Vec3d axis() const {
    const double p = rad(pitch_deg), a = rad(yaw_deg);
    return {std::cos(p) * std::cos(a), std::cos(p) * std::sin(a), -std::sin(p)};
  }
  cv::Point2d project(const cv::Point2d& floor) const {
    const cv::Vec3d d(floor.x - x, floor.y - y, -h_mm), z = axis(), xr = right(), yd = z.cross(xr);
    const double zc = d.dot(z), xn = d.dot(xr) / zc, yn = d.dot(yd) / zc;
    const double r2 = xn * xn + yn * yn, radial = 1 + dist[0] * r2 + dist[1] * r2 * r2 + dist[4] * r2 * r2 * r2;
    const double xd = xn * radial + 2 * dist[2] * xn * yn + dist[3] * (r2 + 2 * xn * xn);
    const double yd_ = yn * radial + dist[2] * (r2 + 2 * yn * yn) + 2 * dist[3] * xn * yn;
    return {ppx() + f_px * xd, ppy() + f_px * yd_};
  }
  // The floor point seen at the principal point.
  cv::Point2d principal_floor() const {
    const cv::Vec3d z = axis();
    const double t = h_mm / -z[2];
    return {x + t * z[0], y + t * z[1]};
  }
};

struct SpecTape {
  int order;
  std::uint64_t mask;
  std::vector<int> taps;
  double module_mm;
  bool light_on_dark;
  std::uint64_t first_index;
  double offset_mm;
  SpecRoute route;
  double pitch() const { return 8 * module_mm; }
  std::uint64_t count() const { return static_cast<std::uint64_t>(std::floor((route.length() - offset_mm) / pitch())) + 1; }
};

// The layout file with SPEC §3's keys only.
nlohmann::json spec_layout(const SpecTape& t) {
  nlohmann::json segments = nlohmann::json::array({{{"line", t.route.line_mm}}});
  if (t.route.radius_mm > 0) segments.push_back({{"arc", {{"radius", t.route.radius_mm}, {"angle", t.route.arc_deg}}}});
  char poly[32];
  std::snprintf(poly, sizeof poly, "0x%llx", static_cast<unsigned long long>(t.mask));
  return {{"format", "guidepath-layout/1"},
          {"sequence", {{"order", t.order}, {"polynomial", poly}, {"taps", t.taps}, {"fill", "0...01"}, {"period", (1ull << t.order) - 1}}},
          {"tape",
           {{"template", "eh5"}, {"module_mm", t.module_mm}, {"pitch_mm", t.pitch()}, {"band_mm", 9 * t.module_mm},
            {"polarity", t.light_on_dark ? "light-on-dark" : "dark-on-light"}}},
          {"routes",
           {{{"id", "main"},
             {"first_index", t.first_index},
             {"count", t.count()},
             {"offset_mm", t.offset_mm},
             {"length_mm", t.route.length()},
             {"path", {{"start", {{"x", t.route.x0}, {"y", t.route.y0}, {"heading", t.route.heading_deg}}}, {"segments", segments}}},
             {"omitted", nlohmann::json::array()}}}},
          {"milestone_period", 64}};
}

// How the view is drawn: the floor's grey against the tape's (the same:
// glyphs printed straight on the floor), and smooth (4x4 samples a pixel,
// a little blur) or sharp (one sample, no blur: hard, aliased edges).
struct Drawing {
  int floor_grey = 110;
  bool smooth = true;
  int ink_grey = -1;  // -1: 30 dark on light, 225 light on dark
};

// The view: the floor, the code band (glyph plus two modules each side) and
// each glyph's inked modules, rigid squares turned to the tangent at their
// centre (SPEC §2).
cv::Mat spec_view(const SpecTape& t, const SpecCamera& cam, const Drawing& how) {
  const int kSuper = how.smooth ? 4 : 1, kShift = 4;
  const int floor_grey = how.floor_grey, paper = t.light_on_dark ? 30 : 225, ink = how.ink_grey >= 0 ? how.ink_grey : t.light_on_dark ? 225 : 30;
  cv::Mat big(cam.height * kSuper, cam.width * kSuper, CV_8UC1, cv::Scalar(floor_grey));
  auto visible = [&](const cv::Point2d& floor) {
    const cv::Vec3d d(floor.x - cam.x, floor.y - cam.y, -cam.h_mm);
    if (d.dot(cam.axis()) < 1) return false;
    const cv::Point2d p = cam.project(floor);
    return p.x > -400 && p.y > -400 && p.x < cam.width + 400 && p.y < cam.height + 400;
  };
  auto fill = [&](const std::vector<cv::Point2d>& floor, int grey) {
    std::vector<cv::Point> px;
    for (const auto& q : floor) {
      if (!visible(q)) return;
      // Pixel centres at integers (SPEC §3): pixel (0, 0) covers [-0.5, 0.5).
      const cv::Point2d p = cam.project(q) * kSuper + cv::Point2d(0.5 * (kSuper - 1), 0.5 * (kSuper - 1));
      px.emplace_back(static_cast<int>(std::lround(p.x * (1 << kShift))), static_cast<int>(std::lround(p.y * (1 << kShift))));
    }
    cv::fillConvexPoly(big, px, cv::Scalar(grey), cv::LINE_8, kShift);
  };
  const double m = t.module_mm, half_band = 4.5 * m;
  for (double s = 0; s < t.route.length(); s += 2) {  // the band in 2 mm slices
    const double s1 = std::min(s + 2.2, t.route.length());
    double h0, h1;
    const cv::Point2d a = t.route.at(s, &h0), b = t.route.at(s1, &h1);
    const cv::Point2d n0(-std::sin(h0), std::cos(h0)), n1(-std::sin(h1), std::cos(h1));
    fill({a + half_band * n0, b + half_band * n1, b - half_band * n1, a - half_band * n0}, paper);
  }
  const std::vector<int> bits = spec_sequence(t.order, t.mask, t.first_index + t.count());
  for (std::uint64_t k = 0; k < t.count(); ++k) {
    double h;
    const cv::Point2d c = t.route.at(t.offset_mm + static_cast<double>(k) * t.pitch(), &h);
    const cv::Point2d along(std::cos(h), std::sin(h)), left(-std::sin(h), std::cos(h));
    const char* const* pic = bits[t.first_index + k] ? kE : kH;
    // Module (r, col): along from (col - 2.5) m, rows from the top (the left
    // of increasing index) down.
    for (int r = 0; r < 5; ++r)
      for (int col = 0; col < 5; ++col) {
        if (pic[r][col] != '#') continue;
        const double u0 = (col - 2.5) * m, u1 = u0 + m, v0 = (2.5 - r) * m, v1 = v0 - m;
        fill({c + u0 * along + v0 * left, c + u1 * along + v0 * left, c + u1 * along + v1 * left, c + u0 * along + v1 * left}, ink);
      }
  }
  if (!how.smooth) return big;
  cv::Mat img;
  cv::resize(big, img, cv::Size(cam.width, cam.height), 0, 0, cv::INTER_AREA);
  cv::GaussianBlur(img, img, {0, 0}, 0.6);
  return img;
}

struct Case {
  const char* what;
  SpecTape tape;
  double cam_s, cam_lateral, cam_yaw_from_track_deg, h_mm, pitch_deg, f_px;
  double max_s_error_mm, max_lateral_error_mm;
  Drawing how = {};
  double cx = -1, cy = -1;       // the camera's principal point (-1: the image centre)
  std::array<double, 5> dist{};  // and lens; decoded without a camera file only where there is none
  int width = 1280, height = 720;
  DecodeOptions options = {};
};

void expect_reads(const Case& c) {
  SCOPED_TRACE(c.what);
  const SpecTape& t = c.tape;
  const guidepath::gen::Layout layout = guidepath::gen::layout_from_json(spec_layout(t), "spec_layout.json");
  // The camera stands over (cam_s, cam_lateral), turned cam_yaw from the
  // direction of increasing index; for an oblique view its principal point
  // looks further along.
  double h = 0;
  const cv::Point2d foot = t.route.at(c.cam_s, &h) + c.cam_lateral * cv::Point2d(-std::sin(h), std::cos(h));
  const SpecCamera cam{c.width, c.height, c.f_px, foot.x, foot.y, c.h_mm, h * 180 / kPi + c.cam_yaw_from_track_deg, c.pitch_deg, c.cx, c.cy, c.dist};
  const bool plain = c.cx < 0 && c.cy < 0 && c.dist == std::array<double, 5>{};
  const cv::Mat img = spec_view(t, cam, c.how);
  const cv::Point2d seen = cam.principal_floor();
  const cv::Point2d truth = t.route.track(seen);
  // The direction of increasing index at the principal point: the track
  // frame's s axis there (the tangent at its foot on the route), as it
  // appears in the image. Off a curve in an oblique view this differs from
  // the tape's own direction at the foot by several degrees.
  double hs;
  t.route.at(truth.x, &hs);
  const cv::Point2d a = cam.project(seen), b = cam.project(seen + cv::Point2d(std::cos(hs), std::sin(hs)));
  const double angle = std::atan2(-(b.y - a.y), b.x - a.x) * 180 / kPi;
  const std::uint64_t index = t.first_index + static_cast<std::uint64_t>(std::floor((truth.x - t.offset_mm) / t.pitch() + 0.5));

  // The camera block (SPEC §4): its nadir in track coordinates, height,
  // yaw from the direction of increasing index counter-clockwise, pitch
  // below the horizontal, roll 0; from a camera file, and self-calibrated
  // where the view shows perspective.
  auto expect_camera = [&](const Fix& f, const char* how) {
    SCOPED_TRACE(how);
    ASSERT_TRUE(f.camera.has_value()) << f.self_calibration;
    const cv::Point2d nadir = t.route.track(cv::Point2d(cam.x, cam.y));
    EXPECT_NEAR(f.camera->s_mm, nadir.x, 0.01 * c.h_mm);
    EXPECT_NEAR(f.camera->lateral_mm, nadir.y, 0.01 * c.h_mm);
    EXPECT_NEAR(f.camera->x_mm, cam.x, 0.01 * c.h_mm);
    EXPECT_NEAR(f.camera->y_mm, cam.y, 0.01 * c.h_mm);
    EXPECT_NEAR(f.camera->height_mm, c.h_mm, 0.01 * c.h_mm);
    EXPECT_NEAR(std::remainder(f.camera->yaw_deg - c.cam_yaw_from_track_deg, 360.0), 0, 0.5);
    EXPECT_NEAR(f.camera->pitch_deg, c.pitch_deg, 0.5);
    EXPECT_NEAR(f.camera->roll_deg, 0, 0.5);
  };
  guidepath::Camera file;
  file.width = cam.width;
  file.height = cam.height;
  file.fx = file.fy = cam.f_px;
  file.cx = cam.ppx();
  file.cy = cam.ppy();
  file.dist = cam.dist;
  file.mount = guidepath::CameraMount{c.h_mm, c.pitch_deg, 0};  // the camera sits exactly on it: the flat-earth model is exact
  for (const bool with_file : {false, true}) {
    if (!with_file && !plain) continue;  // the principal point and the lens are the camera file's
    SCOPED_TRACE(with_file ? "with a camera file" : "without a camera file");
    const Decoder decoder(layout, with_file ? std::optional<guidepath::Camera>(file) : std::nullopt, c.options);
    const Fix f = decoder.decode(img);
    ASSERT_EQ(f.status, "fix") << f.reason;
    EXPECT_EQ(f.route, "main");
    EXPECT_EQ(f.index, index);
    EXPECT_NEAR(f.s_mm, truth.x, c.max_s_error_mm);
    EXPECT_NEAR(f.lateral_mm, truth.y, c.max_lateral_error_mm);
    EXPECT_NEAR(std::remainder(f.track_angle_deg - angle, 360.0), 0, 0.5);
    EXPECT_NEAR(f.x_mm, seen.x, 2 * std::max(c.max_s_error_mm, c.max_lateral_error_mm));
    EXPECT_NEAR(f.y_mm, seen.y, 2 * std::max(c.max_s_error_mm, c.max_lateral_error_mm));
    if (with_file) {
      expect_camera(f, "calibrated");
      ASSERT_TRUE(f.flat_earth.has_value());
      const cv::Point2d nadir = t.route.track(cv::Point2d(cam.x, cam.y));
      EXPECT_NEAR(f.flat_earth->s_mm, nadir.x, 0.01 * c.h_mm);
      EXPECT_NEAR(f.flat_earth->lateral_mm, nadir.y, 0.01 * c.h_mm);
      EXPECT_NEAR(std::remainder(f.flat_earth->yaw_deg - c.cam_yaw_from_track_deg, 360.0), 0, 0.5);
    }
    else if (c.pitch_deg < 80) expect_camera(f, "self-calibrated");
    else EXPECT_FALSE(f.camera.has_value()) << "a camera looking straight down cannot see its focal length: " << f.to_json("x").dump();
  }
}

// The thesis' order 8 (x^8+x^4+x^3+x^2+1) on a line starting away from the
// origin, seen straight down, off the centre line and turned: lateral's and
// the track angle's signs, the offset and the index range.
TEST(SpecViews, DownwardOrder8DarkOnLight) {
  expect_reads({"order 8, downward", {8, 0x11d, {8, 4, 3, 2, 0}, 3, false, 0, 12, {250, -120, 30, 3000, 0, 0}}, 1500, 7, 75, 400, 90, 900, 0.15, 0.15});
}

// A calibrated camera file as OpenCV writes one: a principal point off the
// image centre and barrel distortion with tangential terms, the forward
// camera's oblique view and a reading head's.
TEST(SpecViews, CalibratedLensWithAnOffCentrePrincipalPoint) {
  Case forward{"order 12, forward, lens", {12, 0x1053, {12, 6, 4, 1, 0}, 3, false, 0, 12, {100, 50, 10, 4000, 0, 0}}, 2000, -6, 3, 400, 40, 900, 1.0, 1.0};
  forward.cx = 652.3;
  forward.cy = 347.8;
  forward.dist = {-0.21, 0.05, 0.0012, -0.0008, 0};
  expect_reads(forward);
  Case head{"order 12, head, lens", {12, 0x1053, {12, 6, 4, 1, 0}, 0.5, false, 0, 2, {0, 0, 0, 2000, 0, 0}}, 1001.3, 1, 92, 100, 90, 1065, 0.06, 0.06};
  head.cx = 631.1;
  head.cy = 366.4;
  head.dist = {-0.12, 0.03, 0, 0, 0};
  expect_reads(head);
}

// The same tape's glyphs printed straight on a white floor (no band to
// see), drawn without anti-aliasing or blur.
TEST(SpecViews, GlyphsOnAWhiteFloorWithHardEdges) {
  expect_reads({"order 8, on white, sharp", {8, 0x11d, {8, 4, 3, 2, 0}, 3, false, 0, 12, {250, -120, 30, 3000, 0, 0}}, 1500, -4, 100, 400, 90, 900, 0.2, 0.2, {225, false}});
}

// A tape darker than the floor around it: dark glyphs on a light tape laid
// on a white floor, and light glyphs on a dark tape on a black one, small
// in a large frame (3.25 px a module at 1920x1080). The threshold's local
// mean is then mostly the floor's, the tape's paper falls below it with its
// glyphs, and the code band comes out as one dark region. detect_glyphs
// splits it at its own grey level (split_region) and tries a window a
// third as wide (retry_window_scale); each alone reads these views, and
// with neither they are "no glyphs found".
TEST(SpecViews, TapeDarkerThanTheFloorInALargeFrame) {
  for (const bool light_on_dark : {false, true})
    for (const bool split : {false, true}) {
      Case c{light_on_dark ? "light on dark, black floor" : "dark on light, white floor",
             {12, 0x1053, {12, 6, 4, 1, 0}, 1, light_on_dark, 0, 4, {0, 0, 20, 3000, 0, 0}},
             1500, 2, 80, 400, 90, 1300, 0.2, 0.2, {light_on_dark ? 0 : 255, true}};
      c.width = 1920;
      c.height = 1080;
      c.options.split_dark_regions = split;
      if (split) c.options.retry_window_scale = 0;
      SCOPED_TRACE(split ? "split, no smaller window" : "smaller window, no split");
      expect_reads(c);
    }
}

// The other way round: a light tape on a black floor, printed in a grey
// ink (75), small in a large frame. The wide window's mean is mostly the
// floor's and falls below the ink, so the glyphs threshold as paper (there
// is nothing to split); detect_glyphs tries again with a window a third as
// wide (DecodeOptions::retry_window_scale): without that, "no glyphs
// found".
TEST(SpecViews, GreyInkOnATapeOnABlackFloorInALargeFrame) {
  Case c{"grey ink, black floor", {12, 0x1053, {12, 6, 4, 1, 0}, 1, false, 0, 4, {0, 0, 20, 3000, 0, 0}}, 1500, 2, 80, 400, 90, 1300, 0.2, 0.2, {5, true, 75}};
  c.width = 1920;
  c.height = 1080;
  expect_reads(c);
}

// Light glyphs on a dark tape laid on a floor as dark, sharp.
TEST(SpecViews, LightOnDarkOnADarkFloorWithHardEdges) {
  expect_reads({"order 12, light on dark, sharp", {12, 0x1053, {12, 6, 4, 1, 0}, 0.5, true, 200, 1, {0, 0, -90, 2000, 0, 0}}, 900, 1, 85, 100, 90, 1065, 0.06, 0.06, {30, false}});
}

// A reading head's small modules, light glyphs on a dark tape, a tape that
// starts at index 200 with its own offset.
TEST(SpecViews, ReadingHeadOrder12LightOnDark) {
  expect_reads({"order 12, head", {12, 0x1053, {12, 6, 4, 1, 0}, 0.5, true, 200, 1, {0, 0, -90, 2000, 0, 0}}, 900, -1.5, 95, 100, 90, 1065, 0.05, 0.05});
}

// A polynomial other than the default (x^10+x^7+1), the forward camera's
// oblique view of a curve.
TEST(SpecViews, ForwardViewOfACurveWithAnotherPolynomial) {
  expect_reads({"order 10, forward", {10, 0x481, {10, 7, 0}, 3, false, 40, 12, {0, 0, 0, 1000, 1500, 60}}, 1200, 5, -4, 400, 40, 900, 1.5, 1.5});
}

}  // namespace
