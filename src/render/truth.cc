#include "render/truth.h"

#include <cmath>
#include <numbers>
#include <limits>

namespace guidepath::render {

VisibleGlyphs visible_glyphs(const Scene& scene, const ViewGeometry& view, int route, bool include_omitted) {
  VisibleGlyphs out;
  out.min_module_px = std::numeric_limits<double>::infinity();
  const Camera& c = view.camera();
  const double m = scene.layout().tape.module_mm, h = scene.layout().tape.glyph_mm() / 2;
  const cv::Rect2d box = footprint_box(view, h);
  for (int gi : scene.glyphs_in(box.x, box.y, box.x + box.width, box.y + box.height)) {
    const gen::Glyph& g = scene.glyphs()[static_cast<std::size_t>(gi)];
    if ((!g.printed && !include_omitted) || (route >= 0 && g.route != route)) continue;
    const double ct = std::cos(g.pose.heading_rad), sn = std::sin(g.pose.heading_rad);
    double u[4], v[4];
    bool inside = true;
    const double du[4] = {-h, h, h, -h}, dv[4] = {h, h, -h, -h};
    for (int k = 0; k < 4 && inside; ++k) {
      const double x = g.pose.x_mm + du[k] * ct - dv[k] * sn, y = g.pose.y_mm + du[k] * sn + dv[k] * ct;
      inside = view.pixel_of_floor(x, y, u[k], v[k]) && u[k] >= 0 && v[k] >= 0 && u[k] <= c.width - 1 && v[k] <= c.height - 1;
    }
    if (!inside) continue;
    out.glyphs.push_back(gi);
    double mine = std::numeric_limits<double>::infinity();
    for (int k = 0; k < 4; ++k) mine = std::min(mine, std::hypot(u[(k + 1) % 4] - u[k], v[(k + 1) % 4] - v[k]) / (2 * h / m));
    out.module_px.push_back(mine);
    out.min_module_px = std::min(out.min_module_px, mine);
  }
  if (out.glyphs.empty()) out.min_module_px = 0;
  return out;
}

nlohmann::json view_truth(const Scene& scene, const ViewGeometry& view, const std::string& image_name) {
  const gen::Layout& layout = scene.layout();
  const Camera& cam = view.camera();
  const CameraPose& pose = view.pose();
  nlohmann::json j = {{"image", image_name}};
  double hit[3];
  if (!view.floor_at_pixel(cam.cx, cam.cy, hit)) {
    j["status"] = "no_fix";
    j["reason"] = "the principal ray does not meet the floor";
    return j;
  }
  // Nearest route to the principal point's floor point.
  int best = -1;
  gen::TrackPoint tp;
  for (std::size_t r = 0; r < layout.routes.size(); ++r) {
    const gen::TrackPoint t = layout.routes[r].geometry.project(hit[0], hit[1]);
    if (best < 0 || t.distance_mm < tp.distance_mm) {
      best = static_cast<int>(r);
      tp = t;
    }
  }
  const gen::RouteLayout& route = layout.routes[static_cast<std::size_t>(best)];
  const double pitch = layout.tape.pitch_mm();
  const double k = std::floor((tp.s_mm - route.offset_mm) / pitch + 0.5);
  // Past the route's end the track coordinates continue along its tangent
  // (SPEC §4 as decode reports them); the cell is the end one, as before.
  const gen::TrackPoint tc = route.geometry.track_coordinates(hit[0], hit[1]);
  j["route"] = route.id;
  j["s_mm"] = tc.s_mm;
  j["lateral_mm"] = tc.lateral_mm;
  j["x_mm"] = hit[0];
  j["y_mm"] = hit[1];
  // Direction of increasing index in the image at that point.
  const gen::Pose2 p = route.geometry.pose_at(tp.s_mm);
  double u0, v0, u1, v1;
  const double px = hit[0], py = hit[1];
  if (view.pixel_of_floor(px, py, u0, v0) && view.pixel_of_floor(px + std::cos(p.heading_rad), py + std::sin(p.heading_rad), u1, v1))
    j["track_angle_deg"] = std::atan2(-(v1 - v0), u1 - u0) * 180 / std::numbers::pi;
  const bool coded = k >= 0 && k < static_cast<double>(route.count) && tp.distance_mm < 2 * layout.tape.band_mm() + 1000;
  if (coded) {
    j["status"] = "fix";
    j["reason"] = "";
    j["index"] = route.first_index + static_cast<std::uint64_t>(k);
  } else {
    j["status"] = "no_fix";
    j["reason"] = k < 0 || k >= static_cast<double>(route.count) ? "the principal point is beyond the coded stretch of the route"
                                                                 : "the principal point is off the track";
  }
  // The camera: nadir in track coordinates, height, angles at the nadir.
  const gen::TrackPoint nad = route.geometry.track_coordinates(pose.x_mm, pose.y_mm);
  const gen::Pose2 pn = route.geometry.pose_at(nad.s_mm);
  j["camera"] = {{"s_mm", nad.s_mm},
                 {"lateral_mm", nad.lateral_mm},
                 {"x_mm", pose.x_mm},
                 {"y_mm", pose.y_mm},
                 {"height_mm", pose.z_mm - view.floor().height_at(pose.x_mm, pose.y_mm)},
                 {"yaw_deg", gen::wrap_deg(pose.heading_deg - pn.heading_rad * 180 / std::numbers::pi)},
                 {"pitch_deg", pose.pitch_deg},
                 {"roll_deg", pose.roll_deg},
                 {"focal_px", cam.fx},
                 {"self_calibrated", false}};
  // Visible glyphs of that route, in index order ('-' where one is hidden).
  const VisibleGlyphs vis = visible_glyphs(scene, view, best);
  std::string window;
  if (!vis.glyphs.empty()) {
    std::uint64_t lo = ~0ULL, hi = 0;
    for (int gi : vis.glyphs) {
      lo = std::min(lo, scene.glyphs()[static_cast<std::size_t>(gi)].index);
      hi = std::max(hi, scene.glyphs()[static_cast<std::size_t>(gi)].index);
    }
    window.assign(static_cast<std::size_t>(hi - lo + 1), '-');
    for (int gi : vis.glyphs) {
      const auto& g = scene.glyphs()[static_cast<std::size_t>(gi)];
      window[static_cast<std::size_t>(g.index - lo)] = static_cast<char>('0' + g.bit);
    }
    j["first_visible_index"] = lo;
  }
  j["window"] = window;
  j["symbols"] = vis.glyphs.size();
  j["corrected"] = 0;
  j["time_ms"] = 0;
  return j;
}

}  // namespace guidepath::render
