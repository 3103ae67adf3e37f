// verify's report.html: one self-contained page (inline SVG map, inline PNG
// thumbnails, no scripts or links out), readable with no network.
#include <algorithm>
#include <cmath>
#include <sstream>

#include "common/format.h"
#include "verify/verify.h"

namespace guidepath::verify {

namespace {

std::string base64(const std::string& in) {
  static const char* t = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((in.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 2 < in.size(); i += 3) {
    const unsigned v = (static_cast<unsigned char>(in[i]) << 16) | (static_cast<unsigned char>(in[i + 1]) << 8) | static_cast<unsigned char>(in[i + 2]);
    out += t[(v >> 18) & 63];
    out += t[(v >> 12) & 63];
    out += t[(v >> 6) & 63];
    out += t[v & 63];
  }
  if (i < in.size()) {
    unsigned v = static_cast<unsigned char>(in[i]) << 16;
    if (i + 1 < in.size()) v |= static_cast<unsigned char>(in[i + 1]) << 8;
    out += t[(v >> 18) & 63];
    out += t[(v >> 12) & 63];
    out += i + 1 < in.size() ? t[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

std::string esc(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '<') o += "&lt;";
    else if (c == '>') o += "&gt;";
    else if (c == '&') o += "&amp;";
    else if (c == '"') o += "&quot;";
    else o += c;
  }
  return o;
}

const char* state_colour(int s) {
  switch (s) {
    case 1: return "#1a9641";  // good
    case 2: return "#d7191c";  // defect
    case 3: return "#dddddd";  // left out by the layout
    default: return "#9e9e9e"; // not covered
  }
}

}  // namespace

std::string report_html(const Report& rep, const gen::Layout& layout) {
  const double pitch = layout.tape.pitch_mm();
  // Map extent.
  double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
  for (const auto& r : layout.routes)
    for (const auto& p : r.geometry.polyline(1.0, 100.0)) {
      x0 = std::min(x0, p.x_mm);
      y0 = std::min(y0, p.y_mm);
      x1 = std::max(x1, p.x_mm);
      y1 = std::max(y1, p.y_mm);
    }
  const double pad = std::max(300.0, 0.04 * std::max(x1 - x0, y1 - y0));
  x0 -= pad;
  y0 -= pad;
  x1 += pad;
  y1 += pad;
  const double stroke = std::max(40.0, 0.008 * std::max(x1 - x0, y1 - y0));
  std::ostringstream svg;
  svg << "<svg xmlns='http://www.w3.org/2000/svg' id='map' viewBox='" << fmt(x0, 1) << " " << fmt(-y1, 1) << " " << fmt(x1 - x0, 1) << " "
      << fmt(y1 - y0, 1) << "' preserveAspectRatio='xMidYMid meet'>\n";
  svg << "<rect x='" << fmt(x0, 1) << "' y='" << fmt(-y1, 1) << "' width='" << fmt(x1 - x0, 1) << "' height='" << fmt(y1 - y0, 1) << "' fill='#fafafa'/>\n";
  for (std::size_t r = 0; r < layout.routes.size(); ++r) {
    const auto& route = layout.routes[r];
    const auto& st = rep.routes[r].state;
    std::uint64_t k = 0;
    while (k < st.size()) {
      std::uint64_t e = k;
      while (e < st.size() && st[e] == st[k]) ++e;
      const double s0 = std::max(0.0, route.offset_mm + static_cast<double>(k) * pitch - pitch / 2);
      const double s1 = std::min(route.geometry.length_mm(), route.offset_mm + static_cast<double>(e - 1) * pitch + pitch / 2);
      svg << "<polyline class='run' data-route='" << esc(route.id) << "' data-state='" << static_cast<int>(st[k]) << "' fill='none' stroke='"
          << state_colour(st[k]) << "' stroke-width='" << fmt(stroke, 1) << "' stroke-linecap='butt' points='";
      const int steps = std::max(1, static_cast<int>((s1 - s0) / 50));
      for (int j = 0; j <= steps; ++j) {
        const auto p = route.geometry.pose_at(s0 + (s1 - s0) * j / steps);
        svg << fmt(p.x_mm, 1) << "," << fmt(-p.y_mm, 1) << " ";
      }
      svg << "'><title>" << esc(route.id) << " " << (route.first_index + k) << "-" << (route.first_index + e - 1) << "</title></polyline>\n";
      k = e;
    }
    const auto p = route.geometry.pose_at(0);
    svg << "<text x='" << fmt(p.x_mm, 1) << "' y='" << fmt(-p.y_mm - 1.5 * stroke, 1) << "' font-size='" << fmt(3 * stroke, 1)
        << "' font-family='sans-serif' fill='#333'>" << esc(route.id) << "</text>\n";
  }
  for (std::size_t k = 0; k < rep.defects.size(); ++k) {
    const auto& d = rep.defects[k];
    const auto& route = layout.routes[static_cast<std::size_t>(d.route)];
    const auto p = route.geometry.pose_at(std::clamp(0.5 * (d.s_from_mm + d.s_to_mm), 0.0, route.geometry.length_mm()));
    const double nx = -std::sin(p.heading_rad), ny = std::cos(p.heading_rad);
    const double cx = p.x_mm + 4 * stroke * nx, cy = p.y_mm + 4 * stroke * ny;
    svg << "<line x1='" << fmt(p.x_mm, 1) << "' y1='" << fmt(-p.y_mm, 1) << "' x2='" << fmt(cx, 1) << "' y2='" << fmt(-cy, 1)
        << "' stroke='#d7191c' stroke-width='" << fmt(stroke / 4, 1) << "'/>";
    svg << "<circle class='marker' cx='" << fmt(cx, 1) << "' cy='" << fmt(-cy, 1) << "' r='" << fmt(2 * stroke, 1) << "' fill='#d7191c'/>";
    svg << "<text x='" << fmt(cx, 1) << "' y='" << fmt(-cy + stroke, 1) << "' font-size='" << fmt(2.6 * stroke, 1)
        << "' text-anchor='middle' font-family='sans-serif' fill='white'>" << (k + 1) << "</text>\n";
  }
  svg << "</svg>\n";

  std::uint64_t glyphs = 0, covered = 0, read_ok = 0;
  for (const auto& r : rep.routes) {
    glyphs += r.glyphs;
    covered += r.covered;
    read_ok += r.read_ok;
  }
  std::ostringstream h;
  h << "<!DOCTYPE html>\n<html lang='en'><head><meta charset='utf-8'><title>guidepath verify report</title>\n<style>\n"
       "body{font-family:sans-serif;margin:24px;color:#222;max-width:1200px}h1{font-size:22px}h2{font-size:18px;margin-top:28px}\n"
       ".verdict{display:inline-block;padding:6px 14px;border-radius:4px;color:white;font-weight:bold}\n"
       ".good{background:#1a9641}.bad{background:#d7191c}.partial{background:#e08a00}\n"
       "table{border-collapse:collapse}td,th{border:1px solid #ccc;padding:4px 8px;text-align:left;vertical-align:top;font-size:14px}\n"
       "th{background:#f0f0f0}#map{width:100%;height:520px;border:1px solid #ccc}.legend span{display:inline-block;width:14px;height:14px;margin:0 4px 0 14px;vertical-align:middle}\n"
       "img.thumb{max-width:360px;border:1px solid #999}\n</style></head><body>\n";
  const bool all = covered == glyphs;
  h << "<h1>guidepath verify</h1>\n<p><span class='verdict " << (!rep.good() ? "bad" : all ? "good" : "partial") << "' id='verdict'>"
    << (!rep.good() ? std::to_string(rep.defects.size()) + " defect" + (rep.defects.size() == 1 ? "" : "s") + " found" : all ? "track reads right" : "no defects where covered")
    << "</span></p>\n";
  h << "<h2>Summary</h2>\n<table id='summary'>\n";
  auto row = [&](const std::string& k, const std::string& v) { h << "<tr><th>" << esc(k) << "</th><td>" << esc(v) << "</td></tr>\n"; };
  row("layout", layout.source.empty() ? "(layout.json)" : layout.source);
  row("frames", std::to_string(rep.frames) + " (" + std::to_string(rep.frames_with_fix) + " with a fix)");
  row("glyphs in the layout", std::to_string(glyphs));
  row("covered by the drive", std::to_string(covered) + " (" + fmt(glyphs ? 100.0 * static_cast<double>(covered) / static_cast<double>(glyphs) : 0.0, 1) + " %)");
  row("read as laid out", std::to_string(read_ok) + " (" + fmt(covered ? 100.0 * static_cast<double>(read_ok) / static_cast<double>(covered) : 0.0, 2) + " % of covered)");
  row("defects", std::to_string(rep.defects.size()));
  h << "</table>\n<h2>Map</h2>\n<div class='legend'><span style='background:#1a9641'></span>read right<span style='background:#d7191c'></span>defect"
       "<span style='background:#9e9e9e'></span>not covered<span style='background:#dddddd'></span>left out by the layout (crossings)</div>\n"
    << svg.str();
  h << "<h2>Routes</h2>\n<table id='routes'><tr><th>route</th><th>glyphs</th><th>covered</th><th>read right</th><th>not covered (indices)</th></tr>\n";
  for (const auto& r : rep.routes) {
    std::string nc;
    for (std::size_t k = 0; k < r.not_covered.size() && k < 8; ++k)
      nc += (k ? ", " : "") + std::to_string(r.not_covered[k].first) + "-" + std::to_string(r.not_covered[k].second);
    if (r.not_covered.size() > 8) nc += ", ...";
    h << "<tr><td>" << esc(r.id) << "</td><td>" << r.glyphs << "</td><td>" << r.covered << "</td><td>" << r.read_ok << "</td><td>" << esc(nc) << "</td></tr>\n";
  }
  h << "</table>\n<h2>Defects</h2>\n";
  if (rep.defects.empty()) h << "<p id='no-defects'>No defects in what the drive saw.</p>\n";
  else {
    h << "<table id='defects'><tr><th>#</th><th>type</th><th>route</th><th>indices</th><th>s (mm)</th><th>strip</th><th>what</th><th>frames</th><th>frame</th></tr>\n";
    for (std::size_t k = 0; k < rep.defects.size(); ++k) {
      const auto& d = rep.defects[k];
      std::string frames;
      for (std::size_t j = 0; j < d.frames.size() && j < 6; ++j) {
        const int f = d.frames[j];
        // File names without their folder (the summary names the input).
        std::string nm = f >= 0 && f < static_cast<int>(rep.frame_names.size()) ? rep.frame_names[static_cast<std::size_t>(f)] : std::to_string(f);
        if (const auto slash = nm.rfind('/'); slash != std::string::npos) nm = nm.substr(slash + 1);
        frames += (j ? ", " : "") + nm;
      }
      if (d.frames.size() > 6) frames += ", ... (" + std::to_string(d.frames.size()) + ")";
      h << "<tr class='defect' data-type='" << d.type << "'><td>" << (k + 1) << "</td><td>" << d.type << "</td><td>" << esc(layout.routes[static_cast<std::size_t>(d.route)].id)
        << "</td><td>" << d.index_from << "-" << d.index_to << "</td><td>" << fmt(d.s_from_mm, 1) << " - " << fmt(d.s_to_mm, 1) << "</td><td>" << d.strip
        << "</td><td>" << esc(d.detail) << "</td><td>" << esc(frames) << "</td><td>";
      if (k < rep.thumbnails_png.size() && !rep.thumbnails_png[k].empty())
        h << "<img class='thumb' alt='frame showing defect " << (k + 1) << "' src='data:image/png;base64," << base64(rep.thumbnails_png[k]) << "'>";
      h << "</td></tr>\n";
    }
    h << "</table>\n";
  }
  h << "<p style='color:#777;font-size:12px'>Written by guidepath verify. Stretches no frame saw are not covered: they are not reported good.</p>\n</body></html>\n";
  return h.str();
}

}  // namespace guidepath::verify
