#pragma once
// The path file (SPEC §3, "guidepath-paths/1"): routes as a start pose and
// turtle or absolute segments, plus the crossings the plant allows.
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

namespace guidepath::gen {

struct SegmentSpec {
  enum class Kind { line, arc, line_to, arc_to };
  Kind kind = Kind::line;
  double length_mm = 0;              // line
  double radius_mm = 0, angle_deg = 0;  // arc (negative angle = clockwise)
  double x_mm = 0, y_mm = 0;         // line_to, arc_to end point
  double cx_mm = 0, cy_mm = 0;       // arc_to centre
  std::string where;                 // "plant.json: routes[0].segments[2]"
};

struct RouteSpec {
  std::string id;
  double x_mm = 0, y_mm = 0, heading_deg = 0;
  std::optional<std::uint64_t> first_index;
  std::optional<std::uint64_t> count;
  std::optional<double> offset_mm;
  std::vector<SegmentSpec> segments;
  nlohmann::json path;  // {"start": ..., "segments": [...]} as given, for layout.json
  std::string where;    // "plant.json: routes[0]"
};

struct CrossingSpec {
  std::string a, b;
  std::string where;
};

// A rectangular dock marker (a bold frame, or a filled rectangle with
// frame_mm 0) at one end of a route or at a pose: its frame X axis runs
// V0 -> V1 (width), Y V1 -> V2 (height), Z up.
struct MarkerSpec {
  std::string id;
  double width_mm = 0, height_mm = 0, frame_mm = 0;
  std::string route;            // placed at this route's "start" or "end" ...
  std::string at;               // ... "start" | "end", centred on the route's extension
  double gap_mm = 100;          // from the route end to the marker's near edge
  std::optional<double> x_mm, y_mm, heading_deg;  // ... or at this pose (centre, X axis heading)
  std::string where;            // for messages
};

struct PathSpec {
  std::string file;
  std::vector<RouteSpec> routes;
  std::vector<CrossingSpec> crossings;
  std::vector<MarkerSpec> markers;
};

// Parses a path file's JSON; every error names file and key path.
PathSpec parse_path_spec(const nlohmann::json& j, const std::string& file);
PathSpec read_path_file(const std::string& path);
// Parses one route's {"start", "segments"} object (also used by layout.json).
void parse_route_path(const nlohmann::json& path, const std::string& where, RouteSpec& route);

}  // namespace guidepath::gen
