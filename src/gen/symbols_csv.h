#pragma once
// symbols.csv (SPEC §3): index,bit,route,s_mm,x_mm,y_mm,heading_deg,printed
#include <string>
#include <vector>

#include "gen/layout.h"

namespace guidepath::gen {

std::string symbols_csv(const Layout& layout, const std::vector<Glyph>& glyphs);

}  // namespace guidepath::gen
