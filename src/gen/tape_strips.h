#pragma once
// Cutting routes into printable strips (SPEC §4 tape.pdf): each strip is a
// run of whole glyph cells that fits the page or roll, numbered in
// installation order (route by route, in increasing index).
#include <cstdint>
#include <string>
#include <vector>

#include "gen/layout.h"

namespace guidepath::gen {

struct PageSpec {
  std::string name = "a4";
  double width_mm = 297;   // pages are used landscape: strips run along the long side
  double height_mm = 210;
  bool roll = false;
  double margin_mm = 10;
  double usable_width() const { return width_mm - 2 * margin_mm; }
  double usable_height() const { return height_mm - 2 * margin_mm; }
};

// "a4", "letter", "a3", or "roll:WxL" (roll width W and length L in mm).
PageSpec parse_page(const std::string& text, const std::string& where);

// Extra paper outside the code band: labels below, strip title above.
struct StripMargins {
  double label_mm = 7;
  double title_mm = 8;
};

struct Strip {
  int number = 0;       // 1-based, installation order
  int route = 0;
  std::uint64_t first = 0, last = 0;  // inclusive indices
  double s_from_mm = 0, s_to_mm = 0;  // paper ends (cell boundaries)
  // Page placement: page_mm = R(-theta) (plant - anchor), y flipped, + origin.
  int page = 0;
  double theta_rad = 0;
  double anchor_x = 0, anchor_y = 0;
  double origin_x = 0, origin_y = 0;  // page mm of the anchor
  double width_mm = 0, height_mm = 0; // bounding box on the page
  double min_u = 0, max_v = 0;        // box corner in the rotated frame
  // Map a plant point to page millimetres (x right, y down).
  void to_page(double x, double y, double& px, double& py) const;
};

struct StripPlan {
  PageSpec page;
  StripMargins margins;
  std::vector<Strip> strips;
  int pages = 0;
};

// Throws InputError when not even one glyph cell fits the page.
StripPlan plan_strips(const Layout& layout, const PageSpec& page);

}  // namespace guidepath::gen
