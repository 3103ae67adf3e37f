#include "render/track_pose.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "common/error.h"

namespace guidepath::render {

int route_index(const gen::Layout& layout, const std::string& id, const std::string& where) {
  for (std::size_t r = 0; r < layout.routes.size(); ++r)
    if (layout.routes[r].id == id) return static_cast<int>(r);
  std::string ids;
  for (const auto& r : layout.routes) ids += (ids.empty() ? "" : ", ") + r.id;
  throw_input_error(where, "no route '" + id + "' in the layout (routes: " + ids + ")");
}

CameraPose camera_pose_from_track(const gen::Layout& layout, const FloorShape& floor, const TrackPose& t, const std::string& where) {
  const auto& r = layout.routes[static_cast<std::size_t>(route_index(layout, t.route, where))];
  if (!r.geometry.closed() && (t.s_mm < 0 || t.s_mm > r.geometry.length_mm()))
    throw_input_error(where, "s = " + std::to_string(t.s_mm) + " mm is off route '" + t.route + "' (0.." + std::to_string(r.geometry.length_mm()) + ")");
  const gen::Pose2 p = r.geometry.pose_at(t.s_mm);
  CameraPose c;
  c.x_mm = p.x_mm - t.lateral_mm * std::sin(p.heading_rad);
  c.y_mm = p.y_mm + t.lateral_mm * std::cos(p.heading_rad);
  if (!(t.height_mm > 0)) throw_input_error(where, "height " + std::to_string(t.height_mm) + " mm puts the camera under the floor; give height > 0");
  c.z_mm = floor.height_at(c.x_mm, c.y_mm) + t.height_mm;
  c.heading_deg = gen::deg(p.heading_rad) + t.yaw_deg;
  c.pitch_deg = t.pitch_deg;
  c.roll_deg = t.roll_deg;
  return c;
}

std::map<std::string, std::string> parse_key_values(const std::string& text, const std::string& where,
                                                    const std::vector<std::string>& allowed) {
  std::map<std::string, std::string> kv;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (item.empty()) continue;
    const auto eq = item.find('=');
    if (eq == std::string::npos) throw_input_error(where, "'" + item + "' is not key=value");
    const std::string key = item.substr(0, eq);
    if (std::find(allowed.begin(), allowed.end(), key) == allowed.end()) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      throw_input_error(where, "unknown key '" + key + "' (use " + list + ")");
    }
    kv[key] = item.substr(eq + 1);
  }
  return kv;
}

double kv_number(const std::map<std::string, std::string>& kv, const std::string& key, double fallback, const std::string& where) {
  const auto it = kv.find(key);
  if (it == kv.end()) return fallback;
  try {
    std::size_t used = 0;
    const double v = std::stod(it->second, &used);
    if (used != it->second.size() || !std::isfinite(v)) throw std::invalid_argument("x");
    return v;
  } catch (const std::exception&) {
    throw_input_error(where, key + "='" + it->second + "' is not a number");
  }
}

CameraPose parse_pose(const std::string& text, const gen::Layout& layout, const Camera& camera, const FloorShape& floor,
                      const std::string& where) {
  const auto kv = parse_key_values(text, where, {"route", "s", "lateral", "height", "yaw", "pitch", "roll", "x", "y", "z", "heading"});
  const CameraMount mount = camera.mount.value_or(CameraMount{0, 90, 0});
  if (kv.count("route") || kv.count("s")) {
    TrackPose t;
    t.route = kv.count("route") ? kv.at("route") : layout.routes.front().id;
    t.s_mm = kv_number(kv, "s", 0, where);
    t.lateral_mm = kv_number(kv, "lateral", 0, where);
    t.height_mm = kv_number(kv, "height", mount.height_mm, where);
    if (!kv.count("height") && !camera.mount) throw_input_error(where, "give height=... (the camera file has no mount)");
    t.yaw_deg = kv_number(kv, "yaw", 0, where);
    t.pitch_deg = kv_number(kv, "pitch", mount.pitch_deg, where);
    t.roll_deg = kv_number(kv, "roll", mount.roll_deg, where);
    if (!(t.pitch_deg > -90 && t.pitch_deg <= 90)) throw_input_error(where, "pitch must be in (-90, 90] degrees below the horizontal");
    return camera_pose_from_track(layout, floor, t, where);
  }
  CameraPose c;
  c.x_mm = kv_number(kv, "x", 0, where);
  c.y_mm = kv_number(kv, "y", 0, where);
  if (!kv.count("z")) throw_input_error(where, "give z=... (camera height in plant coordinates) or a track pose route=..,s=..");
  c.z_mm = kv_number(kv, "z", 0, where);
  c.heading_deg = kv_number(kv, "heading", 0, where);
  c.pitch_deg = kv_number(kv, "pitch", mount.pitch_deg, where);
  c.roll_deg = kv_number(kv, "roll", mount.roll_deg, where);
  if (c.z_mm <= floor.height_at(c.x_mm, c.y_mm))
    throw_input_error(where, "z = " + std::to_string(c.z_mm) + " mm is under the floor (floor there at " +
                                 std::to_string(floor.height_at(c.x_mm, c.y_mm)) + " mm); raise the camera");
  if (!(c.pitch_deg > -90 && c.pitch_deg <= 90)) throw_input_error(where, "pitch must be in (-90, 90] degrees below the horizontal");
  return c;
}

namespace {

gen::Pose2 track_point(const gen::Layout& layout, const std::map<std::string, std::string>& kv, const std::string& where) {
  const auto& r = layout.routes[static_cast<std::size_t>(route_index(layout, kv.at("route"), where))];
  const double s = kv_number(kv, "s", 0, where), lat = kv_number(kv, "lateral", 0, where);
  gen::Pose2 p = r.geometry.pose_at(s);
  p.x_mm -= lat * std::sin(p.heading_rad);
  p.y_mm += lat * std::cos(p.heading_rad);
  return p;
}

}  // namespace

Ramp parse_ramp(const std::string& text, const gen::Layout& layout, const std::string& where) {
  const auto kv = parse_key_values(text, where, {"route", "s", "lateral", "x", "y", "heading", "grade"});
  Ramp r;
  if (!kv.count("grade")) throw_input_error(where, "give grade=PERCENT");
  r.grade = kv_number(kv, "grade", 0, where) / 100.0;
  if (std::abs(r.grade) > 0.5) throw_input_error(where, "grade beyond +-50 % is not a floor");
  if (kv.count("route")) {
    const gen::Pose2 p = track_point(layout, kv, where);
    r.x_mm = p.x_mm;
    r.y_mm = p.y_mm;
    r.direction_deg = gen::deg(p.heading_rad);
  } else {
    r.x_mm = kv_number(kv, "x", 0, where);
    r.y_mm = kv_number(kv, "y", 0, where);
    r.direction_deg = kv_number(kv, "heading", 0, where);
  }
  return r;
}

Bump parse_bump(const std::string& text, const gen::Layout& layout, const std::string& where) {
  const auto kv = parse_key_values(text, where, {"route", "s", "lateral", "x", "y", "height", "radius"});
  Bump b;
  if (kv.count("route")) {
    const gen::Pose2 p = track_point(layout, kv, where);
    b.x_mm = p.x_mm;
    b.y_mm = p.y_mm;
  } else {
    b.x_mm = kv_number(kv, "x", 0, where);
    b.y_mm = kv_number(kv, "y", 0, where);
  }
  b.height_mm = kv_number(kv, "height", 10, where);
  b.radius_mm = kv_number(kv, "radius", 150, where);
  if (!(b.radius_mm > 0)) throw_input_error(where, "radius must be positive");
  if (std::abs(b.height_mm) > b.radius_mm) throw_input_error(where, "a bump higher than its radius is not a floor");
  return b;
}

}  // namespace guidepath::render
