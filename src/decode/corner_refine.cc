// After the match: a classified glyph's four corners to sub-pixel accuracy
// from intensity edges, for the position and the camera pose. The corners
// of glyph_detect.cc come from the outline at one grey level (the midpoint
// of the component's mean ink and paper),
// traced on whole pixels: on the open sides (an E's front, an H's top and
// bottom) that outline passes through short bar ends whose blurred ink never
// reaches the mean, so those sides come out short (bench/corner_bias: 0.2 to
// 0.4 px on clean forward views, more under blur), and a camera pose fitted
// to such corners is tilted by the difference (issue 5's calibrated yaw).
//
// Here each side of the square is found again where the grey level rises
// fastest across it: the centre of the derivative's lobe along the side's
// normal (sampled every half pixel, bilinear). That point does not depend on
// any grey level, and for a symmetric blur it stays on the edge for a long
// straight edge and for a bar's end alike (the blurred bar end is the
// blurred step across it times the blurred bar profile along it, so its
// steepest point is on the end). What remains: a 1-module bar's outer edge
// is pulled outwards by its inner edge's lobe when the blur nears a third of
// the bar (CornerRefine's test: up to 0.14 px at 0.8 px blur on 3 px
// modules). Profiles are taken only through inked modules on each side, two
// per module; each side is the total least squares line of its points, and
// the corners are the intersections of neighbouring sides.
//
// A motion blur along the tape (blur_along_px, blur_measure.cc's) is a box
// of that length across the glyph's front and back sides. A step edge's
// lobe is then that box, centred on the edge; a 1-module bar's is the box
// less its inner edge's, whose overlap cancels the inner part, so the
// lobe's centre moves out by (L - m) / 2 once L passes the module m (an E's
// spine, an H's two spines: the E's back side came out a pixel behind its
// front at 8 px of blur on the forward camera's 4-5 px modules,
// bench/corner_bias 0 8, and the fix's s with it). So where the blur is
// half a module or more, on those two sides: through a module whose ink
// runs on inwards (an E's three bars, an H's middle bar), the whole box-
// shaped lobe, searched and averaged over a window widened to hold it;
// through a 1-module bar, the bar's middle (thin_bar_side), half a module
// in; one point a module, through its middle.
#include <algorithm>
#include <array>
#include <cmath>
#include <span>

#include "decode/stages.h"

namespace guidepath::decode {

namespace {

struct Line {
  cv::Point2d p, d;  // a point and the unit direction
};

// At most two points per module of a side.
struct SidePoints {
  std::array<cv::Point2d, 2 * 8> p;
  int n = 0;
};

bool fit_line(const SidePoints& pts, Line& line) {
  if (pts.n < 2) return false;
  cv::Point2d m(0, 0);
  for (int k = 0; k < pts.n; ++k) m += pts.p[static_cast<std::size_t>(k)];
  m *= 1.0 / pts.n;
  double sxx = 0, sxy = 0, syy = 0;
  for (int k = 0; k < pts.n; ++k) {
    const cv::Point2d q = pts.p[static_cast<std::size_t>(k)] - m;
    sxx += q.x * q.x;
    sxy += q.x * q.y;
    syy += q.y * q.y;
  }
  // Principal direction of the scatter.
  const double th = 0.5 * std::atan2(2 * sxy, sxx - syy);
  line = {m, {std::cos(th), std::sin(th)}};
  return sxx + syy > 1e-6;
}

// The side of a 1-module bar under a blur across it of blur_px (a box):
// the blur spreads the bar's darkness (paper less the grey level) evenly
// both ways, so its centroid stays on the bar's middle, half a module
// inside the side, whatever the blur, where the steepest rise moves out by
// (blur - module) / 2. The centroid over a window centred on the middle
// that holds the spread bar (a module and the blur, and a pixel either
// side), centred again on each estimate, twice; the window stops short of
// the ink two modules either way (an H's other spine three modules in,
// the next glyph three modules out), so blurs of over 2.5 modules are left
// alone. P: the side's point as guessed, n its outward image normal,
// half_module_px half a module along n.
bool thin_bar_side(const cv::Mat& grey, const cv::Point2d& P, const cv::Point2d& n, double half_module_px, double blur_px, double paper, cv::Point2d& side) {
  const double m = 2 * half_module_px, half = 0.5 * m + 0.5 * blur_px + 1;
  if (!(m > 0) || blur_px > 2.5 * m) return false;
  constexpr double step = 0.25;
  double centre = -0.5 * m;  // t of the bar's middle, outward positive
  for (int it = 0; it < 3; ++it) {
    double sw = 0, st = 0;
    for (double t = centre - half; t <= centre + half + 1e-9; t += step) {
      const double g = sample_bilinear(grey, P.x + t * n.x, P.y + t * n.y);
      if (g < 0) return false;
      const double d = std::max(0.0, paper - g);
      sw += d;
      st += d * t;
    }
    if (!(sw > 0)) return false;
    centre = st / sw;
  }
  if (std::abs(centre + 0.5 * m) > 0.5 * m) return false;  // not this bar
  side = P + (centre + 0.5 * m) * n;
  return true;
}

bool intersect(const Line& a, const Line& b, cv::Point2d& out) {
  const double den = a.d.cross(b.d);
  if (std::abs(den) < 1e-9) return false;
  out = a.p + ((b.p - a.p).cross(b.d) / den) * a.d;
  return true;
}

}  // namespace

bool refine_corners(const cv::Mat& grey, const cv::Matx33d& image_from_module, const GlyphTemplate& tmpl, int bit, double ink, double paper,
                    std::array<cv::Point2d, 4>& corners, double blur_along_px) {
  const int M = tmpl.modules;
  const double contrast = paper - ink;
  if (!(contrast > 0) || M > 8) return false;
  const double module_px = 0.25 * (cv::norm(corners[1] - corners[0]) + cv::norm(corners[2] - corners[1]) + cv::norm(corners[3] - corners[2]) +
                                   cv::norm(corners[0] - corners[3])) / M;
  const bool blurred = blur_moves_sides(blur_along_px, module_px);
  const double blur_px = blurred ? std::min(blur_along_px, 2 * kRefineMaxRangePx - 3) : 0;
  // Side s runs from module corner s to s + 1: top (row 0), right (column
  // M - 1), bottom (row M - 1), left (column 0); outward normals in module
  // coordinates.
  static const double corner_uv[4][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  static const double normal_uv[4][2] = {{0, -1}, {1, 0}, {0, 1}, {-1, 0}};
  constexpr double step_px = 0.5;
  constexpr int max_count = static_cast<int>(kRefineMaxRangePx / step_px);
  std::array<Line, 4> sides;
  for (int s = 0; s < 4; ++s) {
    const cv::Point2d A(corner_uv[s][0] * M, corner_uv[s][1] * M), B(corner_uv[(s + 1) % 4][0] * M, corner_uv[(s + 1) % 4][1] * M);
    const cv::Point2d along = (B - A) * (1.0 / M), nuv(normal_uv[s][0], normal_uv[s][1]);
    // Sides 1 and 3 (the last and first columns) cross the tape: the blur
    // runs across them.
    const bool across_blur = blurred && (s == 1 || s == 3);
    SidePoints pts;
    for (int k = 0; k < M; ++k) {
      // The module on this side at position k along it (from A).
      const cv::Point2d cell = A + along * (k + 0.5) - nuv * 0.5;
      const int col = static_cast<int>(std::floor(cell.x)), row = static_cast<int>(std::floor(cell.y));
      if (!tmpl.inked(bit, row, col)) continue;
      bool thin = false;  // under the blur, a 1-module bar: its side from its middle
      if (across_blur) {
        const int inner = col - static_cast<int>(nuv.x);  // the next module inwards
        thin = inner < 0 || inner >= M || !tmpl.inked(bit, row, inner);
      }
      // Under the blur, through the module's middle only: a third of a
      // module from the next row a profile takes in some of that row's
      // other bars (an E's bar and its thin spine 0.57 px apart at 2
      // modules of blur, CornerRefine's test).
      static constexpr double two[] = {1 / 3.0, 2 / 3.0}, middle[] = {0.5};
      for (const double f : across_blur ? std::span<const double>(middle) : std::span<const double>(two)) {
        const cv::Point2d uv = A + along * (k + f);
        const cv::Point2d P = apply_homography(image_from_module, uv.x, uv.y);
        const cv::Point2d T = apply_homography(image_from_module, uv.x + 0.1 * along.x, uv.y + 0.1 * along.y) - P;
        const cv::Point2d Nm = apply_homography(image_from_module, uv.x + 0.5 * nuv.x, uv.y + 0.5 * nuv.y) - P;
        const double tl = cv::norm(T);
        if (!(tl > 1e-9)) continue;
        // The image normal of the side, outwards. The search reaches half a
        // module either side (the bar's inner edge lies a module in), at
        // least 2 px (the outline's corners are off by up to 0.5 px, and a
        // blurred edge's lobe is 2-3 px wide), at most 3.5 px.
        cv::Point2d n(-T.y / tl, T.x / tl);
        if (n.dot(Nm) < 0) n = -n;
        const double half_module_px = std::abs(n.dot(Nm));
        if (thin) {
          cv::Point2d q;
          if (thin_bar_side(grey, P, n, half_module_px, blur_px, paper, q)) pts.p[static_cast<std::size_t>(pts.n++)] = q;
          continue;
        }
        const double range = across_blur ? std::clamp(std::max(half_module_px, 0.5 * blur_px + 1.5), 2.0, kRefineMaxRangePx) : std::clamp(half_module_px, 2.0, 3.5);
        const int count = std::min(max_count, static_cast<int>(std::ceil(range / step_px)));
        double prof[2 * max_count + 3];
        bool inside = true;
        // prof[j] at t = (j - count - 1) * step, outward positive.
        for (int j = 0; j < 2 * count + 3 && inside; ++j) {
          const double t = (j - count - 1) * step_px;
          prof[j] = sample_bilinear(grey, P.x + t * n.x, P.y + t * n.y);
          inside = prof[j] >= 0;
        }
        if (!inside) continue;
        // The derivative (per step), dv[j] at prof[j]'s place, j = 1 .. 2 count + 1.
        double dv[2 * max_count + 3];
        for (int j = 1; j <= 2 * count + 1; ++j) dv[j] = prof[j + 1] - prof[j - 1];
        // Paper outside, ink inside: the grey level rises outwards.
        int best = -1;
        double dmax = 0;
        for (int j = 1; j <= 2 * count + 1; ++j)
          if (dv[j] > dmax) {
            dmax = dv[j];
            best = j;
          }
        if (best <= 1 || best >= 2 * count + 1) continue;  // at the range's end: not this edge
        if (dmax / (2 * step_px) < 0.08 * contrast) continue;
        // The centroid of the derivative's lobe above half its peak (a first
        // estimate: a sharp edge's lobe is lopsided, two pixels' slopes, and
        // cutting it at a level pulls towards the steeper one) ...
        // Under the blur the lobe is a box with a flat top whose highest
        // sample is anywhere on it: the whole lobe above a quarter of its
        // peak.
        int lo = best, hi = best;
        const double floor_dv = (across_blur ? 0.25 : 0.5) * dmax;
        while (lo > 1 && dv[lo - 1] > floor_dv && (across_blur || dv[lo - 1] <= dv[lo])) --lo;
        while (hi < 2 * count + 1 && dv[hi + 1] > floor_dv && (across_blur || dv[hi + 1] <= dv[hi])) ++hi;
        double sw = 0, st = 0;
        for (int j = lo; j <= hi; ++j) {
          sw += dv[j] - floor_dv;
          st += (dv[j] - floor_dv) * j;
        }
        double t = (st / sw - count - 1) * step_px;
        // ... then the centroid over 1.25 px either side of the estimate,
        // three times: unbiased for a lopsided lobe and for a symmetric one,
        // and it keeps out most of the tail where a thin bar's other edge
        // pulls (bench/selfcal_suite: yaw RMS 0.036-0.037 degrees against
        // 0.041 with the first estimate alone, clean).
        const double half_window_px = 1.25 + (across_blur ? 0.5 * blur_px : 0);
        for (int it = 0; it < 3; ++it) {
          double a = 0, b = 0;
          for (int j = 1; j <= 2 * count + 1; ++j) {
            const double tj = (j - count - 1) * step_px;
            const double w = std::clamp((half_window_px + 0.5 * step_px - std::abs(tj - t)) / step_px, 0.0, 1.0);
            if (w <= 0) continue;
            const double d = std::max(0.0, dv[j]);
            a += w * d;
            b += w * d * tj;
          }
          if (a > 0) t = b / a;
        }
        pts.p[static_cast<std::size_t>(pts.n++)] = P + t * n;
      }
    }
    Line line;
    if (!fit_line(pts, line)) return false;
    // A bar end or a speck off the line: the worst point out, twice.
    for (int pass = 0; pass < 2 && pts.n > 3; ++pass) {
      int worst = 0;
      double wd = -1;
      for (int k = 0; k < pts.n; ++k) {
        const double dd = std::abs(line.d.cross(pts.p[static_cast<std::size_t>(k)] - line.p));
        if (dd > wd) {
          wd = dd;
          worst = k;
        }
      }
      if (wd < 0.5) break;
      pts.p[static_cast<std::size_t>(worst)] = pts.p[static_cast<std::size_t>(--pts.n)];
      if (!fit_line(pts, line)) return false;
    }
    sides[static_cast<std::size_t>(s)] = line;
  }
  std::array<cv::Point2d, 4> out;
  for (int c = 0; c < 4; ++c) {
    if (!intersect(sides[static_cast<std::size_t>((c + 3) % 4)], sides[static_cast<std::size_t>(c)], out[static_cast<std::size_t>(c)])) return false;
    // A corner moved by more than half a module is a failed refinement.
    if (cv::norm(out[static_cast<std::size_t>(c)] - corners[static_cast<std::size_t>(c)]) > 0.5 * module_px) return false;
  }
  corners = out;
  return true;
}

}  // namespace guidepath::decode
