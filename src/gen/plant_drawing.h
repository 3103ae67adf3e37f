#pragma once
// The plant map drawn with cairo, shared by overview.svg and the
// installation sheet of tape.pdf.
#include <vector>

#include "gen/layout.h"
#include "gen/tape_strips.h"

typedef struct _cairo cairo_t;

namespace guidepath::gen {

struct PlantBox {
  double x_mm, y_mm, width_mm, height_mm;  // on the page, y down
};

// Routes (band and centreline), direction arrows, route ids and index
// ranges, omitted glyphs (crossings), and strip boundaries with numbers
// when `plan` is given. Units of cr: mm.
void draw_plant(cairo_t* cr, const Layout& layout, const std::vector<Glyph>& glyphs, const StripPlan* plan, const PlantBox& box);

}  // namespace guidepath::gen
