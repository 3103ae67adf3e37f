#include "common/templates.h"

#include <map>
#include <mutex>
#include <nlohmann/json.hpp>

#include "common/error.h"
#include "common/json_file.h"

namespace guidepath {

std::string template_text(const std::string& name) {
  for (const auto& t : embedded_templates())
    if (name == t.name) return t.text;
  throw_input_error("templates/" + name, "no such template in this build");
}

const GlyphTemplate& glyph_template(const std::string& name) {
  static std::mutex mutex;
  static std::map<std::string, GlyphTemplate> cache;
  std::lock_guard<std::mutex> lock(mutex);
  auto it = cache.find(name);
  if (it != cache.end()) return it->second;
  const std::string file = "templates/" + name + ".json";
  const nlohmann::json j = parse_json_text(template_text(name + ".json"), file);
  expect_format(j, "guidepath-template/1", file);
  GlyphTemplate t;
  t.name = name;
  t.modules = static_cast<int>(json_number(j, "modules", file));
  t.pitch_modules = static_cast<int>(json_number(j, "pitch_modules", file));
  t.band_modules = static_cast<int>(json_number(j, "band_modules", file));
  const auto& glyphs = json_member(j, "glyphs", file);
  for (int bit = 0; bit < 2; ++bit) {
    const auto& rows = json_member(glyphs, std::to_string(bit), file + ": glyphs");
    if (!rows.is_array() || static_cast<int>(rows.size()) != t.modules)
      throw_input_error(file, "glyph " + std::to_string(bit) + " needs " + std::to_string(t.modules) + " rows");
    for (const auto& row : rows) {
      const std::string s = row.get<std::string>();
      if (static_cast<int>(s.size()) != t.modules) throw_input_error(file, "row '" + s + "' has the wrong width");
      std::vector<bool> r;
      for (char c : s) r.push_back(c == '#');
      t.ink[static_cast<std::size_t>(bit)].push_back(r);
    }
  }
  return cache.emplace(name, std::move(t)).first->second;
}

}  // namespace guidepath
