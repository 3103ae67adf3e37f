#include "render/installation.h"

#include <cmath>
#include <map>
#include <numbers>
#include <optional>

#include "common/error.h"
#include "common/json_file.h"
#include "render/track_pose.h"

namespace guidepath::render {

gen::StripPlan layout_strips(const gen::Layout& layout, const std::string& page) {
  const std::string p = page.empty() ? layout.page : page;
  return gen::plan_strips(layout, gen::parse_page(p, "page"));
}

Installation read_installation(const std::string& file, const gen::Layout& layout) {
  const nlohmann::json j = read_json_file(file);
  expect_format(j, "guidepath-install/1", file);
  Installation in;
  in.page = j.value("page", layout.page);
  const int strips = static_cast<int>(layout_strips(layout, in.page).strips.size());
  if (!j.contains("defects") || !j["defects"].is_array()) throw_input_error(file, "needs a \"defects\" array");
  for (std::size_t k = 0; k < j["defects"].size(); ++k) {
    const auto& d = j["defects"][k];
    const std::string where = file + ": defects[" + std::to_string(k) + "]";
    if (!d.is_object() || !d.contains("type") || !d["type"].is_string()) throw_input_error(where, "needs a \"type\"");
    InstallDefect x;
    x.type = d["type"];
    auto strip_no = [&](const char* key) {
      if (!d.contains(key) || !d[key].is_number_integer()) throw_input_error(where, std::string("needs \"") + key + "\" (a strip number)");
      const int s = d[key].get<int>();
      if (s < 1 || s > strips)
        throw_input_error(where + "." + key, "strip " + std::to_string(s) + " does not exist (the layout has " + std::to_string(strips) + " strips on " + in.page + ")");
      return s;
    };
    if (x.type == "reversed" || x.type == "missing") {
      x.strip = strip_no("strip");
    } else if (x.type == "swapped") {
      x.strip = strip_no("strip");
      x.other = strip_no("with");
      if (x.other == x.strip) throw_input_error(where, "a strip cannot be swapped with itself");
    } else if (x.type == "foreign") {
      x.strip = strip_no("strip");
      x.other = strip_no("from_strip");
      if (x.other == x.strip) throw_input_error(where, "from_strip must be another strip");
    } else if (x.type == "shifted") {
      x.strip = strip_no("strip");
      if (!d.contains("shift_mm") || !d["shift_mm"].is_number()) throw_input_error(where, "needs \"shift_mm\"");
      x.shift_mm = d["shift_mm"];
      if (!(std::abs(x.shift_mm) > 0 && std::abs(x.shift_mm) < 100)) throw_input_error(where + ".shift_mm", "must be non-zero and under 100 mm");
    } else if (x.type == "damaged" || x.type == "unreadable") {
      if (!d.contains("route") || !d["route"].is_string()) throw_input_error(where, "needs \"route\"");
      x.route = d["route"];
      const auto& r = layout.routes[static_cast<std::size_t>(route_index(layout, x.route, where + ".route"))];
      if (!d.contains("index_from") || !d["index_from"].is_number_unsigned()) throw_input_error(where, "needs \"index_from\"");
      x.index_from = d["index_from"];
      x.index_to = d.value("index_to", x.index_from);
      if (!r.holds(x.index_from) || !r.holds(x.index_to) || x.index_to < x.index_from)
        throw_input_error(where, "index range " + std::to_string(x.index_from) + ".." + std::to_string(x.index_to) + " is not on route '" + x.route + "' (" +
                                     std::to_string(r.first_index) + ".." + std::to_string(r.first_index + r.count - 1) + ")");
      x.damage = d.value("damage", x.type == "damaged" ? 0.5 : 1.0);
      if (!(x.damage > 0 && x.damage <= 1)) throw_input_error(where + ".damage", "must be in (0, 1]");
    } else {
      throw_input_error(where + ".type", "unknown defect '" + x.type + "' (reversed, swapped, foreign, missing, shifted, damaged, unreadable)");
    }
    in.defects.push_back(x);
  }
  return in;
}

LaidTape lay_tape(const gen::Layout& layout, const Installation& install) {
  LaidTape t;
  t.glyphs = gen::layout_glyphs(layout);
  t.damage.assign(t.glyphs.size(), 0);
  if (install.defects.empty()) return t;
  const gen::StripPlan plan = layout_strips(layout, install.page);
  const double pitch = layout.tape.pitch_mm();
  // Glyph positions by (route, index).
  std::map<std::pair<int, std::uint64_t>, std::size_t> at;
  for (std::size_t k = 0; k < t.glyphs.size(); ++k) at[{t.glyphs[k].route, t.glyphs[k].index}] = k;
  const std::vector<gen::Glyph> original = t.glyphs;
  auto strip = [&](int number) -> const gen::Strip& { return plan.strips[static_cast<std::size_t>(number - 1)]; };
  auto cell_pose = [&](const gen::Strip& s, std::uint64_t j, double shift = 0) {
    const auto& r = layout.routes[static_cast<std::size_t>(s.route)];
    return r.geometry.pose_at(std::clamp(r.s_of(s.first + j, pitch) + shift, 0.0, r.geometry.length_mm()));
  };
  // Glyph k of strip `from` laid at cell j of strip `to` (turned: the strip upside down).
  auto lay = [&](const gen::Strip& from, std::uint64_t k, const gen::Strip& to, std::uint64_t j, bool turned = false) {
    const auto it = at.find({from.route, from.first + k});
    if (it == at.end()) return std::optional<gen::Glyph>();
    gen::Glyph g = original[it->second];
    g.pose = cell_pose(to, j);
    if (turned) g.pose.heading_rad += std::numbers::pi;
    return std::optional<gen::Glyph>(g);
  };
  std::vector<char> drop(t.glyphs.size(), 0);
  std::vector<gen::Glyph> added;
  for (const auto& d : install.defects) {
    if (d.type == "damaged" || d.type == "unreadable") continue;  // below, on the glyphs as laid
    const gen::Strip& s = strip(d.strip);
    const std::uint64_t n = s.last - s.first + 1;
    for (std::uint64_t j = 0; j < n; ++j) {
      const auto it = at.find({s.route, s.first + j});
      if (it != at.end()) drop[it->second] = 1;
    }
    if (d.type == "missing") {
      t.gaps.push_back({s.route, s.s_from_mm, s.s_to_mm});
    } else if (d.type == "reversed") {
      for (std::uint64_t j = 0; j < n; ++j)
        if (auto g = lay(s, n - 1 - j, s, j, true)) added.push_back(*g);
    } else if (d.type == "shifted") {
      for (std::uint64_t j = 0; j < n; ++j)
        if (auto g = lay(s, j, s, j)) {
          g->pose = cell_pose(s, j, d.shift_mm);
          added.push_back(*g);
        }
    } else if (d.type == "swapped" || d.type == "foreign") {
      const gen::Strip& o = strip(d.other);
      const std::uint64_t m = o.last - o.first + 1;
      for (std::uint64_t j = 0; j < std::min(n, m); ++j)
        if (auto g = lay(o, j, s, j, false)) added.push_back(*g);
      if (d.type == "swapped") {
        for (std::uint64_t j = 0; j < m; ++j) {
          const auto it = at.find({o.route, o.first + j});
          if (it != at.end()) drop[it->second] = 1;
        }
        for (std::uint64_t j = 0; j < std::min(n, m); ++j)
          if (auto g = lay(s, j, o, j, false)) added.push_back(*g);
      }
    }
  }
  LaidTape out;
  out.gaps = t.gaps;
  for (std::size_t k = 0; k < t.glyphs.size(); ++k)
    if (!drop[k]) out.glyphs.push_back(t.glyphs[k]);
  out.glyphs.insert(out.glyphs.end(), added.begin(), added.end());
  // Damage goes with the printed glyph, wherever it was laid.
  out.damage.assign(out.glyphs.size(), 0);
  for (const auto& d : install.defects) {
    if (d.type != "damaged" && d.type != "unreadable") continue;
    const int r = route_index(layout, d.route, "route");
    for (std::size_t k = 0; k < out.glyphs.size(); ++k) {
      const gen::Glyph& g = out.glyphs[k];
      if (g.route == r && g.index >= d.index_from && g.index <= d.index_to) out.damage[k] = std::max(out.damage[k], d.damage);
    }
  }
  return out;
}

}  // namespace guidepath::render
