#include "gen/path_file.h"

#include <cmath>
#include <set>

#include "common/error.h"
#include "common/json_file.h"

namespace guidepath::gen {

namespace {

std::uint64_t json_count(const nlohmann::json& v, const std::string& where) {
  if (!v.is_number_integer() || v.get<std::int64_t>() < 0)
    throw_input_error(where, "expected a non-negative integer, got " + v.dump());
  return v.get<std::uint64_t>();
}

std::pair<double, double> json_point(const nlohmann::json& v, const std::string& where) {
  if (!v.is_array() || v.size() != 2 || !v[0].is_number() || !v[1].is_number())
    throw_input_error(where, "expected [x, y] in mm, got " + v.dump());
  const double x = v[0].get<double>(), y = v[1].get<double>();
  if (!std::isfinite(x) || !std::isfinite(y)) throw_input_error(where, "not finite");
  return {x, y};
}

SegmentSpec parse_segment(const nlohmann::json& s, const std::string& where) {
  SegmentSpec seg;
  seg.where = where;
  if (!s.is_object() || s.empty())
    throw_input_error(where, "expected {\"line\": L}, {\"arc\": {\"radius\": R, \"angle\": A}}, {\"line_to\": [x, y]} or {\"arc_to\": [x, y], \"center\": [cx, cy]}");
  if (s.contains("line")) {
    seg.kind = SegmentSpec::Kind::line;
    if (!s["line"].is_number()) throw_input_error(where + ".line", "expected a length in mm, got " + s["line"].dump());
    seg.length_mm = s["line"].get<double>();
    if (!(seg.length_mm > 0) || !std::isfinite(seg.length_mm))
      throw_input_error(where + ".line", "length must be positive (got " + s["line"].dump() + ")");
  } else if (s.contains("arc")) {
    seg.kind = SegmentSpec::Kind::arc;
    const auto& a = s["arc"];
    seg.radius_mm = json_number(a, "radius", where + ".arc");
    seg.angle_deg = json_number(a, "angle", where + ".arc");
    if (!(seg.radius_mm > 0)) throw_input_error(where + ".arc.radius", "must be positive (got " + a["radius"].dump() + ")");
    if (seg.angle_deg == 0 || std::abs(seg.angle_deg) > 360)
      throw_input_error(where + ".arc.angle", "must be non-zero and within +-360 degrees (got " + a["angle"].dump() + ")");
  } else if (s.contains("line_to")) {
    seg.kind = SegmentSpec::Kind::line_to;
    std::tie(seg.x_mm, seg.y_mm) = json_point(s["line_to"], where + ".line_to");
  } else if (s.contains("arc_to")) {
    seg.kind = SegmentSpec::Kind::arc_to;
    std::tie(seg.x_mm, seg.y_mm) = json_point(s["arc_to"], where + ".arc_to");
    if (!s.contains("center")) throw_input_error(where, "arc_to needs \"center\": [cx, cy]");
    std::tie(seg.cx_mm, seg.cy_mm) = json_point(s["center"], where + ".center");
  } else {
    throw_input_error(where, "unknown segment " + s.dump() + "; use line, arc, line_to or arc_to");
  }
  return seg;
}

}  // namespace

void parse_route_path(const nlohmann::json& path, const std::string& where, RouteSpec& r) {
  const auto& start = json_member(path, "start", where);
  r.x_mm = json_number(start, "x", where + ".start");
  r.y_mm = json_number(start, "y", where + ".start");
  r.heading_deg = json_number_or(start, "heading", 0.0, where + ".start");
  const auto& segs = json_member(path, "segments", where);
  if (!segs.is_array() || segs.empty()) throw_input_error(where + ".segments", "expected a non-empty list of segments");
  r.segments.clear();
  for (std::size_t k = 0; k < segs.size(); ++k)
    r.segments.push_back(parse_segment(segs[k], where + ".segments[" + std::to_string(k) + "]"));
  r.path = {{"start", start}, {"segments", segs}};
}

PathSpec parse_path_spec(const nlohmann::json& j, const std::string& file) {
  expect_format(j, "guidepath-paths/1", file);
  PathSpec spec;
  spec.file = file;
  const auto& routes = json_member(j, "routes", file);
  if (!routes.is_array() || routes.empty()) throw_input_error(file + ": routes", "expected a non-empty list of routes");
  std::set<std::string> ids;
  for (std::size_t i = 0; i < routes.size(); ++i) {
    const std::string where = file + ": routes[" + std::to_string(i) + "]";
    const auto& rj = routes[i];
    RouteSpec r;
    r.where = where;
    r.id = json_string(rj, "id", where);
    if (r.id.empty() || r.id.find_first_of(",\"\n\r") != std::string::npos)
      throw_input_error(where + ".id", "route ids must be non-empty, without commas, quotes or line breaks");
    if (!ids.insert(r.id).second) throw_input_error(where + ".id", "route id '" + r.id + "' is used twice");
    if (rj.contains("first_index")) r.first_index = json_count(rj["first_index"], where + ".first_index");
    if (rj.contains("count")) {
      r.count = json_count(rj["count"], where + ".count");
      if (*r.count == 0) throw_input_error(where + ".count", "must be at least 1");
    }
    if (rj.contains("offset_mm")) r.offset_mm = json_number(rj, "offset_mm", where);
    // The path may be given inline (start + segments) or under "path".
    parse_route_path(rj.contains("path") ? rj["path"] : rj, where, r);
    spec.routes.push_back(std::move(r));
  }
  if (j.contains("crossings")) {
    const auto& cs = j["crossings"];
    if (!cs.is_array()) throw_input_error(file + ": crossings", "expected a list of {\"routes\": [a, b]}");
    for (std::size_t k = 0; k < cs.size(); ++k) {
      const std::string where = file + ": crossings[" + std::to_string(k) + "]";
      const auto& rr = json_member(cs[k], "routes", where);
      if (!rr.is_array() || rr.size() != 2 || !rr[0].is_string() || !rr[1].is_string())
        throw_input_error(where + ".routes", "expected two route ids, got " + rr.dump());
      CrossingSpec c{rr[0].get<std::string>(), rr[1].get<std::string>(), where};
      for (const auto& id : {c.a, c.b})
        if (!ids.count(id)) throw_input_error(where + ".routes", "no route with id '" + id + "'");
      if (c.a == c.b) throw_input_error(where + ".routes", "a crossing needs two different routes");
      spec.crossings.push_back(c);
    }
  }
  if (j.contains("markers")) {
    const auto& ms = j["markers"];
    if (!ms.is_array()) throw_input_error(file + ": markers", "expected a list of dock markers");
    std::set<std::string> mids;
    for (std::size_t k = 0; k < ms.size(); ++k) {
      const std::string where = file + ": markers[" + std::to_string(k) + "]";
      const auto& mj = ms[k];
      MarkerSpec m;
      m.where = where;
      m.id = json_string(mj, "id", where);
      if (m.id.empty() || m.id.find_first_of(",\"\n\r") != std::string::npos)
        throw_input_error(where + ".id", "marker ids must be non-empty, without commas, quotes or line breaks");
      if (!mids.insert(m.id).second) throw_input_error(where + ".id", "marker id '" + m.id + "' is used twice");
      m.width_mm = json_number(mj, "width_mm", where);
      m.height_mm = json_number(mj, "height_mm", where);
      m.frame_mm = json_number_or(mj, "frame_mm", 0.0, where);
      if (!(m.width_mm >= 20 && m.width_mm <= 5000 && m.height_mm >= 20 && m.height_mm <= 5000))
        throw_input_error(where, "width_mm and height_mm must be 20..5000 mm");
      if (!(m.frame_mm >= 0 && 4 * m.frame_mm <= std::min(m.width_mm, m.height_mm)))
        throw_input_error(where + ".frame_mm", "the frame may be at most a quarter of the marker's smaller side (its opening holds a key square as wide as the frame); 0: a filled rectangle");
      if (mj.contains("pose")) {
        const auto& pj = mj["pose"];
        m.x_mm = json_number(pj, "x", where + ".pose");
        m.y_mm = json_number(pj, "y", where + ".pose");
        m.heading_deg = json_number_or(pj, "heading", 0.0, where + ".pose");
      } else {
        m.route = json_string(mj, "route", where);
        if (!ids.count(m.route)) throw_input_error(where + ".route", "no route with id '" + m.route + "'");
        m.at = mj.contains("at") ? json_string(mj, "at", where) : "end";
        if (m.at != "start" && m.at != "end") throw_input_error(where + ".at", "expected \"start\" or \"end\", got '" + m.at + "'");
        m.gap_mm = json_number_or(mj, "gap_mm", 100.0, where);
        if (!(m.gap_mm >= 0)) throw_input_error(where + ".gap_mm", "must be >= 0");
      }
      spec.markers.push_back(std::move(m));
    }
  }
  return spec;
}

PathSpec read_path_file(const std::string& path) { return parse_path_spec(read_json_file(path), path); }

}  // namespace guidepath::gen
