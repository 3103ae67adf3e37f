#pragma once
// Glyph and page templates: data files in templates/, embedded at build time
// (cmake/embed_templates.cmake) so that the program needs no install path.
#include <array>
#include <string>
#include <vector>

namespace guidepath {

struct EmbeddedTemplate {
  const char* name;  // "eh5.json"
  const char* text;
};
const std::vector<EmbeddedTemplate>& embedded_templates();
// Text of templates/<name>; throws InputError if there is none.
std::string template_text(const std::string& name);

// A glyph template (SPEC §2): modules x modules grid per bit, row 0 on top
// (left of the direction of travel), column 0 towards lower indices.
struct GlyphTemplate {
  std::string name;
  int modules = 5;
  int pitch_modules = 8;
  int band_modules = 9;
  std::array<std::vector<std::vector<bool>>, 2> ink;  // ink[bit][row][col]
  bool inked(int bit, int row, int col) const { return ink[static_cast<std::size_t>(bit)][static_cast<std::size_t>(row)][static_cast<std::size_t>(col)]; }
};

// Loads templates/<name>.json; throws InputError naming the template.
const GlyphTemplate& glyph_template(const std::string& name);

}  // namespace guidepath
