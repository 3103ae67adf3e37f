#include "gen/plant_drawing.h"

#include <cairo.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

namespace guidepath::gen {

void draw_plant(cairo_t* cr, const Layout& layout, const std::vector<Glyph>& glyphs, const StripPlan* plan, const PlantBox& box) {
  double x0 = std::numeric_limits<double>::infinity(), y0 = x0, x1 = -x0, y1 = -x0;
  std::vector<std::vector<RouteGeometry::Sample>> lines;
  for (const auto& r : layout.routes) {
    lines.push_back(r.geometry.polyline(0.5, std::max(10.0, r.geometry.length_mm() / 2000)));
    for (const auto& p : lines.back()) {
      x0 = std::min(x0, p.x_mm);
      x1 = std::max(x1, p.x_mm);
      y0 = std::min(y0, p.y_mm);
      y1 = std::max(y1, p.y_mm);
    }
  }
  for (const Marker& m : layout.markers)
    for (int i = 0; i < 4; ++i) {
      const Pose2 c = m.corner(i);
      x0 = std::min(x0, c.x_mm);
      x1 = std::max(x1, c.x_mm);
      y0 = std::min(y0, c.y_mm);
      y1 = std::max(y1, c.y_mm);
    }
  const double band = layout.tape.band_mm();
  x0 -= 2 * band;
  y0 -= 2 * band;
  x1 += 2 * band;
  y1 += 2 * band;
  const double scale = std::min(box.width_mm / (x1 - x0), box.height_mm / (y1 - y0));
  const double ox = box.x_mm + (box.width_mm - (x1 - x0) * scale) / 2;
  const double oy = box.y_mm + (box.height_mm - (y1 - y0) * scale) / 2;
  auto map = [&](double x, double y, double& px, double& py) {
    px = ox + (x - x0) * scale;
    py = oy + (y1 - y) * scale;  // plant y up, page y down
  };
  const double font = std::clamp(box.width_mm / 80, 2.0, 6.0);
  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_line_cap(cr, CAIRO_LINE_CAP_ROUND);
  cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);

  // Dock markers to scale: the frame, its key corner, the id.
  for (const Marker& m : layout.markers) {
    double px, py;
    cairo_new_path(cr);
    for (int i = 0; i < 4; ++i) {
      const Pose2 c = m.corner(i);
      map(c.x_mm, c.y_mm, px, py);
      cairo_line_to(cr, px, py);
    }
    cairo_close_path(cr);
    cairo_set_source_rgb(cr, 0.15, 0.15, 0.15);
    cairo_set_line_width(cr, std::max(m.frame_mm * scale, 0.4));
    cairo_stroke(cr);
    const Pose2 k = m.corner(0, m.frame_mm * 1.5);
    map(k.x_mm, k.y_mm, px, py);
    cairo_arc(cr, px, py, std::max(m.frame_mm * scale / 2, 0.4), 0, 2 * 3.14159265358979);
    cairo_fill(cr);
    map(m.x_mm, m.y_mm, px, py);
    cairo_set_font_size(cr, font);
    cairo_move_to(cr, px + 1, py - 1);
    cairo_show_text(cr, m.id.c_str());
  }

  // Code bands to scale (at least a hairline), then centrelines.
  for (std::size_t r = 0; r < lines.size(); ++r) {
    double px, py;
    cairo_new_path(cr);
    for (const auto& p : lines[r]) {
      map(p.x_mm, p.y_mm, px, py);
      cairo_line_to(cr, px, py);
    }
    cairo_set_source_rgb(cr, 0.85, 0.88, 0.95);
    cairo_set_line_width(cr, std::max(band * scale, 0.6));
    cairo_stroke_preserve(cr);
    cairo_set_source_rgb(cr, 0.1, 0.2, 0.5);
    cairo_set_line_width(cr, 0.25);
    cairo_stroke(cr);
  }
  // Direction of increasing index: arrows along each route.
  for (std::size_t r = 0; r < layout.routes.size(); ++r) {
    const RouteGeometry& g = layout.routes[r].geometry;
    const double step = std::max(g.length_mm() / 8, 40.0 / scale);
    for (double s = step / 2; s < g.length_mm(); s += step) {
      const Pose2 p = g.pose_at(s);
      double px, py;
      map(p.x_mm, p.y_mm, px, py);
      const double a = -p.heading_rad, L = std::max(font * 0.8, 1.5);
      cairo_move_to(cr, px + L * std::cos(a), py + L * std::sin(a));
      cairo_line_to(cr, px + L * 0.6 * std::cos(a + 2.5), py + L * 0.6 * std::sin(a + 2.5));
      cairo_line_to(cr, px + L * 0.6 * std::cos(a - 2.5), py + L * 0.6 * std::sin(a - 2.5));
      cairo_close_path(cr);
      cairo_set_source_rgb(cr, 0.1, 0.2, 0.5);
      cairo_fill(cr);
    }
  }
  // Omitted glyphs (crossings) in red.
  cairo_set_source_rgb(cr, 0.85, 0.1, 0.1);
  for (const Glyph& gl : glyphs) {
    if (gl.printed) continue;
    double px, py;
    map(gl.pose.x_mm, gl.pose.y_mm, px, py);
    cairo_arc(cr, px, py, std::max(0.4, layout.tape.glyph_mm() * scale / 2), 0, 2 * kPi);
    cairo_fill(cr);
  }
  // Strip boundaries and numbers.
  if (plan && plan->strips.size() <= 400) {
    cairo_set_font_size(cr, font * 0.6);
    for (const Strip& st : plan->strips) {
      const RouteGeometry& g = layout.routes[static_cast<std::size_t>(st.route)].geometry;
      const Pose2 p = g.pose_at(st.s_from_mm);
      double px, py;
      map(p.x_mm, p.y_mm, px, py);
      const double nx = -std::sin(p.heading_rad), ny = std::cos(p.heading_rad);
      const double half = std::max(band * scale, 1.2);
      cairo_move_to(cr, px - nx * half, py + ny * half);
      cairo_line_to(cr, px + nx * half, py - ny * half);
      cairo_set_source_rgb(cr, 0.3, 0.3, 0.3);
      cairo_set_line_width(cr, 0.2);
      cairo_stroke(cr);
      const Pose2 m = g.pose_at(0.5 * (st.s_from_mm + st.s_to_mm));
      map(m.x_mm, m.y_mm, px, py);
      const std::string label = std::to_string(st.number);
      cairo_move_to(cr, px + nx * half * 1.5, py - ny * half * 1.5);
      cairo_show_text(cr, label.c_str());
    }
  }
  // Route ids and index ranges at the start of each route.
  cairo_set_font_size(cr, font);
  cairo_set_source_rgb(cr, 0, 0, 0);
  for (const auto& r : layout.routes) {
    const Pose2 p = r.geometry.pose_at(0);
    double px, py;
    map(p.x_mm, p.y_mm, px, py);
    const std::string label = r.id + "  [" + std::to_string(r.first_index) + ".." + std::to_string(r.first_index + r.count - 1) + "]";
    cairo_move_to(cr, px + font * 0.5, py - font * 0.8);
    cairo_show_text(cr, label.c_str());
    cairo_arc(cr, px, py, 0.8, 0, 2 * kPi);
    cairo_fill(cr);
  }
  // Scale bar.
  const double bar_mm = std::pow(10.0, std::floor(std::log10((x1 - x0) / 4)));
  cairo_set_line_width(cr, 0.4);
  cairo_move_to(cr, box.x_mm, box.y_mm + box.height_mm);
  cairo_line_to(cr, box.x_mm + bar_mm * scale, box.y_mm + box.height_mm);
  cairo_stroke(cr);
  cairo_set_font_size(cr, font * 0.7);
  cairo_move_to(cr, box.x_mm, box.y_mm + box.height_mm - 1);
  const std::string bar = bar_mm >= 1000 ? std::to_string(static_cast<int>(bar_mm / 1000)) + " m" : std::to_string(static_cast<int>(bar_mm)) + " mm";
  cairo_show_text(cr, bar.c_str());
}

}  // namespace guidepath::gen
