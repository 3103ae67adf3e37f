#include "gen/layout.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numbers>
#include <optional>
#include <sstream>

#include "common/error.h"
#include "common/format.h"
#include "common/json_file.h"
#include "common/msequence.h"
#include "common/primitive.h"
#include "gen/clearance.h"
#include "gen/path_build.h"

namespace guidepath::gen {

namespace {

std::string fill_string(int n) { return std::string(static_cast<std::size_t>(n - 1), '0') + "1"; }

// The SPEC's fill (§1: a(0) ... a(n-2) = 0, a(n-1) = 1) as a layout may
// write it: spelt out, as gen writes it, or abbreviated the way SPEC §3's
// example writes it, "0...01" (or with the ellipsis character, "0…01"):
// zeros, the ellipsis, zeros, a final 1.
bool is_spec_fill(const nlohmann::json& fill, int n) {
  if (!fill.is_string()) return false;
  const std::string f = fill.get<std::string>();
  if (f == fill_string(n)) return true;
  for (const std::string dots : {"...", "\u2026"}) {
    const std::size_t at = f.find(dots);
    if (at == std::string::npos || f.size() < at + dots.size() + 1) continue;
    const std::string head = f.substr(0, at), tail = f.substr(at + dots.size());
    const bool zeros = head.find_first_not_of('0') == std::string::npos &&
                       tail.substr(0, tail.size() - 1).find_first_not_of('0') == std::string::npos;
    if (zeros && tail.back() == '1' && static_cast<int>(head.size() + tail.size()) <= n) return true;
  }
  return false;
}

// A JSON list of whole numbers in [lo, hi].
bool is_int_list(const nlohmann::json& j, long long lo, long long hi) {
  if (!j.is_array()) return false;
  for (const auto& e : j)
    if (!e.is_number_integer() || e.get<long long>() < lo || e.get<long long>() > hi) return false;
  return true;
}

}  // namespace

bool RouteLayout::is_omitted(std::uint64_t index) const {
  return std::binary_search(omitted.begin(), omitted.end(), index);
}

const MSequence& Layout::sequence() const {
  if (!seq_ || seq_->polynomial() != polynomial) seq_ = std::make_shared<const MSequence>(polynomial, "layout polynomial");
  return *seq_;
}

void GenOptions::check() const {
  if (order != 0 && (order < 3 || order > 32))
    throw_input_error("--order", "order " + std::to_string(order) + " is out of range for tapes; use 3..32 or auto");
  if (!(module_mm >= 0.2 && module_mm <= 50))
    throw_input_error("--module-mm", "module " + fmt(module_mm, 3) + " mm is outside 0.2..50 mm");
  if (polarity != "dark-on-light" && polarity != "light-on-dark")
    throw_input_error("--polarity", "'" + polarity + "' is not dark-on-light or light-on-dark");
  if (milestone_every < 1 || milestone_every > 65536)
    throw_input_error("--milestone-every", "milestone period must be 1..65536 (got " + std::to_string(milestone_every) + ")");
  if (!(spare_fraction >= 0 && spare_fraction < 0.95)) throw_input_error("spare_fraction", "must be in [0, 0.95)");
  if (polynomial) {
    const int d = gf2::degree(*polynomial);
    if (d < 3 || d > 32) throw_input_error("--poly", gf2::to_hex(*polynomial) + " has degree " + std::to_string(d) + "; tapes use orders 3..32");
    if (order != 0 && d != order)
      throw_input_error("--poly", gf2::to_hex(*polynomial) + " has degree " + std::to_string(d) + " but --order is " + std::to_string(order));
    if (!is_primitive(*polynomial))
      throw_input_error("--poly", check_primitive(*polynomial).reason);
  }
}

namespace {
// Dock markers at a route end sit on the route's extension beyond it, the
// width across the track (X axis = route heading + 90 degrees); a marker
// may not lie on any tape.
void place_markers(Layout& layout, const PathSpec& paths) {
  for (const MarkerSpec& ms : paths.markers) {
    Marker m;
    m.id = ms.id;
    m.width_mm = ms.width_mm;
    m.height_mm = ms.height_mm;
    m.frame_mm = ms.frame_mm;
    if (ms.x_mm) {
      m.x_mm = *ms.x_mm;
      m.y_mm = *ms.y_mm;
      m.heading_deg = ms.heading_deg.value_or(0);
    } else {
      const auto it = std::find_if(layout.routes.begin(), layout.routes.end(), [&](const RouteLayout& r) { return r.id == ms.route; });
      const RouteGeometry& g = it->geometry;
      if (g.closed()) throw_input_error(ms.where + ".route", "route '" + ms.route + "' is closed: it has no end; give the marker a pose");
      const bool end = ms.at == "end";
      const Pose2 p = g.pose_at(end ? g.length_mm() : 0);
      const double d = (end ? 1 : -1) * (ms.gap_mm + ms.height_mm / 2);
      m.x_mm = p.x_mm + d * std::cos(p.heading_rad);
      m.y_mm = p.y_mm + d * std::sin(p.heading_rad);
      m.heading_deg = p.heading_rad * 180 / std::numbers::pi + 90;
      m.route = ms.route;
      m.at = ms.at;
    }
    const double clear = layout.tape.band_mm() / 2;
    for (int a = 0; a <= 8; ++a)
      for (int b = 0; b <= 8; ++b) {
        const double u = (a / 8.0 - 0.5) * m.width_mm, v = (b / 8.0 - 0.5) * m.height_mm;
        const double h = m.heading_deg * std::numbers::pi / 180;
        const double x = m.x_mm + u * std::cos(h) - v * std::sin(h), y = m.y_mm + u * std::sin(h) + v * std::cos(h);
        for (const RouteLayout& r : layout.routes)
          if (r.geometry.project(x, y).distance_mm < clear)
            throw_input_error(ms.where, "marker '" + ms.id + "' lies on the tape of route '" + r.id + "' (at x = " + fmt(x, 1) + ", y = " + fmt(y, 1) +
                                            " mm); move it or increase gap_mm");
      }
    layout.markers.push_back(m);
  }
}
}  // namespace

Layout build_layout(const PathSpec& paths, const GenOptions& o) {
  o.check();
  Layout layout;
  layout.source = paths.file;
  layout.tape.module_mm = o.module_mm;
  layout.tape.polarity = o.polarity;
  layout.milestone_period = o.milestone_every;
  const double pitch = layout.tape.pitch_mm();

  BuildOptions bo;
  bo.max_kink_deg = o.max_kink_deg;
  bo.min_radius_mm = minimum_radius_mm(layout.tape);
  for (const RouteSpec& rs : paths.routes) {
    RouteLayout r;
    r.id = rs.id;
    r.path = rs.path;
    r.geometry = build_route_geometry(rs, bo);
    const double length = r.geometry.length_mm();
    r.offset_mm = rs.offset_mm.value_or(pitch / 2);
    if (r.offset_mm < pitch / 2 - 1e-9 || r.offset_mm > length - pitch / 2 + 1e-9)
      throw_input_error(rs.where + ".offset_mm", "offset " + fmt(r.offset_mm, 3) + " mm puts the first glyph cell outside the route (allowed " +
                                                     fmt(pitch / 2, 3) + ".." + fmt(length - pitch / 2, 3) + " mm)");
    const double room = length - r.offset_mm + pitch / 2;  // cells of one pitch fit in [offset - p/2, length]
    const auto fits = static_cast<std::uint64_t>(std::floor(room / pitch + 1e-9));
    if (rs.count) {
      if (*rs.count > fits)
        throw_input_error(rs.where + ".count", std::to_string(*rs.count) + " glyphs need " + fmt(static_cast<double>(*rs.count) * pitch) +
                                                   " mm at " + fmt(pitch) + " mm pitch but the route is " + fmt(length) +
                                                   " mm long (room for " + std::to_string(fits) + ")");
      r.count = *rs.count;
    } else {
      r.count = fits;
    }
    if (r.count == 0)
      throw_input_error(rs.where, "route is " + fmt(length) + " mm long, shorter than one glyph pitch (" + fmt(pitch) + " mm)");
    layout.routes.push_back(std::move(r));
  }

  // Index ranges: routes that ask for one keep it; the others follow one
  // another in file order, each in the first free range after the previous
  // one. Disjoint ranges make a window name its route.
  std::vector<std::pair<std::uint64_t, std::uint64_t>> taken;  // [first, end)
  for (std::size_t i = 0; i < paths.routes.size(); ++i) {
    if (!paths.routes[i].first_index) continue;
    RouteLayout& r = layout.routes[i];
    r.first_index = *paths.routes[i].first_index;
    for (std::size_t j = 0; j < i; ++j) {
      if (!paths.routes[j].first_index) continue;
      const RouteLayout& q = layout.routes[j];
      if (r.first_index < q.first_index + q.count && q.first_index < r.first_index + r.count)
        throw_input_error(paths.routes[i].where + ".first_index", "indices " + std::to_string(r.first_index) + ".." +
                                                                      std::to_string(r.first_index + r.count - 1) + " overlap route '" + q.id +
                                                                      "' (" + std::to_string(q.first_index) + ".." +
                                                                      std::to_string(q.first_index + q.count - 1) + ")");
    }
    taken.emplace_back(r.first_index, r.first_index + r.count);
  }
  std::sort(taken.begin(), taken.end());
  std::uint64_t cursor = 0;
  for (std::size_t i = 0; i < paths.routes.size(); ++i) {
    if (paths.routes[i].first_index) continue;
    RouteLayout& r = layout.routes[i];
    bool moved = true;
    while (moved) {
      moved = false;
      for (const auto& [a, b] : taken)
        if (cursor < b && a < cursor + r.count) {
          cursor = b;
          moved = true;
        }
    }
    r.first_index = cursor;
    taken.emplace_back(cursor, cursor + r.count);
    std::sort(taken.begin(), taken.end());
    cursor += r.count;
  }
  std::uint64_t max_end = 0, total = 0;
  for (const auto& r : layout.routes) {
    max_end = std::max(max_end, r.first_index + r.count);
    total += r.count;
  }

  // Order: fixed, or the smallest tape order whose period holds every range
  // with the spare fraction left free.
  int order = o.order;
  if (o.polynomial) order = gf2::degree(*o.polynomial);
  if (order == 0) {
    for (int n = 3; n <= 32 && order == 0; ++n) {
      const double period = std::ldexp(1.0, n) - 1;
      if (static_cast<double>(max_end) <= period * (1 - o.spare_fraction)) order = n;
    }
    if (order == 0)
      throw_input_error(paths.file, "the plant needs " + std::to_string(max_end) +
                                        " indices, more than order 32 holds with room to spare; split it into several layouts");
  }
  layout.order = order;
  layout.period = (std::uint64_t{1} << order) - 1;
  if (max_end > layout.period) {
    for (std::size_t i = 0; i < layout.routes.size(); ++i) {
      const auto& r = layout.routes[i];
      if (r.first_index + r.count > layout.period)
        throw_input_error(paths.routes[i].where, "route '" + r.id + "' needs indices up to " + std::to_string(r.first_index + r.count - 1) +
                                                     " but an order-" + std::to_string(order) + " sequence has only " +
                                                     std::to_string(layout.period) + " (more glyphs than the sequence has left); use --order auto or a larger order");
    }
  }
  layout.polynomial = o.polynomial.value_or(default_polynomial(order));
  apply_clearances(layout, paths.crossings, paths.file);
  place_markers(layout, paths);
  return layout;
}

std::vector<Glyph> layout_glyphs(const Layout& layout) {
  std::vector<Glyph> out;
  const MSequence& seq = layout.sequence();
  const double pitch = layout.tape.pitch_mm();
  std::size_t total = 0;
  for (const auto& r : layout.routes) total += r.count;
  out.reserve(total);
  for (std::size_t ri = 0; ri < layout.routes.size(); ++ri) {
    const RouteLayout& r = layout.routes[ri];
    const auto words = seq.generate_packed(r.first_index, r.count);
    std::size_t om = 0;
    for (std::uint64_t k = 0; k < r.count; ++k) {
      Glyph g;
      g.index = r.first_index + k;
      g.bit = MSequence::packed_bit(words, k);
      g.route = static_cast<int>(ri);
      g.s_mm = r.s_of(g.index, pitch);
      g.pose = r.geometry.pose_at(g.s_mm);
      while (om < r.omitted.size() && r.omitted[om] < g.index) ++om;
      g.printed = !(om < r.omitted.size() && r.omitted[om] == g.index);
      out.push_back(g);
    }
  }
  return out;
}

namespace {
nlohmann::json markers_to_json(const std::vector<Marker>& ms) {
  nlohmann::json a = nlohmann::json::array();
  for (const Marker& m : ms) {
    nlohmann::json j = {{"id", m.id}, {"x_mm", m.x_mm}, {"y_mm", m.y_mm}, {"heading_deg", m.heading_deg},
                        {"width_mm", m.width_mm}, {"height_mm", m.height_mm}, {"frame_mm", m.frame_mm}};
    if (!m.route.empty()) {
      j["route"] = m.route;
      j["at"] = m.at;
    }
    a.push_back(j);
  }
  return a;
}
}  // namespace

Pose2 Marker::corner(int i, double inset_mm) const {
  const double sx = (i == 1 || i == 2) ? 1 : -1, sy = (i >= 2) ? 1 : -1;
  const double u = sx * (width_mm / 2 - inset_mm), v = sy * (height_mm / 2 - inset_mm);
  const double h = heading_deg * std::numbers::pi / 180, c = std::cos(h), sn = std::sin(h);
  return {x_mm + u * c - v * sn, y_mm + u * sn + v * c, h};
}

std::vector<std::pair<double, double>> marker_key_square(const Marker& m) {
  if (!(m.frame_mm > 0)) return {};
  const double f = m.frame_mm, u0 = -m.width_mm / 2 + f, v0 = -m.height_mm / 2 + f;
  const double h = m.heading_deg * std::numbers::pi / 180, c = std::cos(h), sn = std::sin(h);
  std::vector<std::pair<double, double>> q;
  for (const auto& [u, v] : {std::pair{u0, v0}, std::pair{u0 + f, v0}, std::pair{u0 + f, v0 + f}, std::pair{u0, v0 + f}})
    q.emplace_back(m.x_mm + u * c - v * sn, m.y_mm + u * sn + v * c);
  return q;
}

nlohmann::json layout_to_json(const Layout& layout) {
  nlohmann::json routes = nlohmann::json::array();
  for (const auto& r : layout.routes) {
    routes.push_back({{"id", r.id},
                      {"first_index", r.first_index},
                      {"count", r.count},
                      {"offset_mm", r.offset_mm},
                      {"length_mm", r.geometry.length_mm()},
                      {"closed", r.geometry.closed()},
                      {"path", r.path},
                      {"omitted", r.omitted}});
  }
  const TapeSpec& t = layout.tape;
  return {{"format", "guidepath-layout/1"},
          {"generator", "guidepath 0.1.0"},
          {"source", layout.source},
          {"sequence",
           {{"order", layout.order},
            {"polynomial", gf2::to_hex(layout.polynomial)},
            {"taps", gf2::taps(layout.polynomial)},
            {"fill", fill_string(layout.order)},
            {"period", layout.period},
            {"window_bit_order", "a(i) first"}}},
          {"tape",
           {{"template", t.template_name},
            {"module_mm", t.module_mm},
            {"glyph_modules", t.glyph_modules},
            {"pitch_modules", t.pitch_modules},
            {"band_modules", t.band_modules},
            {"pitch_mm", t.pitch_mm()},
            {"glyph_mm", t.glyph_mm()},
            {"band_mm", t.band_mm()},
            {"polarity", t.polarity}}},
          {"routes", routes},
          {"milestone_period", layout.milestone_period},
          {"page", layout.page},
          {"markers", markers_to_json(layout.markers)}};
}

Layout layout_from_json(const nlohmann::json& j, const std::string& file) {
  expect_format(j, "guidepath-layout/1", file);
  Layout layout;
  layout.source = json_string_or(j, "source", "", file);
  const auto& s = json_member(j, "sequence", file);
  const std::string ws = file + ": sequence";
  layout.order = static_cast<int>(json_number(s, "order", ws));
  // SPEC §1 writes a polynomial both as a hex mask and as a tap list; either one will do.
  std::optional<gf2::Poly> taps;
  if (s.contains("taps")) {
    if (!is_int_list(s["taps"], 0, 63) || s["taps"].empty())
      throw_input_error(ws + ".taps", "expected a list of the polynomial's exponents, whole numbers 0..63 (SPEC §1: [12, 6, 4, 1, 0])");
    taps = gf2::from_taps(s["taps"].get<std::vector<int>>());
  }
  layout.polynomial = !s.contains("polynomial") && taps ? *taps : gf2::parse_poly(json_string(s, "polynomial", ws), ws + ".polynomial");
  if (gf2::degree(layout.polynomial) != layout.order)
    throw_input_error(ws, "polynomial " + gf2::to_hex(layout.polynomial) + " does not have degree " + std::to_string(layout.order));
  if (taps && *taps != layout.polynomial)
    throw_input_error(ws + ".taps", "taps disagree with the polynomial " + gf2::to_hex(layout.polynomial));
  if (s.contains("fill") && !is_spec_fill(s["fill"], layout.order))
    throw_input_error(ws + ".fill", "only the SPEC fill 0...01 (" + fill_string(layout.order) + ") is supported");
  if (!is_primitive(layout.polynomial)) throw_input_error(ws + ".polynomial", check_primitive(layout.polynomial).reason);
  layout.period = (std::uint64_t{1} << layout.order) - 1;

  const auto& t = json_member(j, "tape", file);
  const std::string wt = file + ": tape";
  layout.tape.template_name = json_string_or(t, "template", "eh5", wt);
  if (layout.tape.template_name != "eh5")
    throw_input_error(wt + ".template", "template '" + layout.tape.template_name + "' is not known to this version (eh5 is)");
  layout.tape.module_mm = json_number(t, "module_mm", wt);
  if (!(layout.tape.module_mm > 0)) throw_input_error(wt + ".module_mm", "must be positive");
  layout.tape.glyph_modules = static_cast<int>(json_number_or(t, "glyph_modules", 5, wt));
  layout.tape.pitch_modules = static_cast<int>(json_number_or(t, "pitch_modules", 8, wt));
  layout.tape.band_modules = static_cast<int>(json_number_or(t, "band_modules", 9, wt));
  if (t.contains("pitch_mm") && std::abs(json_number(t, "pitch_mm", wt) - layout.tape.pitch_mm()) > 1e-6)
    throw_input_error(wt + ".pitch_mm", "disagrees with module_mm x pitch_modules");
  layout.tape.polarity = json_string_or(t, "polarity", "dark-on-light", wt);
  if (layout.tape.polarity != "dark-on-light" && layout.tape.polarity != "light-on-dark")
    throw_input_error(wt + ".polarity", "'" + layout.tape.polarity + "' is neither dark-on-light nor light-on-dark (SPEC §2)");
  layout.milestone_period = static_cast<std::uint64_t>(json_number_or(j, "milestone_period", 64, file));
  if (j.contains("page") && j["page"].is_string()) layout.page = j["page"].get<std::string>();

  BuildOptions bo;
  bo.min_radius_mm = 0;  // the layout was checked when made; read what is laid
  const auto& routes = json_member(j, "routes", file);
  if (!routes.is_array() || routes.empty()) throw_input_error(file + ": routes", "expected a non-empty list");
  for (std::size_t i = 0; i < routes.size(); ++i) {
    const std::string wr = file + ": routes[" + std::to_string(i) + "]";
    const auto& rj = routes[i];
    RouteSpec spec;
    spec.where = wr;
    spec.id = json_string(rj, "id", wr);
    parse_route_path(json_member(rj, "path", wr), wr + ".path", spec);
    RouteLayout r;
    r.id = spec.id;
    r.path = spec.path;
    r.geometry = build_route_geometry(spec, bo);
    r.first_index = static_cast<std::uint64_t>(json_number(rj, "first_index", wr));
    r.count = static_cast<std::uint64_t>(json_number(rj, "count", wr));
    r.offset_mm = json_number_or(rj, "offset_mm", layout.tape.pitch_mm() / 2, wr);
    if (r.first_index + r.count > layout.period)
      throw_input_error(wr, "index range ends beyond the period " + std::to_string(layout.period));
    if (rj.contains("omitted")) {
      if (!is_int_list(rj["omitted"], 0, std::numeric_limits<long long>::max()))
        throw_input_error(wr + ".omitted", "expected a list of glyph indices (whole numbers 0 or more)");
      r.omitted = rj["omitted"].get<std::vector<std::uint64_t>>();
      std::sort(r.omitted.begin(), r.omitted.end());
    }
    // The recorded length is redundant: a file that rounds it (to a tenth
    // of a module of the smallest tapes) is read; a wrong one is refused.
    if (rj.contains("length_mm") && std::abs(json_number(rj, "length_mm", wr) - r.geometry.length_mm()) > 0.05)
      throw_input_error(wr + ".length_mm", "recorded length disagrees with the path (" + fmt(r.geometry.length_mm(), 3) + " mm)");
    layout.routes.push_back(std::move(r));
  }
  if (j.contains("markers")) {
    const auto& ms = j["markers"];
    if (!ms.is_array()) throw_input_error(file + ": markers", "expected a list");
    for (std::size_t i = 0; i < ms.size(); ++i) {
      const std::string wm = file + ": markers[" + std::to_string(i) + "]";
      Marker m;
      m.id = json_string(ms[i], "id", wm);
      m.x_mm = json_number(ms[i], "x_mm", wm);
      m.y_mm = json_number(ms[i], "y_mm", wm);
      m.heading_deg = json_number_or(ms[i], "heading_deg", 0.0, wm);
      m.width_mm = json_number(ms[i], "width_mm", wm);
      m.height_mm = json_number(ms[i], "height_mm", wm);
      m.frame_mm = json_number_or(ms[i], "frame_mm", 0.0, wm);
      if (!(m.width_mm > 0 && m.height_mm > 0 && m.frame_mm >= 0 && 2 * m.frame_mm < std::min(m.width_mm, m.height_mm)))
        throw_input_error(wm, "width_mm, height_mm must be positive and the frame narrower than half of each");
      m.route = json_string_or(ms[i], "route", "", wm);
      m.at = json_string_or(ms[i], "at", "", wm);
      layout.markers.push_back(m);
    }
  }
  return layout;
}

Layout read_layout(const std::string& path) { return layout_from_json(read_json_file(path), path); }

}  // namespace guidepath::gen
