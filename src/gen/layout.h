#pragma once
// A plant layout: one m-sequence, a tape geometry, and routes that each own a
// disjoint index range of it (SPEC §2-3). build_layout() is gen's entry point.
#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "common/gf2.h"
#include "gen/path_file.h"
#include "gen/route_geometry.h"

namespace guidepath {
class MSequence;
}

namespace guidepath::gen {

struct TapeSpec {
  std::string template_name = "eh5";
  double module_mm = 3.0;
  int glyph_modules = 5;
  int pitch_modules = 8;
  int band_modules = 9;
  std::string polarity = "dark-on-light";  // or "light-on-dark"
  double pitch_mm() const { return pitch_modules * module_mm; }
  double glyph_mm() const { return glyph_modules * module_mm; }
  double band_mm() const { return band_modules * module_mm; }
};

struct RouteLayout {
  std::string id;
  std::uint64_t first_index = 0;
  std::uint64_t count = 0;
  double offset_mm = 0;             // s of the first glyph
  RouteGeometry geometry;
  nlohmann::json path;              // as given in the path file
  std::vector<std::uint64_t> omitted;  // sorted sequence indices left out
  double s_of(std::uint64_t index, double pitch_mm) const {
    return offset_mm + static_cast<double>(index - first_index) * pitch_mm;
  }
  bool holds(std::uint64_t index) const { return index >= first_index && index < first_index + count; }
  bool is_omitted(std::uint64_t index) const;
};

// A dock marker as placed (MarkerSpec resolved to a pose).
struct Marker {
  std::string id;
  double x_mm = 0, y_mm = 0, heading_deg = 0;  // centre; the X axis (width) heading
  double width_mm = 0, height_mm = 0, frame_mm = 0;
  std::string route, at;                        // where it was placed, if at a route end
  // Corner i of the outer edge (V0..V3 of CLC.md §0) in plant mm; inset
  // moves it inwards by that many mm (the frame's inner edge: frame_mm).
  Pose2 corner(int i, double inset_mm = 0) const;
};
// Plant corners of a framed marker's key square (the opening's V0 corner,
// frame_mm a side), in V0..V3 order; empty for a filled marker.
std::vector<std::pair<double, double>> marker_key_square(const Marker& m);

struct Layout {
  int order = 0;
  gf2::Poly polynomial = 0;
  std::uint64_t period = 0;
  TapeSpec tape;
  std::vector<RouteLayout> routes;
  std::uint64_t milestone_period = 64;
  std::string source;  // path file it was made from
  std::string page = "a4";
  std::vector<Marker> markers;  // dock markers (optional)  // the tape.pdf page it was cut for (strip numbers depend on it)
  // The sequence (built on demand, shared).
  const MSequence& sequence() const;

 private:
  mutable std::shared_ptr<const MSequence> seq_;
};

struct Glyph {
  std::uint64_t index = 0;
  int bit = 0;
  int route = 0;  // position in Layout::routes
  double s_mm = 0;
  Pose2 pose;
  bool printed = true;
};

struct GenOptions {
  int order = 0;                        // 0 = auto
  std::optional<gf2::Poly> polynomial;  // default: SPEC §1 for the order
  double module_mm = 3.0;
  std::string polarity = "dark-on-light";
  std::uint64_t milestone_every = 64;
  double spare_fraction = 0.25;         // --order auto keeps this much of the period free
  double max_kink_deg = 0.05;
  void check() const;                   // throws InputError naming the option
};

// Builds and checks the layout: geometry, index allocation, clearances and
// crossings. Throws InputError with the route, the segment and the reason.
Layout build_layout(const PathSpec& paths, const GenOptions& options);

// Every glyph of every route, in route order then index order.
std::vector<Glyph> layout_glyphs(const Layout& layout);

nlohmann::json layout_to_json(const Layout& layout);
// Reads a layout.json (format guidepath-layout/1); the path geometry is
// rebuilt from the recorded segments.
Layout layout_from_json(const nlohmann::json& j, const std::string& file);
Layout read_layout(const std::string& path);

// Smallest radius the rigid glyphs of this tape can follow (clearance.cc).
double minimum_radius_mm(const TapeSpec& tape);

}  // namespace guidepath::gen
