// verify's report.json (SPEC §4: guidepath-verify/1).
#include "verify/verify.h"

namespace guidepath::verify {

nlohmann::json report_json(const Report& rep, const gen::Layout& layout) {
  std::uint64_t glyphs = 0, covered = 0, read_ok = 0;
  nlohmann::json routes = nlohmann::json::array();
  for (const auto& r : rep.routes) {
    glyphs += r.glyphs;
    covered += r.covered;
    read_ok += r.read_ok;
    nlohmann::json nc = nlohmann::json::array();
    for (const auto& [a, b] : r.not_covered) nc.push_back({a, b});
    routes.push_back({{"id", r.id}, {"glyphs", r.glyphs}, {"covered", r.covered}, {"read_ok", r.read_ok}, {"not_covered", nc}});
  }
  std::map<std::string, int> by_type;
  nlohmann::json defects = nlohmann::json::array();
  for (const auto& d : rep.defects) {
    ++by_type[d.type];
    nlohmann::json frames = nlohmann::json::array();
    for (int f : d.frames) frames.push_back(f);
    nlohmann::json j = {{"type", d.type},
                        {"route", layout.routes[static_cast<std::size_t>(d.route)].id},
                        {"index_from", d.index_from},
                        {"index_to", d.index_to},
                        {"s_from_mm", d.s_from_mm},
                        {"s_to_mm", d.s_to_mm},
                        {"strip", d.strip},
                        {"frames", frames},
                        {"detail", d.detail}};
    nlohmann::json names = nlohmann::json::array();
    for (int f : d.frames)
      if (f >= 0 && f < static_cast<int>(rep.frame_names.size())) names.push_back(rep.frame_names[static_cast<std::size_t>(f)]);
    j["frame_names"] = names;
    if (d.type == "shifted") j["shift_mm"] = d.shift_mm;
    if (d.type == "swapped") j["with_strip"] = d.other_strip;
    if (d.type == "foreign" && d.other_strip > 0) j["copy_of_strip"] = d.other_strip;
    defects.push_back(j);
  }
  nlohmann::json summary = {{"verdict", rep.good() ? (covered == glyphs ? "good" : "good where covered") : "defects"},
                            {"frames", rep.frames},
                            {"frames_with_fix", rep.frames_with_fix},
                            {"glyphs", glyphs},
                            {"covered", covered},
                            {"read_ok", read_ok},
                            {"coverage", glyphs ? static_cast<double>(covered) / static_cast<double>(glyphs) : 0.0},
                            {"defects", rep.defects.size()},
                            {"defects_by_type", by_type}};
  return {{"format", "guidepath-verify/1"}, {"summary", summary}, {"routes", routes}, {"defects", defects}};
}

}  // namespace guidepath::verify
