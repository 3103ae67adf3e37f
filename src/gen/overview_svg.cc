#include <cairo-svg.h>
#include <cairo.h>

#include "common/error.h"
#include "gen/plant_drawing.h"
#include "gen/tape_pdf.h"

namespace guidepath::gen {

void write_overview_svg(const Layout& layout, const std::vector<Glyph>& glyphs, const StripPlan& plan, const std::string& path) {
  // A 400 x 300 mm drawing; SVG viewers scale it to the window.
  const double W = 400, H = 300, k = 72.0 / 25.4;
  cairo_surface_t* surface = cairo_svg_surface_create(path.c_str(), W * k, H * k);
  if (cairo_surface_status(surface) != CAIRO_STATUS_SUCCESS)
    throw_input_error(path, std::string("cannot create the SVG: ") + cairo_status_to_string(cairo_surface_status(surface)));
  cairo_t* cr = cairo_create(surface);
  cairo_scale(cr, k, k);
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);
  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_BOLD);
  cairo_set_font_size(cr, 6);
  cairo_set_source_rgb(cr, 0, 0, 0);
  cairo_move_to(cr, 8, 12);
  const std::string title = "guidepath plant: " + std::to_string(layout.routes.size()) + " routes, order " + std::to_string(layout.order) +
                            ", " + std::to_string(plan.strips.size()) + " strips (red: glyphs left out at crossings, where the other tape is laid on top)";
  cairo_show_text(cr, title.c_str());
  draw_plant(cr, layout, glyphs, &plan, {8, 18, W - 16, H - 26});
  cairo_destroy(cr);
  cairo_surface_finish(surface);
  const cairo_status_t status = cairo_surface_status(surface);
  cairo_surface_destroy(surface);
  if (status != CAIRO_STATUS_SUCCESS) throw_input_error(path, std::string("writing the SVG failed: ") + cairo_status_to_string(status));
}

}  // namespace guidepath::gen
