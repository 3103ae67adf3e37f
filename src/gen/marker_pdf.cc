// markers.pdf: each dock marker on its own page at 1:1 (the page as large as
// the marker and its white quiet zone), with its id, its size and a 100 mm
// scale bar to check the print.
#include <cairo-pdf.h>
#include <cairo.h>

#include <algorithm>
#include <string>

#include "common/error.h"
#include "common/format.h"
#include "gen/tape_pdf.h"

namespace guidepath::gen {

namespace {
constexpr double kPtPerMm = 72.0 / 25.4;
}

int write_markers_pdf(const Layout& layout, const std::string& path) {
  if (layout.markers.empty()) return 0;
  const Marker& first = layout.markers.front();
  const auto margin = [](const Marker& m) { return std::max(25.0, m.frame_mm / 2 + 15); };
  cairo_surface_t* surface = cairo_pdf_surface_create(path.c_str(), (first.width_mm + 2 * margin(first)) * kPtPerMm, (first.height_mm + 2 * margin(first)) * kPtPerMm);
  if (cairo_surface_status(surface) != CAIRO_STATUS_SUCCESS)
    throw_input_error(path, std::string("cannot create the PDF: ") + cairo_status_to_string(cairo_surface_status(surface)));
  cairo_pdf_surface_set_metadata(surface, CAIRO_PDF_METADATA_TITLE, "guidepath dock markers");
  cairo_pdf_surface_set_metadata(surface, CAIRO_PDF_METADATA_CREATOR, "guidepath 0.1.0");
  cairo_t* cr = cairo_create(surface);
  int pages = 0;
  for (const Marker& m : layout.markers) {
    const double M = margin(m), W = m.width_mm + 2 * M, H = m.height_mm + 2 * M;
    cairo_pdf_surface_set_size(surface, W * kPtPerMm, H * kPtPerMm);
    cairo_identity_matrix(cr);
    cairo_scale(cr, kPtPerMm, kPtPerMm);
    cairo_set_source_rgb(cr, 1, 1, 1);
    cairo_paint(cr);
    cairo_set_source_rgb(cr, 0, 0, 0);
    // The marker frame in page coordinates: V0 at the page's lower left
    // (page y runs down; marker Y runs up, as laid with its X along the heading).
    const double x0 = M, y0 = M, w = m.width_mm, h = m.height_mm;
    if (m.frame_mm > 0) {
      const double b = m.frame_mm;
      cairo_set_fill_rule(cr, CAIRO_FILL_RULE_EVEN_ODD);
      cairo_rectangle(cr, x0, y0, w, h);
      cairo_rectangle(cr, x0 + b, y0 + b, w - 2 * b, h - 2 * b);
      cairo_fill(cr);
      // The key square in the opening's V0 corner (marker (-w/2, -h/2) = page lower left).
      cairo_rectangle(cr, x0 + b, y0 + h - 2 * b, b, b);
      cairo_fill(cr);
    } else {
      cairo_rectangle(cr, x0, y0, w, h);
      cairo_fill(cr);
    }
    // Labels in the quiet zone: light grey, small, away from the edges.
    cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
    cairo_set_font_size(cr, std::min(6.0, M / 4));
    cairo_set_source_rgb(cr, 0.55, 0.55, 0.55);
    const std::string label = "dock marker " + m.id + ": " + fmt(m.width_mm, 1) + " x " + fmt(m.height_mm, 1) + " mm, frame " + fmt(m.frame_mm, 1) +
                              " mm. Print at 100 %. Lay with the key square at the V0 corner (heading " + fmt(m.heading_deg, 1) + " deg)";
    cairo_move_to(cr, M, M / 2);
    cairo_show_text(cr, label.c_str());
    // 100 mm scale bar.
    cairo_set_line_width(cr, 0.4);
    cairo_move_to(cr, M, H - M / 2);
    cairo_line_to(cr, M + 100, H - M / 2);
    for (double t : {0.0, 100.0}) {
      cairo_move_to(cr, M + t, H - M / 2 - 2);
      cairo_line_to(cr, M + t, H - M / 2 + 2);
    }
    cairo_stroke(cr);
    cairo_move_to(cr, M + 102, H - M / 2 + 1.5);
    cairo_show_text(cr, "100 mm");
    cairo_show_page(cr);
    ++pages;
  }
  const cairo_status_t st = cairo_status(cr);
  cairo_destroy(cr);
  cairo_surface_finish(surface);
  const cairo_status_t fin = cairo_surface_status(surface);
  cairo_surface_destroy(surface);
  if (st != CAIRO_STATUS_SUCCESS || fin != CAIRO_STATUS_SUCCESS)
    throw_input_error(path, std::string("writing the PDF failed: ") + cairo_status_to_string(st != CAIRO_STATUS_SUCCESS ? st : fin));
  return pages;
}

}  // namespace guidepath::gen
