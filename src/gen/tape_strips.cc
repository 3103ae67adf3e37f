#include "gen/tape_strips.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>
#include <sstream>

#include "common/error.h"
#include "common/json_file.h"
#include "common/templates.h"

namespace guidepath::gen {

PageSpec parse_page(const std::string& given, const std::string& where) {
  // Page sizes and margins are data: templates/pages.json. Names in any
  // case (A4, Letter, ROLL:60x5000).
  const nlohmann::json pages = parse_json_text(template_text("pages.json"), "templates/pages.json");
  std::string text = given;
  std::transform(text.begin(), text.end(), text.begin(), [](unsigned char ch) { return static_cast<char>(std::tolower(ch)); });
  PageSpec p;
  p.name = text;
  if (text.rfind("roll:", 0) == 0) {
    const std::string dims = text.substr(5);
    const auto x = dims.find('x');
    double w = 0, l = 0;
    try {
      if (x == std::string::npos) throw std::invalid_argument("x");
      std::size_t used = 0;
      w = std::stod(dims.substr(0, x), &used);
      if (used != x) throw std::invalid_argument("w");
      l = std::stod(dims.substr(x + 1), &used);
      if (used != dims.size() - x - 1) throw std::invalid_argument("l");
    } catch (const std::exception&) {
      throw_input_error(where, "'" + given + "' is not roll:WxL (roll width and length in mm, e.g. roll:60x5000)");
    }
    if (!(w >= 20 && w <= 2000 && l >= 50 && l <= 1e6))
      throw_input_error(where, "roll " + given + " is outside 20..2000 mm wide and 50..1000000 mm long");
    p.roll = true;
    p.width_mm = l;  // strips run along the roll
    p.height_mm = w;
    p.margin_mm = pages.value("roll_margin_mm", 3.0);
    return p;
  }
  const auto& table = pages.at("pages");
  if (!table.contains(text)) {
    std::string names;
    for (auto it = table.begin(); it != table.end(); ++it) names += it.key() + ", ";
    throw_input_error(where, "unknown page '" + given + "'; use " + names + "or roll:WxL");
  }
  const auto& pj = table.at(text);
  p.width_mm = pj.at("width_mm").get<double>();
  p.height_mm = pj.at("height_mm").get<double>();
  p.margin_mm = pj.at("margin_mm").get<double>();
  return p;
}

void Strip::to_page(double x, double y, double& px, double& py) const {
  const double dx = x - anchor_x, dy = y - anchor_y;
  const double c = std::cos(theta_rad), s = std::sin(theta_rad);
  const double u = c * dx + s * dy;   // along the chord
  const double v = -s * dx + c * dy;  // left of it
  px = origin_x + (u - min_u);
  py = origin_y + (max_v - v);
}

namespace {

// Bounding box, in the chord-aligned frame, of the strip's paper: the
// centreline from s0 to s1 offset by the band plus label and title margins.
struct Extent {
  double min_u, max_u, min_v, max_v;
};

Extent strip_extent(const RouteGeometry& g, double s0, double s1, double theta, const Pose2& anchor, double below,
                    double above) {
  Extent e{std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity(),
           std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity()};
  const double c = std::cos(theta), s = std::sin(theta);
  const int n = std::max(2, static_cast<int>(std::ceil((s1 - s0) / 2.0)));
  for (int k = 0; k <= n; ++k) {
    const Pose2 p = g.pose_at(s0 + (s1 - s0) * k / n);
    const double nx = -std::sin(p.heading_rad), ny = std::cos(p.heading_rad);
    for (double off : {-below, above}) {
      const double x = p.x_mm + off * nx - anchor.x_mm, y = p.y_mm + off * ny - anchor.y_mm;
      const double u = c * x + s * y, v = -s * x + c * y;
      e.min_u = std::min(e.min_u, u);
      e.max_u = std::max(e.max_u, u);
      e.min_v = std::min(e.min_v, v);
      e.max_v = std::max(e.max_v, v);
    }
  }
  return e;
}

}  // namespace

StripPlan plan_strips(const Layout& layout, const PageSpec& page) {
  StripPlan plan;
  plan.page = page;
  const double pitch = layout.tape.pitch_mm();
  const double band = layout.tape.band_mm();
  const double below = band / 2 + plan.margins.label_mm, above = band / 2 + plan.margins.title_mm;
  const double W = page.usable_width(), H = page.usable_height();
  int number = 0;
  for (std::size_t ri = 0; ri < layout.routes.size(); ++ri) {
    const RouteLayout& r = layout.routes[ri];
    std::uint64_t k = 0;
    while (k < r.count) {
      // Grow the strip one cell at a time while its chord-aligned box fits.
      const double s0 = r.offset_mm + static_cast<double>(k) * pitch - pitch / 2;
      std::uint64_t best = 0;
      Extent best_e{};
      double best_theta = 0;
      Pose2 anchor = r.geometry.pose_at(s0);
      std::uint64_t lo = 1, hi = r.count - k;
      // Galloping then binary search on the number of cells (the extent grows
      // with length on any curve that does not turn back on itself).
      auto try_cells = [&](std::uint64_t cells, Extent& e, double& theta) {
        const double s1 = s0 + static_cast<double>(cells) * pitch;
        const Pose2 a = r.geometry.pose_at(s0), b = r.geometry.pose_at(s1);
        theta = (std::hypot(b.x_mm - a.x_mm, b.y_mm - a.y_mm) > 1e-6) ? std::atan2(b.y_mm - a.y_mm, b.x_mm - a.x_mm) : a.heading_rad;
        e = strip_extent(r.geometry, s0, s1, theta, anchor, below, above);
        return e.max_u - e.min_u <= W + 1e-9 && e.max_v - e.min_v <= H + 1e-9;
      };
      Extent e;
      double theta;
      if (!try_cells(1, e, theta))
        throw_input_error("--page", "a single glyph cell of this tape (" + std::to_string(band + plan.margins.label_mm + plan.margins.title_mm) +
                                        " mm with labels) does not fit on " + page.name + "; use a larger page or roll");
      best = 1;
      best_e = e;
      best_theta = theta;
      std::uint64_t step = 1;
      while (best + step <= hi && try_cells(best + step, e, theta)) {
        best += step;
        best_e = e;
        best_theta = theta;
        step *= 2;
      }
      lo = best + 1;
      hi = std::min(hi, best + step - 1);
      while (lo <= hi) {
        const std::uint64_t mid = (lo + hi) / 2;
        if (try_cells(mid, e, theta)) {
          best = mid;
          best_e = e;
          best_theta = theta;
          lo = mid + 1;
        } else {
          hi = mid - 1;
        }
      }
      Strip st;
      st.number = ++number;
      st.route = static_cast<int>(ri);
      st.first = r.first_index + k;
      st.last = r.first_index + k + best - 1;
      st.s_from_mm = s0;
      st.s_to_mm = s0 + static_cast<double>(best) * pitch;
      st.theta_rad = best_theta;
      st.anchor_x = anchor.x_mm;
      st.anchor_y = anchor.y_mm;
      st.min_u = best_e.min_u;
      st.max_v = best_e.max_v;
      st.width_mm = best_e.max_u - best_e.min_u;
      st.height_mm = best_e.max_v - best_e.min_v;
      plan.strips.push_back(st);
      k += best;
    }
  }
  // Shelf packing: strips stacked down the page in installation order.
  int pageno = 0;
  double y = 0;
  bool any = false;
  for (Strip& st : plan.strips) {
    if (any && y + st.height_mm > H + 1e-9) {
      ++pageno;
      y = 0;
    }
    st.page = pageno;
    st.origin_x = page.margin_mm;
    st.origin_y = page.margin_mm + y;
    y += st.height_mm + 2;  // 2 mm between strips for the cut
    any = true;
  }
  plan.pages = plan.strips.empty() ? 0 : pageno + 1;
  return plan;
}

}  // namespace guidepath::gen
