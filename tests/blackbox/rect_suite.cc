// Rendered rectangle views (rect_suite.h).
#include "tests/blackbox/rect_suite.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <opencv2/imgcodecs.hpp>
#include <numbers>
#include <random>

#include "common/rect_scene.h"
#include "decode/decoder.h"
#include "decode/rect_reader.h"
#include "gen/layout.h"
#include "render/rect_sim.h"

namespace guidepath::blackbox {

double median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

namespace {
// One view of the scene on a floor with (or without) clutter, noise and
// blur; the clutter and degradation seeds drawn from rng, in that order.
cv::Mat render_with(const render::Scene& scene, const Camera& cam, const CameraPose& pose, bool clutter, double noise, double blur, std::mt19937_64& rng) {
  render::RenderOptions ro;
  ro.clutter = clutter;
  ro.clutter_seed = rng();
  ro.degrade.noise_sigma = noise;
  ro.degrade.blur_sigma_px = blur;
  ro.degrade.seed = rng();
  const render::ViewGeometry view(cam, pose, ro.floor);
  return render::render_view(scene, view, ro);
}
}  // namespace

RectSuiteResult run_rect_suite(const RectSuiteOptions& o) {
  RectSuiteResult res;
  std::mt19937_64 rng(o.seed);
  const double unit_mm = 400;  // half-diagonal
  Camera cam;
  cam.width = 1280;
  cam.height = 960;
  cam.cx = 639.5;
  cam.cy = 479.5;
  double total_ms = 0;
  while (res.views < o.views) {
    rect::Scene sc = rect::random_view(rng);
    sc.principal_point = {cam.cx, cam.cy};
    if (sc.side_angle_deg() < 10 || sc.angular_size_deg() < 20 || sc.tilt_deg() < 20 || !sc.inside(40)) continue;
    cam.fx = cam.fy = sc.f_px;
    const double w = sc.w * unit_mm, h = sc.h * unit_mm;
    const double frame = o.frame ? std::max(12.0, 0.12 * std::min(w, h)) : 0;
    const gen::Layout layout = render::rect_layout(w, h, frame);
    const render::Scene scene(layout);
    const cv::Vec3d C = sc.C * unit_mm;
    double Rr[3][3], Cc[3] = {C[0], C[1], C[2]};
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) Rr[a][b] = sc.R(a, b);
    const CameraPose pose = pose_from_frame(Rr, Cc);
    const render::RectTruth truth = render::rect_truth(cam, pose, layout.markers.front());
    if (!truth.in_view) continue;
    const cv::Mat img = render_with(scene, cam, pose, o.clutter, o.noise, o.blur, rng);
    ++res.views;
    decode::RectReadOptions rop;
    rop.width_mm = w;
    rop.max_sigma_f = 1e9;  // measure every solution; the gate is measured separately
    const decode::RectReader reader(o.calibrated ? std::optional<Camera>(cam) : std::nullopt, rop);
    const decode::RectResult r = reader.read(img);
    total_ms += r.time_ms;
    if (r.status == "no_rect") {
      if (const char* dbg = std::getenv("RECT_SUITE_DEBUG")) cv::imwrite(std::string(dbg) + "/none_" + std::to_string(res.views) + ".png", img);
      continue;
    }
    // The detector labels corners by its own order: align them with V0..V3.
    double best = 1e300;
    rect::Quad aligned;
    for (int shift = 0; shift < 4; ++shift)
      for (int dir : {1, -1}) {
        rect::Quad q;
        double worst = 0;
        for (int i = 0; i < 4; ++i) {
          q[static_cast<std::size_t>(i)] = r.quad.corners[static_cast<std::size_t>(((shift + dir * i) % 4 + 4) % 4)];
          worst = std::max(worst, cv::norm(q[static_cast<std::size_t>(i)] - truth.quad[static_cast<std::size_t>(i)]));
        }
        if (worst < best) {
          best = worst;
          aligned = q;
        }
      }
    if (best > 2) {
      if (const char* dbg = std::getenv("RECT_SUITE_DEBUG")) {
        const std::string base = std::string(dbg) + "/miss_" + std::to_string(res.views);
        cv::imwrite(base + ".png", reader.overlay(img, r));
        cv::imwrite(base + "_raw.png", img);
      }
      continue;
    }
    ++res.found;
    res.corner_err_px.push_back(best);
    const decode::RectResult s = reader.solve(aligned, img.size());
    if (s.status != "ok") continue;
    ++res.solved;
    res.f_err.push_back(std::abs(s.solution.f_px - sc.f_px) / sc.f_px);
    res.aspect_err.push_back(std::abs(s.solution.aspect - sc.w / sc.h) / (sc.w / sc.h));
    res.rotation_deg.push_back(rect::rotation_error_deg(s.solution.R, truth.scene.R));
    res.position_err.push_back(cv::norm(s.solution.camera_rect - truth.scene.C) / cv::norm(truth.scene.C));
  }
  res.mean_ms = total_ms / std::max(1, res.views);
  return res;
}

MarkerSuiteResult run_marker_suite(const std::string& root, const MarkerSuiteOptions& o) {
  MarkerSuiteResult res;
  const gen::Layout layout = gen::build_layout(gen::read_path_file(root + "/examples/dock.json"), gen::GenOptions{});
  const render::Scene scene(layout);
  const Camera cam = read_camera(root + "/examples/cameras/forward.json");
  const decode::Decoder decoder(layout, o.calibrated ? std::optional<Camera>(cam) : std::nullopt);
  const gen::Marker& m = layout.markers.front();
  std::mt19937_64 rng(o.seed);
  std::uniform_real_distribution<double> U(0, 1);
  const double pi = std::numbers::pi;
  double total_ms = 0;
  while (res.views < o.views) {
    const double side = U(rng) < 0.5 ? -1 : 1;
    const double bearing = side * (o.min_bearing_deg + (o.bearing_deg - o.min_bearing_deg) * U(rng));
    const double d = 700 + 600 * U(rng);
    const double axis = (m.heading_deg + 90 + bearing) * pi / 180;  // the marker's +Y side, where the route comes from
    CameraPose p;
    p.x_mm = m.x_mm + d * std::cos(axis);
    p.y_mm = m.y_mm + d * std::sin(axis);
    p.z_mm = cam.mount->height_mm;
    p.heading_deg = m.heading_deg - 90 + bearing + 10 * (U(rng) - 0.5);
    p.pitch_deg = cam.mount->pitch_deg;
    p.roll_deg = 0;
    const render::RectTruth truth = render::rect_truth(cam, p, m);
    if (!truth.in_view) continue;
    const cv::Mat img = render_with(scene, cam, p, true, o.noise, o.blur, rng);
    ++res.views;
    const decode::Fix f = decoder.decode(img);
    total_ms += f.time_ms;
    if (!f.marker) continue;
    const double err = std::hypot(f.marker->x_mm - p.x_mm, f.marker->y_mm - p.y_mm);
    if (f.marker->id != m.id || err > 100) {
      ++res.wrong;
      continue;
    }
    ++res.found;
    res.position_mm.push_back(err);
    res.height_err.push_back(std::abs(f.marker->z_mm - p.z_mm) / p.z_mm);
    res.focal_err.push_back(std::abs(f.marker->focal_px - cam.fx) / cam.fx);
  }
  res.mean_ms = total_ms / std::max(1, res.views);
  return res;
}

}  // namespace guidepath::blackbox
