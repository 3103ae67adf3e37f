#include "gen/symbols_csv.h"

#include <cstdio>

namespace guidepath::gen {

std::string symbols_csv(const Layout& layout, const std::vector<Glyph>& glyphs) {
  std::string out = "index,bit,route,s_mm,x_mm,y_mm,heading_deg,printed\n";
  out.reserve(out.size() + glyphs.size() * 64);
  char line[256];
  for (const Glyph& g : glyphs) {
    double h = deg(g.pose.heading_rad);
    if (h < 0) h += 360.0;
    if (h >= 360.0) h -= 360.0;
    const int n = std::snprintf(line, sizeof line, "%llu,%d,%s,%.6f,%.6f,%.6f,%.6f,%d\n", static_cast<unsigned long long>(g.index), g.bit,
                                layout.routes[static_cast<std::size_t>(g.route)].id.c_str(), g.s_mm, g.pose.x_mm, g.pose.y_mm, h,
                                g.printed ? 1 : 0);
    out.append(line, static_cast<std::size_t>(n));
  }
  return out;
}

}  // namespace guidepath::gen
