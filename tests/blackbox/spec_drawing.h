#pragma once
// Views of tapes drawn from SPEC §1-§4 alone, as another program would draw
// them: its own sequence generator, the SPEC's glyph pictures as text, glyph
// placement and a pinhole camera written out here, and a layout file holding
// only the keys SPEC §3 lists (with the fill abbreviated as its example
// writes it). Nothing of gen's or render's drawing is used. For
// spec_view_test and bench/spec_sweep.
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <numbers>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "common/camera.h"

namespace guidepath::spec_drawing {

inline constexpr double kPi = std::numbers::pi;
inline double rad(double deg) { return deg * kPi / 180; }

// SPEC §1: a(0) .. a(n-2) = 0, a(n-1) = 1, a(i+n) = XOR of a(i+k) over the
// polynomial's coefficients c_k = 1, k = 0 .. n-1 (bit k of the mask).
inline std::vector<int> spec_sequence(int n, std::uint64_t mask, std::size_t count) {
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
inline const char* const kE[5] = {"#####", "#....", "#####", "#....", "#####"};
inline const char* const kH[5] = {"#...#", "#...#", "#####", "#...#", "#...#"};

// A route of SPEC §3's turtle segments: a line, then an arc (angle > 0
// counter-clockwise).
struct SpecRoute {
  double x0, y0, heading_deg, line_mm, radius_mm, arc_deg;
  double length() const { return line_mm + radius_mm * rad(std::abs(arc_deg)); }
  // The point at arc length s and the tangent's heading (radians); past
  // the ends, along the end's tangent (SPEC §4's track coordinates there).
  cv::Point2d at(double s, double* heading) const {
    if (s > length() && radius_mm > 0) {
      const cv::Point2d e = at(length(), heading);
      return e + (s - length()) * cv::Point2d(std::cos(*heading), std::sin(*heading));
    }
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
// horizontal, turned roll_deg about it; principal point at the image centre (SPEC §3) unless
// given, and OpenCV's lens model (k1, k2, p1, p2, k3) where dist is.
struct SpecCamera {
  int width = 1280, height = 720;
  double f_px, x, y, h_mm, yaw_deg, pitch_deg;
  double cx = -1, cy = -1;       // -1: the image centre
  std::array<double, 5> dist{};  // k1, k2, p1, p2, k3
  double roll_deg = 0;           // about the optical axis (the sweep's; the tests' cameras are level)
  double ppx() const { return cx >= 0 ? cx : (width - 1) / 2.0; }
  double ppy() const { return cy >= 0 ? cy : (height - 1) / 2.0; }
  cv::Vec3d right() const { return {std::sin(rad(yaw_deg)), -std::cos(rad(yaw_deg)), 0}; }
  cv::Vec3d axis() const {
    const double p = rad(pitch_deg), a = rad(yaw_deg);
    return {std::cos(p) * std::cos(a), std::cos(p) * std::sin(a), -std::sin(p)};
  }
  // Whether the camera sees a floor point: in front of it, and inside the
  // lens model's range, where the distorted radius still grows with the
  // true one (d/dr r (1 + k1 r^2 + k2 r^4 + k3 r^6) > 0). A strong barrel
  // term folds the model back past that radius, and floor far outside the
  // field of view would be drawn into the frame, as no lens shows it.
  bool sees(const cv::Point2d& floor) const {
    const cv::Vec3d d(floor.x - x, floor.y - y, -h_mm), z = axis();
    const double zc = d.dot(z);
    if (zc < 1) return false;
    const double r2 = (d.dot(d) - zc * zc) / (zc * zc);
    return 1 + 3 * dist[0] * r2 + 5 * dist[1] * r2 * r2 + 7 * dist[4] * r2 * r2 * r2 > 0.05;
  }
  cv::Point2d project(const cv::Point2d& floor) const {
    const cv::Vec3d d(floor.x - x, floor.y - y, -h_mm), z = axis(), xr0 = right(), yd0 = z.cross(xr0);
    const double cr = std::cos(rad(roll_deg)), sr = std::sin(rad(roll_deg));
    const cv::Vec3d xr = cr * xr0 + sr * yd0, yd = -sr * xr0 + cr * yd0;
    const double zc = d.dot(z), xn = d.dot(xr) / zc, yn = d.dot(yd) / zc;
    const double r2 = xn * xn + yn * yn, radial = 1 + dist[0] * r2 + dist[1] * r2 * r2 + dist[4] * r2 * r2 * r2;
    const double xd = xn * radial + 2 * dist[2] * xn * yn + dist[3] * (r2 + 2 * xn * xn);
    const double yd_ = yn * radial + dist[2] * (r2 + 2 * yn * yn) + 2 * dist[3] * xn * yn;
    return {ppx() + f_px * xd, ppy() + f_px * yd_};
  }
  // Its camera file, as a calibration would write it (SPEC §3): focal
  // length, principal point and lens; no mount.
  guidepath::Camera file() const {
    guidepath::Camera c;
    c.width = width;
    c.height = height;
    c.fx = c.fy = f_px;
    c.cx = ppx();
    c.cy = ppy();
    c.dist = dist;
    return c;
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

// Each glyph's centre as the camera sees it (index k from first_index;
// far off the frame where the camera does not see it), and the glyph whose
// centre is nearest an image point, with its distance.
inline std::vector<cv::Point2d> glyph_centres_in_image(const SpecTape& t, const SpecCamera& cam) {
  std::vector<cv::Point2d> out(t.count(), cv::Point2d(-1e9, -1e9));
  for (std::uint64_t k = 0; k < t.count(); ++k) {
    double h;
    const cv::Point2d c = t.route.at(t.offset_mm + static_cast<double>(k) * t.pitch(), &h);
    if (cam.sees(c)) out[k] = cam.project(c);
  }
  return out;
}
inline std::size_t nearest_glyph(const std::vector<cv::Point2d>& centres, const cv::Point2d& p, double* distance) {
  double best = 1e300;
  std::size_t nearest = 0;
  for (std::size_t k = 0; k < centres.size(); ++k) {
    const double d = cv::norm(centres[k] - p);
    if (d < best) best = d, nearest = k;
  }
  *distance = best;
  return nearest;
}

// The layout file with SPEC §3's keys only.
inline nlohmann::json spec_layout(const SpecTape& t) {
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
inline cv::Mat spec_view(const SpecTape& t, const SpecCamera& cam, const Drawing& how) {
  const int kSuper = how.smooth ? 4 : 1, kShift = 4;
  const int floor_grey = how.floor_grey, paper = t.light_on_dark ? 30 : 225, ink = how.ink_grey >= 0 ? how.ink_grey : t.light_on_dark ? 225 : 30;
  cv::Mat big(cam.height * kSuper, cam.width * kSuper, CV_8UC1, cv::Scalar(floor_grey));
  auto visible = [&](const cv::Point2d& floor) {
    if (!cam.sees(floor)) return false;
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

}  // namespace guidepath::spec_drawing
