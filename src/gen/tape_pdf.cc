#include "gen/tape_pdf.h"

#include <cairo-pdf.h>
#include <cairo.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "common/error.h"
#include "common/templates.h"
#include "gen/plant_drawing.h"

namespace guidepath::gen {

namespace {

constexpr double kPtPerMm = 72.0 / 25.4;

// One recording per glyph kind, replayed for every glyph (the PDF holds each
// drawing once). Units: modules, centred on the glyph.
cairo_surface_t* record_glyph(const GlyphTemplate& t, int bit, bool light_on_dark) {
  const double h = t.modules / 2.0;
  cairo_rectangle_t extents{-h, -h, 2 * h, 2 * h};
  cairo_surface_t* s = cairo_recording_surface_create(CAIRO_CONTENT_COLOR_ALPHA, &extents);
  cairo_t* cr = cairo_create(s);
  for (int r = 0; r < t.modules; ++r)
    for (int c = 0; c < t.modules; ++c)
      if (t.inked(bit, r, c)) cairo_rectangle(cr, c - h, r - h, 1, 1);
  if (light_on_dark) cairo_set_source_rgb(cr, 1, 1, 1);
  else cairo_set_source_rgb(cr, 0, 0, 0);
  cairo_fill(cr);
  cairo_destroy(cr);
  return s;
}

void centred_text(cairo_t* cr, const std::string& s, double x, double y) {
  cairo_text_extents_t e;
  cairo_text_extents(cr, s.c_str(), &e);
  cairo_move_to(cr, x - (e.width / 2 + e.x_bearing), y);
  cairo_show_text(cr, s.c_str());
}

// Outline of the strip's paper: centreline from s0 to s1 offset to +above
// (left of travel) and -below.
void strip_outline(cairo_t* cr, const RouteGeometry& g, const Strip& st, double above, double below) {
  const int n = std::max(2, static_cast<int>(std::ceil((st.s_to_mm - st.s_from_mm) / 2.0)));
  double px, py;
  cairo_new_path(cr);
  for (int k = 0; k <= n; ++k) {
    const Pose2 p = g.pose_at(st.s_from_mm + (st.s_to_mm - st.s_from_mm) * k / n);
    st.to_page(p.x_mm - above * std::sin(p.heading_rad), p.y_mm + above * std::cos(p.heading_rad), px, py);
    cairo_line_to(cr, px, py);
  }
  for (int k = n; k >= 0; --k) {
    const Pose2 p = g.pose_at(st.s_from_mm + (st.s_to_mm - st.s_from_mm) * k / n);
    st.to_page(p.x_mm + below * std::sin(p.heading_rad), p.y_mm - below * std::cos(p.heading_rad), px, py);
    cairo_line_to(cr, px, py);
  }
  cairo_close_path(cr);
}

// Local frame at arc length s: origin on the centreline, x along increasing
// index, y to the right of travel (page down when the strip runs left to
// right), in mm.
void push_frame(cairo_t* cr, const RouteGeometry& g, const Strip& st, double s) {
  const Pose2 p = g.pose_at(s);
  double px, py;
  st.to_page(p.x_mm, p.y_mm, px, py);
  cairo_save(cr);
  cairo_translate(cr, px, py);
  cairo_rotate(cr, -(p.heading_rad - st.theta_rad));
}

void draw_strip(cairo_t* cr, const Layout& layout, const std::vector<Glyph>& glyphs, std::size_t first_glyph, const Strip& st,
                int strip_total, cairo_surface_t* const rec[2]) {
  const RouteLayout& r = layout.routes[static_cast<std::size_t>(st.route)];
  const RouteGeometry& g = r.geometry;
  const TapeSpec& t = layout.tape;
  const double band = t.band_mm(), m = t.module_mm;
  const bool dark = t.polarity == "light-on-dark";
  const StripMargins margins;
  const double above = band / 2 + margins.title_mm, below = band / 2 + margins.label_mm;

  // Paper outline (cut line), thin grey.
  strip_outline(cr, g, st, above, below);
  cairo_set_source_rgb(cr, 0.6, 0.6, 0.6);
  cairo_set_line_width(cr, 0.1);
  cairo_stroke(cr);
  // Code band edges (light-on-dark: the band is filled).
  strip_outline(cr, g, st, band / 2, band / 2);
  if (dark) {
    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_fill(cr);
  } else {
    cairo_set_source_rgb(cr, 0.8, 0.8, 0.8);
    cairo_set_line_width(cr, 0.05);
    cairo_stroke(cr);
  }

  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  const double label_font = std::clamp(1.2 * m, 1.6, 3.0);
  for (std::size_t k = first_glyph; k < glyphs.size() && glyphs[k].route == st.route && glyphs[k].index <= st.last; ++k) {
    const Glyph& gl = glyphs[k];
    push_frame(cr, g, st, gl.s_mm);
    if (gl.printed) {
      cairo_save(cr);
      cairo_scale(cr, m, m);
      cairo_set_source_surface(cr, rec[gl.bit], 0, 0);
      const double h = t.glyph_modules / 2.0;
      cairo_rectangle(cr, -h, -h, 2 * h, 2 * h);
      cairo_fill(cr);
      cairo_restore(cr);
    }
    // Index label below the band (outside the code band).
    cairo_set_source_rgb(cr, gl.printed ? 0.0 : 0.7, gl.printed ? 0.0 : 0.1, gl.printed ? 0.0 : 0.1);
    cairo_set_font_size(cr, label_font);
    centred_text(cr, gl.printed ? std::to_string(gl.index) : std::to_string(gl.index) + " (omitted)", 0, band / 2 + 1.2 + label_font);
    // Small tick marking the glyph centre outside the band.
    cairo_move_to(cr, 0, band / 2 + 0.3);
    cairo_line_to(cr, 0, band / 2 + 1.0);
    cairo_set_line_width(cr, 0.15);
    cairo_stroke(cr);
    cairo_restore(cr);
  }

  // Alignment marks at both cut ends: ticks across the paper outside the
  // band on the cut line, so that butted strips keep exactly one pitch.
  for (int end = 0; end < 2; ++end) {
    const double s = end == 0 ? st.s_from_mm : st.s_to_mm;
    push_frame(cr, g, st, s);
    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_set_line_width(cr, 0.2);
    cairo_move_to(cr, 0, -above);
    cairo_line_to(cr, 0, -band / 2 - 0.5);
    cairo_move_to(cr, 0, band / 2 + 0.5);
    cairo_line_to(cr, 0, below);
    cairo_stroke(cr);
    // Triangles pointing at the joint.
    const double d = end == 0 ? 1.5 : -1.5;
    for (double y : {-band / 2 - 2.0, band / 2 + 2.0}) {
      cairo_move_to(cr, 0, y);
      cairo_line_to(cr, d, y - 1.0);
      cairo_line_to(cr, d, y + 1.0);
      cairo_close_path(cr);
      cairo_fill(cr);
    }
    cairo_restore(cr);
  }

  // Title above the band at the strip's start, with the arrow of travel.
  push_frame(cr, g, st, st.s_from_mm);
  cairo_set_source_rgb(cr, 0, 0, 0);
  cairo_set_font_size(cr, 2.8);
  char title[256];
  std::snprintf(title, sizeof title, "strip %d/%d  route %s  indices %llu-%llu  s %.0f-%.0f mm", st.number, strip_total, r.id.c_str(),
                static_cast<unsigned long long>(st.first), static_cast<unsigned long long>(st.last), st.s_from_mm, st.s_to_mm);
  cairo_move_to(cr, 3, -band / 2 - 2.2);
  cairo_show_text(cr, title);
  cairo_text_extents_t e;
  cairo_text_extents(cr, title, &e);
  const double ax = 3 + e.x_advance + 3, ay = -band / 2 - 3.2;
  cairo_move_to(cr, ax, ay);
  cairo_line_to(cr, ax + 8, ay);
  cairo_set_line_width(cr, 0.5);
  cairo_stroke(cr);
  cairo_move_to(cr, ax + 10, ay);
  cairo_line_to(cr, ax + 7, ay - 1.5);
  cairo_line_to(cr, ax + 7, ay + 1.5);
  cairo_close_path(cr);
  cairo_fill(cr);
  cairo_restore(cr);
}

void check(cairo_t* cr, const std::string& path) {
  if (cairo_status(cr) != CAIRO_STATUS_SUCCESS)
    throw_input_error(path, std::string("drawing failed: ") + cairo_status_to_string(cairo_status(cr)));
}

// The strip list's rows a page (4.5 mm each under a 12 mm head).
int strip_list_rows(const PageSpec& page) { return static_cast<int>((page.height_mm - 2 * page.margin_mm - 12) / 4.5); }

}  // namespace

int tape_pdf_sheet_pages(const StripPlan& plan) {
  if (plan.page.roll) return 0;
  const auto rows = static_cast<std::size_t>(strip_list_rows(plan.page));
  return 1 + static_cast<int>((plan.strips.size() + rows - 1) / rows);
}

TapePdfInfo write_tape_pdf(const Layout& layout, const std::vector<Glyph>& glyphs, const StripPlan& plan, const std::string& path) {
  const PageSpec& page = plan.page;
  cairo_surface_t* surface = cairo_pdf_surface_create(path.c_str(), page.width_mm * kPtPerMm, page.height_mm * kPtPerMm);
  if (cairo_surface_status(surface) != CAIRO_STATUS_SUCCESS)
    throw_input_error(path, std::string("cannot create the PDF: ") + cairo_status_to_string(cairo_surface_status(surface)));
  cairo_pdf_surface_set_metadata(surface, CAIRO_PDF_METADATA_TITLE, "guidepath tape");
  cairo_pdf_surface_set_metadata(surface, CAIRO_PDF_METADATA_CREATOR, "guidepath 0.1.0");
  cairo_t* cr = cairo_create(surface);
  cairo_scale(cr, kPtPerMm, kPtPerMm);
  TapePdfInfo info;

  // Installation sheet: the plant map with strip numbers, then the list.
  const double W = page.width_mm, H = page.height_mm, M = page.margin_mm;
  if (!page.roll) {
    cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_BOLD);
    cairo_set_font_size(cr, 5);
    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_move_to(cr, M, M + 5);
    char head[256];
    std::snprintf(head, sizeof head, "Installation sheet: %zu routes, %zu strips, order %d (%s), module %.2f mm, pitch %.2f mm",
                  layout.routes.size(), plan.strips.size(), layout.order, gf2::to_hex(layout.polynomial).c_str(), layout.tape.module_mm,
                  layout.tape.pitch_mm());
    cairo_show_text(cr, head);
    cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
    cairo_set_font_size(cr, 3);
    cairo_move_to(cr, M, M + 10);
    cairo_show_text(cr, "Print at 100% (no scaling). Lay strips in number order along the arrows; butt each strip's end marks to the next strip's start marks.");
    draw_plant(cr, layout, glyphs, &plan, {M, M + 14, W - 2 * M, H - 2 * M - 14});
    check(cr, path);
    cairo_show_page(cr);
    ++info.pages;
    // Strip list.
    const int rows_per_page = strip_list_rows(page);
    const int sheet_pages = tape_pdf_sheet_pages(plan);
    for (std::size_t k = 0; k < plan.strips.size(); k += static_cast<std::size_t>(rows_per_page)) {
      cairo_select_font_face(cr, "monospace", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
      cairo_set_font_size(cr, 3.2);
      cairo_move_to(cr, M, M + 4);
      cairo_show_text(cr, "strip   route            indices               s from (mm)   s to (mm)   start x, y (mm)            page");
      for (std::size_t j = k; j < std::min(plan.strips.size(), k + static_cast<std::size_t>(rows_per_page)); ++j) {
        const Strip& st = plan.strips[j];
        const RouteLayout& r = layout.routes[static_cast<std::size_t>(st.route)];
        const Pose2 p = r.geometry.pose_at(st.s_from_mm);
        char row[256];
        std::snprintf(row, sizeof row, "%5d   %-16.16s %9llu-%-9llu   %11.1f   %9.1f   %10.1f, %-10.1f   %4d", st.number, r.id.c_str(),
                      static_cast<unsigned long long>(st.first), static_cast<unsigned long long>(st.last), st.s_from_mm, st.s_to_mm,
                      p.x_mm, p.y_mm, sheet_pages + st.page + 1);
        cairo_move_to(cr, M, M + 10 + 4.5 * static_cast<double>(j - k));
        cairo_show_text(cr, row);
      }
      cairo_show_page(cr);
      ++info.pages;
    }
  }

  const GlyphTemplate& tmpl = glyph_template(layout.tape.template_name);
  const bool dark = layout.tape.polarity == "light-on-dark";
  cairo_surface_t* rec[2] = {record_glyph(tmpl, 0, dark), record_glyph(tmpl, 1, dark)};
  // Glyph list position of each strip's first glyph.
  std::size_t gpos = 0;
  int current_page = -1;
  for (const Strip& st : plan.strips) {
    while (gpos < glyphs.size() && (glyphs[gpos].route != st.route || glyphs[gpos].index < st.first)) ++gpos;
    if (st.page != current_page) {
      if (current_page >= 0) {
        check(cr, path);
        cairo_show_page(cr);
        ++info.pages;
      }
      current_page = st.page;
      cairo_set_source_rgb(cr, 0.4, 0.4, 0.4);
      cairo_set_font_size(cr, 2.5);
      cairo_move_to(cr, M, H - 3);
      char foot[200];
      std::snprintf(foot, sizeof foot, "guidepath tape  page %d  print at 100%%: this line is 100.0 mm", info.pages + 1);
      cairo_show_text(cr, foot);
      // A 100 mm scale check line.
      cairo_move_to(cr, W - M - 100, H - 4);
      cairo_line_to(cr, W - M, H - 4);
      cairo_set_line_width(cr, 0.3);
      cairo_stroke(cr);
    }
    draw_strip(cr, layout, glyphs, gpos, st, static_cast<int>(plan.strips.size()), rec);
  }
  check(cr, path);
  cairo_show_page(cr);
  ++info.pages;
  info.strips = static_cast<int>(plan.strips.size());
  cairo_surface_destroy(rec[0]);
  cairo_surface_destroy(rec[1]);
  cairo_destroy(cr);
  cairo_surface_finish(surface);
  const cairo_status_t status = cairo_surface_status(surface);
  cairo_surface_destroy(surface);
  if (status != CAIRO_STATUS_SUCCESS) throw_input_error(path, std::string("writing the PDF failed: ") + cairo_status_to_string(status));
  return info;
}

}  // namespace guidepath::gen
