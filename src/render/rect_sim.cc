// `simulate --rect` (rect_sim.h).
#include "render/rect_sim.h"

#include <cmath>
#include <numbers>

#include "common/error.h"
#include "render/simulate.h"

namespace guidepath::render {

void RectDriveOptions::check() const {
  if (!(rect_width_mm >= 20 && rect_height_mm >= 20 && rect_width_mm <= 20000 && rect_height_mm <= 20000))
    throw_input_error("--rect", "width and height must be 20..20000 mm");
  if (!(frame_mm >= 0 && 4 * frame_mm <= std::min(rect_width_mm, rect_height_mm)))
    throw_input_error("--rect", "the frame may be at most a quarter of the smaller side (its opening holds a key square as wide as the frame); 0: a filled rectangle");
  if (!(from_mm > 0 && to_mm > 0)) throw_input_error("--from/--to", "distances from the rectangle's centre must be positive");
  if (!(speed_mm_s > 0)) throw_input_error("--speed", "must be positive");
  if (!(fps > 0 && fps <= 1000)) throw_input_error("--fps", "must be in (0, 1000]");
  if (max_frames < 1) throw_input_error("--frames", "at least one frame");
}

gen::Layout rect_layout(double width_mm, double height_mm, double frame_mm) {
  gen::Layout l;
  // A valid (unused) sequence: the renderer's scene is built from a layout.
  l.order = 3;
  l.polynomial = 0b1011;
  l.period = 7;
  gen::Marker m;
  m.id = "rect";
  m.width_mm = width_mm;
  m.height_mm = height_mm;
  m.frame_mm = frame_mm;
  l.markers.push_back(m);
  return l;
}

std::vector<CameraPose> plan_rect_drive(const Camera& camera, const RectDriveOptions& o) {
  o.check();
  const double height = o.height_mm > 0 ? o.height_mm : (camera.mount ? camera.mount->height_mm : 0);
  const double pitch = o.pitch_deg != 0 ? o.pitch_deg : (camera.mount ? camera.mount->pitch_deg : 90);
  const double roll = o.roll_deg != 0 ? o.roll_deg : (camera.mount ? camera.mount->roll_deg : 0);
  if (!(height > 0)) throw_input_error("--height", "the camera needs a height above the floor (give --height or a camera mount)");
  const double a = o.approach_deg * std::numbers::pi / 180;
  // Approach along -Y turned by `a` about the centre: position at distance d.
  const double dist = std::abs(o.from_mm - o.to_mm);
  const double step = o.speed_mm_s / o.fps;
  const int n = std::min(o.max_frames, static_cast<int>(std::floor(dist / step)) + 1);
  std::vector<CameraPose> poses;
  for (int k = 0; k < n; ++k) {
    const double d = o.from_mm + (o.to_mm > o.from_mm ? 1 : -1) * k * step;
    const double travelled = k * step;
    const double lat = o.lateral_mm + o.lateral_wander_mm * std::sin(2 * std::numbers::pi * travelled / o.wander_period_mm);
    const double yaw = o.yaw_deg + o.yaw_wander_deg * std::sin(2 * std::numbers::pi * travelled / (1.37 * o.wander_period_mm));
    // In the approach frame the vehicle drives along +Y towards the centre at y = -d; lateral is to its left (-X).
    const double xp = -lat, yp = -d;
    CameraPose p;
    p.x_mm = xp * std::cos(a) - yp * std::sin(a);
    p.y_mm = xp * std::sin(a) + yp * std::cos(a);
    p.z_mm = height;
    p.heading_deg = 90 + o.approach_deg + yaw;
    p.pitch_deg = pitch;
    p.roll_deg = roll;
    poses.push_back(p);
  }
  return poses;
}

RectTruth rect_truth(const Camera& camera, const CameraPose& pose, const gen::Marker& marker) {
  RectTruth t;
  const CameraFrame F(pose);
  // The marker frame in the plant: centre (x, y), X axis at heading.
  const double h = marker.heading_deg * std::numbers::pi / 180, c = std::cos(h), s = std::sin(h);
  const cv::Matx33d plant_from_marker(c, -s, 0, s, c, 0, 0, 0, 1);
  const cv::Matx33d cam_from_plant(F.R[0][0], F.R[0][1], F.R[0][2], F.R[1][0], F.R[1][1], F.R[1][2], F.R[2][0], F.R[2][1], F.R[2][2]);
  t.scene.R = cam_from_plant * plant_from_marker;
  const cv::Vec3d Cp(F.C[0] - marker.x_mm, F.C[1] - marker.y_mm, F.C[2]);
  t.scene.C = plant_from_marker.t() * Cp;
  t.scene.f_px = camera.fx;
  t.scene.principal_point = {camera.cx, camera.cy};
  t.scene.width_px = camera.width;
  t.scene.height_px = camera.height;
  t.scene.w = marker.width_mm;
  t.scene.h = marker.height_mm;
  t.in_view = t.scene.in_front();
  for (int i = 0; i < 4 && t.in_view; ++i) {
    const cv::Vec3d X = t.scene.camera_from_rect(t.scene.corner(i));
    double u, v;
    camera.pixel_from_normalized(X[0] / X[2], X[1] / X[2], u, v);
    t.quad[static_cast<std::size_t>(i)] = cv::Vec2d(u, v);
    t.in_view = u >= 0 && v >= 0 && u <= camera.width - 1 && v <= camera.height - 1;
  }
  return t;
}

nlohmann::json RectTruth::to_json() const {
  nlohmann::json q = nlohmann::json::array();
  for (const auto& p : quad) q.push_back({p[0], p[1]});
  nlohmann::json rot = nlohmann::json::array();
  for (int a = 0; a < 3; ++a) rot.push_back({scene.R(a, 0), scene.R(a, 1), scene.R(a, 2)});
  const cv::Vec3d axis = scene.R.t() * cv::Vec3d(0, 0, 1);
  nlohmann::json j = {{"focal_px", scene.f_px},
                      {"principal_point", {scene.principal_point[0], scene.principal_point[1]}},
                      {"rect", {{"width_mm", scene.w}, {"height_mm", scene.h}, {"aspect", scene.w / scene.h}}},
                      {"in_view", in_view},
                      {"camera",
                       {{"x", scene.C[0]},
                        {"y", scene.C[1]},
                        {"z", scene.C[2]},
                        {"distance", cv::norm(scene.C)},
                        {"optical_axis", {axis[0], axis[1], axis[2]}},
                        {"rect_to_camera", rot}}}};
  if (in_view) {
    j["quad"] = q;
    j["conditioning"] = {{"side_angle_deg", scene.side_angle_deg()}, {"angular_size_deg", scene.angular_size_deg()}, {"tilt_deg", scene.tilt_deg()}};
  }
  return j;
}

int run_rect_simulation(const Scene& scene, const Camera& camera, const RenderOptions& render, const RectDriveOptions& drive, const std::string& out,
                        const std::function<void(int, int)>& progress) {
  const auto poses = plan_rect_drive(camera, drive);
  const gen::Marker& marker = scene.layout().markers.front();
  FrameWriter writer(out, cv::Size(camera.width, camera.height), drive.fps);
  std::string truth;
  for (const CameraPose& p : poses) {
    const int n = writer.frames();
    RenderOptions ro = render;
    ro.degrade.seed = render.degrade.seed * 1000003ULL + static_cast<std::uint64_t>(n);
    const ViewGeometry view(camera, p, render.floor);
    nlohmann::json line = {{"image", writer.add(render_view(scene, view, ro))}, {"frame", n}, {"t_s", n / drive.fps}};
    line.update(rect_truth(camera, p, marker).to_json());
    truth += line.dump() + "\n";
    if (progress) progress(n + 1, static_cast<int>(poses.size()));
  }
  writer.finish(truth);
  return writer.frames();
}

}  // namespace guidepath::render
