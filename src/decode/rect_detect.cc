// Candidate quadrilaterals, sub-pixel sides and LSD support (rect_detect.h).
#include "decode/rect_detect.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "common/error.h"

namespace guidepath::decode {

void RectDetectOptions::check() const {
  if (!(min_area_fraction > 0 && min_area_fraction < max_area_fraction && max_area_fraction <= 1))
    throw InputError("rect: --min-area must be in (0, max area), the max area at most 1");
  if (!(border_px >= 0)) throw InputError("rect: the border margin must be >= 0 px");
  if (!(min_support >= 0 && min_support <= 1)) throw InputError("rect: --min-support must be in [0, 1]");
  if (!(min_contrast >= 0)) throw InputError("rect: --min-contrast must be >= 0 grey levels");
  if (max_candidates < 1) throw InputError("rect: at least one candidate");
}

namespace {

double bilinear(const cv::Mat& f, double x, double y) {
  if (x < 0 || y < 0 || x > f.cols - 1.001 || y > f.rows - 1.001) return NAN;
  const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
  const double a = x - x0, b = y - y0;
  const float* r0 = f.ptr<float>(y0);
  const float* r1 = f.ptr<float>(y0 + 1);
  return (1 - b) * ((1 - a) * r0[x0] + a * r0[x0 + 1]) + b * ((1 - a) * r1[x0] + a * r1[x0 + 1]);
}

struct Line {
  cv::Vec2d p, d;  // a point and the unit direction
};

cv::Vec2d intersect(const Line& a, const Line& b) {
  // p_a + s d_a = p_b + t d_b
  const double det = a.d[0] * (-b.d[1]) - a.d[1] * (-b.d[0]);
  if (std::abs(det) < 1e-12) return {NAN, NAN};
  const cv::Vec2d r = b.p - a.p;
  const double s = (r[0] * (-b.d[1]) - r[1] * (-b.d[0])) / det;
  return a.p + s * a.d;
}

// Edge points along one side: at each sample the largest step of the
// expected sign along the normal within +-range, located to sub-pixel by a
// parabola through the derivative's peak.
struct SideFit {
  Line line;
  int points = 0;
  double residual = 0, step = 0;
};

bool fit_side(const cv::Mat& f, const cv::Vec2d& a, const cv::Vec2d& b, const cv::Vec2d& inward, double range, int sign, SideFit& out) {
  const double L = cv::norm(b - a);
  if (L < 6) return false;
  const int n = std::clamp(static_cast<int>(L / 2), 8, 240);
  std::vector<cv::Point2f> pts;
  std::vector<double> steps;
  const double h = 0.25;
  const int m = static_cast<int>(range / h);
  std::vector<double> prof(static_cast<std::size_t>(2 * m + 1));
  for (int k = 0; k < n; ++k) {
    const double t = 0.12 + 0.76 * (k + 0.5) / n;  // away from the corners
    const cv::Vec2d c = a + t * (b - a);
    bool ok = true;
    for (int j = -m; j <= m; ++j) {
      const cv::Vec2d p = c + (j * h) * inward;
      const double v = bilinear(f, p[0], p[1]);
      if (std::isnan(v)) {
        ok = false;
        break;
      }
      prof[static_cast<std::size_t>(j + m)] = v;
    }
    if (!ok) continue;
    // Derivative towards the inside, over +-0.5 px; sign = +1: brighter inside.
    int best = -1;
    double best_v = 0;
    std::vector<double> der(prof.size(), 0);
    for (int j = 2; j + 2 < static_cast<int>(prof.size()); ++j) {
      der[static_cast<std::size_t>(j)] = sign * (prof[static_cast<std::size_t>(j + 2)] - prof[static_cast<std::size_t>(j - 2)]);
      if (der[static_cast<std::size_t>(j)] > best_v) {
        best_v = der[static_cast<std::size_t>(j)];
        best = j;
      }
    }
    if (best < 3 || best > static_cast<int>(prof.size()) - 4) continue;
    const double y0 = der[static_cast<std::size_t>(best - 1)], y1 = der[static_cast<std::size_t>(best)], y2 = der[static_cast<std::size_t>(best + 1)];
    const double den = y0 - 2 * y1 + y2;
    const double off = den < 0 ? 0.5 * (y0 - y2) / den : 0;
    const cv::Vec2d p = c + ((best - m + off) * h) * inward;
    pts.emplace_back(static_cast<float>(p[0]), static_cast<float>(p[1]));
    steps.push_back(std::abs(prof.back() - prof.front()));  // the grey step across the edge
  }
  if (static_cast<int>(pts.size()) < std::max(6, n / 3)) return false;
  cv::Vec4f lf;
  cv::fitLine(pts, lf, cv::DIST_HUBER, 0, 0.01, 0.01);
  out.line.d = cv::Vec2d(lf[0], lf[1]);
  out.line.p = cv::Vec2d(lf[2], lf[3]);
  double ss = 0;
  for (const auto& p : pts) {
    const cv::Vec2d r = cv::Vec2d(p.x, p.y) - out.line.p;
    const double dist = r[0] * out.line.d[1] - r[1] * out.line.d[0];
    ss += dist * dist;
  }
  out.residual = std::sqrt(ss / static_cast<double>(pts.size()));
  out.points = static_cast<int>(pts.size());
  std::nth_element(steps.begin(), steps.begin() + static_cast<std::ptrdiff_t>(steps.size() / 2), steps.end());
  out.step = steps[steps.size() / 2];
  return true;
}

double signed_area(const rect::Quad& q) {
  double a = 0;
  for (int i = 0; i < 4; ++i) {
    const cv::Vec2d& p = q[static_cast<std::size_t>(i)];
    const cv::Vec2d& r = q[static_cast<std::size_t>((i + 1) % 4)];
    a += p[0] * r[1] - r[0] * p[1];
  }
  return a / 2;
}

bool refine_impl(const cv::Mat& f, rect::Quad& q, double range, QuadCandidate* stats) {
  const double area = signed_area(q);
  if (std::abs(area) < 1) return false;
  cv::Vec2d centre(0, 0);
  for (const auto& p : q) centre += p / 4.0;
  // Which side is darker: the mean step sign over the sides.
  double inside = 0, outside = 0;
  for (int i = 0; i < 4; ++i) {
    const cv::Vec2d a = q[static_cast<std::size_t>(i)], b = q[static_cast<std::size_t>((i + 1) % 4)];
    const cv::Vec2d mid = (a + b) / 2.0, d = cv::normalize(b - a);
    cv::Vec2d nrm(-d[1], d[0]);
    if ((centre - mid).dot(nrm) < 0) nrm = -nrm;
    for (double t : {0.3, 0.5, 0.7}) {
      const cv::Vec2d c = a + t * (b - a);
      const double vi = bilinear(f, c[0] + 2.5 * nrm[0], c[1] + 2.5 * nrm[1]), vo = bilinear(f, c[0] - 2.5 * nrm[0], c[1] - 2.5 * nrm[1]);
      if (!std::isnan(vi) && !std::isnan(vo)) {
        inside += vi;
        outside += vo;
      }
    }
  }
  const int sign = inside > outside ? 1 : -1;
  SideFit s[4];
  for (int i = 0; i < 4; ++i) {
    const cv::Vec2d a = q[static_cast<std::size_t>(i)], b = q[static_cast<std::size_t>((i + 1) % 4)];
    const cv::Vec2d mid = (a + b) / 2.0, d = cv::normalize(b - a);
    cv::Vec2d nrm(-d[1], d[0]);
    if ((centre - mid).dot(nrm) < 0) nrm = -nrm;
    if (!fit_side(f, a, b, nrm, range, sign, s[i])) return false;
  }
  rect::Quad r;
  for (int i = 0; i < 4; ++i) {
    r[static_cast<std::size_t>(i)] = intersect(s[(i + 3) % 4].line, s[i].line);
    if (!std::isfinite(r[static_cast<std::size_t>(i)][0])) return false;
    if (cv::norm(r[static_cast<std::size_t>(i)] - q[static_cast<std::size_t>(i)]) > 2 * range + 2) return false;  // ran off to another edge
  }
  q = r;
  if (stats) {
    stats->dark_inside = sign < 0;
    stats->contrast = std::min({s[0].step, s[1].step, s[2].step, s[3].step});
    double ss = 0;
    int n = 0;
    for (const auto& x : s) {
      ss += x.residual * x.residual * x.points;
      n += x.points;
    }
    stats->residual_px = std::sqrt(ss / n);
  }
  return true;
}

cv::Mat smoothed(const cv::Mat& grey) {
  cv::Mat f;
  grey.convertTo(f, CV_32F);
  cv::GaussianBlur(f, f, cv::Size(0, 0), 0.8);
  return f;
}

// Fraction of side a-b covered by LSD segments lying along it.
double side_support(const std::vector<cv::Vec4f>& segs, const cv::Vec2d& a, const cv::Vec2d& b) {
  const double L = cv::norm(b - a);
  const cv::Vec2d d = (b - a) / L;
  std::vector<std::pair<double, double>> cover;
  const double tol = std::max(1.5, 0.01 * L);
  for (const auto& s : segs) {
    const cv::Vec2d p(s[0], s[1]), r(s[2], s[3]);
    const double len = cv::norm(r - p);
    if (len < 4) continue;
    const cv::Vec2d e = (r - p) / len;
    if (std::abs(e.dot(d)) < std::cos(4 * CV_PI / 180)) continue;
    auto dist = [&](const cv::Vec2d& x) {
      const cv::Vec2d v = x - a;
      return std::abs(v[0] * d[1] - v[1] * d[0]);
    };
    if (dist(p) > tol || dist(r) > tol) continue;
    double t0 = (p - a).dot(d), t1 = (r - a).dot(d);
    if (t0 > t1) std::swap(t0, t1);
    t0 = std::max(t0, 0.0);
    t1 = std::min(t1, L);
    if (t1 > t0) cover.emplace_back(t0, t1);
  }
  std::sort(cover.begin(), cover.end());
  double covered = 0, end = 0;
  for (const auto& [t0, t1] : cover) {
    const double s0 = std::max(t0, end);
    if (t1 > s0) covered += t1 - s0;
    end = std::max(end, t1);
  }
  return covered / L;
}

bool same_quad(const rect::Quad& a, const rect::Quad& b, double tol) {
  // Any cyclic shift or reversal.
  for (int shift = 0; shift < 4; ++shift)
    for (int dir : {1, -1}) {
      bool all = true;
      for (int i = 0; i < 4 && all; ++i)
        all = cv::norm(a[static_cast<std::size_t>(i)] - b[static_cast<std::size_t>(((shift + dir * i) % 4 + 4) % 4)]) < tol;
      if (all) return true;
    }
  return false;
}

}  // namespace

bool refine_quad(const cv::Mat& grey, rect::Quad& q, double search_px, QuadCandidate* stats) {
  const cv::Mat f = smoothed(grey);
  if (!refine_impl(f, q, search_px, stats)) return false;
  return refine_impl(f, q, std::min(search_px, 2.0), stats);
}

std::vector<QuadCandidate> detect_quads(const cv::Mat& grey, const RectDetectOptions& o) {
  o.check();
  std::vector<QuadCandidate> out;
  if (grey.empty() || grey.type() != CV_8UC1) return out;
  // Regions at half resolution for large frames (their corners are refined at full resolution).
  const int scale = std::max(grey.cols, grey.rows) > 900 ? 2 : 1;
  cv::Mat small;
  if (scale == 2) cv::pyrDown(grey, small);
  else cv::GaussianBlur(grey, small, cv::Size(3, 3), 0);
  const double img_area = static_cast<double>(grey.cols) * grey.rows;
  std::vector<rect::Quad> raw;
  std::vector<cv::Mat> masks;
  {
    // Global thresholds at several levels (a dark rectangle touching darker
    // clutter separates at one level or another), Otsu's, and local ones.
    cv::Mat b;
    const double otsu = cv::threshold(small, b, 0, 255, cv::THRESH_BINARY | cv::THRESH_OTSU);
    masks.push_back(b.clone());
    masks.push_back(255 - b);
    for (int level = 40; level <= 220; level += 30) {
      if (std::abs(level - otsu) < 8) continue;
      cv::threshold(small, b, level, 255, cv::THRESH_BINARY);
      masks.push_back(b.clone());
    }
    const int block = (std::min(small.cols, small.rows) / 6) | 1;
    cv::adaptiveThreshold(small, b, 255, cv::ADAPTIVE_THRESH_MEAN_C, cv::THRESH_BINARY, std::max(block, 15), -8);
    masks.push_back(b.clone());
    cv::adaptiveThreshold(small, b, 255, cv::ADAPTIVE_THRESH_MEAN_C, cv::THRESH_BINARY_INV, std::max(block, 15), 8);
    masks.push_back(b.clone());
  }
  for (cv::Mat& m : masks) {
    std::vector<std::vector<cv::Point>> contours;
    cv::findContours(m, contours, cv::RETR_LIST, cv::CHAIN_APPROX_NONE);
    for (const auto& c : contours) {
      const double a = std::abs(cv::contourArea(c)) * scale * scale;
      if (a < o.min_area_fraction * img_area || a > o.max_area_fraction * img_area) continue;
      const double per = cv::arcLength(c, true);
      for (double eps : {0.01, 0.02, 0.04}) {
        std::vector<cv::Point> poly;
        cv::approxPolyDP(c, poly, eps * per, true);
        if (poly.size() != 4 || !cv::isContourConvex(poly)) continue;
        {
          // The same region comes out of several thresholds: skip it before fitting.
          rect::Quad v;
          for (int i = 0; i < 4; ++i)
            v[static_cast<std::size_t>(i)] = cv::Vec2d(poly[static_cast<std::size_t>(i)].x * scale + (scale - 1) * 0.5, poly[static_cast<std::size_t>(i)].y * scale + (scale - 1) * 0.5);
          bool seen = false;
          for (const auto& r : raw) seen |= same_quad(v, r, std::max(3.0, 0.01 * per * scale));
          if (seen) break;
        }
        // Each side from a line through its contour points (away from the
        // vertices), a better start than approxPolyDP's vertices.
        std::array<std::size_t, 4> at{};
        for (int i = 0; i < 4; ++i) {
          double best = 1e300;
          for (std::size_t k = 0; k < c.size(); ++k) {
            const double d = cv::norm(c[k] - poly[static_cast<std::size_t>(i)]);
            if (d < best) {
              best = d;
              at[static_cast<std::size_t>(i)] = k;
            }
          }
        }
        Line side[4];
        bool ok = true;
        for (int i = 0; i < 4 && ok; ++i) {
          const std::size_t k0 = at[static_cast<std::size_t>(i)], k1 = at[static_cast<std::size_t>((i + 1) % 4)];
          const std::size_t len = (k1 + c.size() - k0) % c.size();
          std::vector<cv::Point2f> pts;
          const std::size_t step = std::max<std::size_t>(1, len / 150);  // at most ~150 points a side: the fit is a start
          for (std::size_t j = len / 8; j + len / 8 < len; j += step) pts.emplace_back(c[(k0 + j) % c.size()]);
          if (pts.size() < 4) {
            ok = false;
            break;
          }
          cv::Vec4f lf;
          cv::fitLine(pts, lf, cv::DIST_HUBER, 0, 0.01, 0.01);  // robust: a region may touch clutter along part of a side
          side[i] = {cv::Vec2d(lf[2], lf[3]), cv::Vec2d(lf[0], lf[1])};
        }
        if (!ok) break;
        rect::Quad q;
        bool near_border = false;
        for (int i = 0; i < 4; ++i) {
          cv::Vec2d v = intersect(side[(i + 3) % 4], side[i]);
          if (!std::isfinite(v[0]) || cv::norm(v - cv::Vec2d(poly[static_cast<std::size_t>(i)].x, poly[static_cast<std::size_t>(i)].y)) > 0.05 * per)
            v = cv::Vec2d(poly[static_cast<std::size_t>(i)].x, poly[static_cast<std::size_t>(i)].y);
          // Contour pixels of a region lie half a pixel inside its edge: centres of boundary pixels.
          const double x = v[0] * scale + (scale - 1) * 0.5, y = v[1] * scale + (scale - 1) * 0.5;
          q[static_cast<std::size_t>(i)] = cv::Vec2d(x, y);
          near_border |= x < o.border_px || y < o.border_px || x > grey.cols - 1 - o.border_px || y > grey.rows - 1 - o.border_px;
        }
        if (near_border) break;
        bool dup = false;
        for (const auto& r : raw) dup |= same_quad(q, r, std::max(3.0, 0.01 * per * scale));
        if (!dup) raw.push_back(q);
        break;
      }
    }
  }
  if (raw.empty()) return out;
  const cv::Mat f = smoothed(grey);
  std::vector<cv::Vec4f> segs;
  if (o.use_lsd) {
    cv::Ptr<cv::LineSegmentDetector> lsd = cv::createLineSegmentDetector(cv::LSD_REFINE_STD);
    lsd->detect(grey, segs);
  }
  for (rect::Quad q : raw) {
    QuadCandidate c;
    const double range = 1.5 * scale + 1.5;
    if (!refine_impl(f, q, range, &c) || !refine_impl(f, q, 2.0, &c)) continue;
    if (!rect::check_quad(q).empty()) continue;
    c.corners = q;
    c.area_px = std::abs(signed_area(q));
    if (c.contrast < o.min_contrast) continue;
    bool near_border = false;
    for (const auto& p : q) near_border |= p[0] < o.border_px || p[1] < o.border_px || p[0] > grey.cols - 1 - o.border_px || p[1] > grey.rows - 1 - o.border_px;
    if (near_border) continue;
    c.support = 1;
    if (o.use_lsd)
      for (int i = 0; i < 4; ++i) c.support = std::min(c.support, side_support(segs, q[static_cast<std::size_t>(i)], q[static_cast<std::size_t>((i + 1) % 4)]));
    if (c.support < o.min_support) continue;
    // Large, straight, high-contrast quads first.
    c.score = c.area_px * c.support * c.contrast / (1 + c.residual_px);
    bool dup = false;
    for (auto& e : out)
      if (same_quad(e.corners, c.corners, 1.5)) {
        dup = true;
        if (c.score > e.score) e = c;
      }
    if (!dup) out.push_back(c);
  }
  std::sort(out.begin(), out.end(), [](const QuadCandidate& a, const QuadCandidate& b) { return a.score > b.score; });
  if (static_cast<int>(out.size()) > o.max_candidates) out.resize(static_cast<std::size_t>(o.max_candidates));
  return out;
}

}  // namespace guidepath::decode
