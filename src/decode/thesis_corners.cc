// Thesis step 4 (section III.D, Fig III.13): corner vertices from the
// polygon by the syntactic "trusion" parser. Segments are long (L) or short
// (S, at most BREAK long); productions
//   LINE   := LINE1 + LINE2           (angle < COLANG)
//   LINE   := LINE + BREAK
//   LINE   := LINE1 + BREAK + LINE2   (angle < COLANG)
//   CORNER := LINE1 + LINE2           (angle > COLANG)
//   CORNER := LINE1 + BREAK + LINE2   (angle > COLANG)
// run by a shift-reduce automaton with a buffer of four:
//   LL??  reduce 2, shift 1      LSL?  reduce 3, shift 2
//   LSSL  reduce 4, shift 3      LSSS  reduce 2, relabel the rest L, shift 1
// The thesis' buffer of four lets a BREAK be one or two short vectors; a
// pixel-centre outline of a slightly blurred glyph often cuts a corner in
// three, so `max_breaks` (default 3) widens the buffer; 2 is the thesis'.
// A corner is where its two LINEs meet (extended across a BREAK). The
// semantic check of the thesis' sflush(): two LINEs that turn back on each
// other across a BREAK (the end of a glyph's arm, where the extensions
// never meet) give the BREAK's two ends as corners.
// The thesis first cut the polygon into clusters of one convexity and
// parsed each; over a whole rectilinear glyph outline that gives the same
// corners, so the parser runs once around the outline here.
#include <cmath>
#include <numbers>

#include "decode/thesis.h"

namespace guidepath::decode::thesis {

namespace {

struct Line {
  cv::Point2d a, b;  // first and last vertex
  cv::Point2d dir() const { return b - a; }
};

double angle_between(const cv::Point2d& u, const cv::Point2d& v) {
  const double c = (u.x * v.x + u.y * v.y) / std::max(1e-12, std::hypot(u.x, u.y) * std::hypot(v.x, v.y));
  return std::acos(std::clamp(c, -1.0, 1.0)) * 180 / std::numbers::pi;
}

bool intersect(const Line& p, const Line& q, cv::Point2d& out) {
  const cv::Point2d r = p.dir(), s = q.dir();
  const double den = r.x * s.y - r.y * s.x;
  if (std::abs(den) < 1e-12) return false;
  const cv::Point2d d = q.a - p.a;
  const double t = (d.x * s.y - d.y * s.x) / den;
  out = p.a + t * r;
  return true;
}

}  // namespace

std::vector<cv::Point2d> parse_corners(const std::vector<cv::Point2d>& poly, double colang_deg, double break_px, int max_breaks) {
  const int n = static_cast<int>(poly.size());
  std::vector<cv::Point2d> corners;
  if (n < 3) return corners;
  struct Seg {
    Line line;
    bool is_long;
  };
  std::vector<Seg> segs;
  for (int k = 0; k < n; ++k) {
    const cv::Point2d a = poly[static_cast<std::size_t>(k)], b = poly[static_cast<std::size_t>((k + 1) % n)];
    segs.push_back({{a, b}, std::hypot(b.x - a.x, b.y - a.y) > break_px});
  }
  // Start after the longest segment's predecessor: the parse begins with an L.
  int start = 0;
  for (int k = 1; k < n; ++k)
    if (std::hypot(segs[static_cast<std::size_t>(k)].line.dir().x, segs[static_cast<std::size_t>(k)].line.dir().y) >
        std::hypot(segs[static_cast<std::size_t>(start)].line.dir().x, segs[static_cast<std::size_t>(start)].line.dir().y))
      start = k;
  if (!segs[static_cast<std::size_t>(start)].is_long) return corners;  // no LINE at all
  std::vector<Seg> s;
  for (int k = 0; k < n; ++k) s.push_back(segs[static_cast<std::size_t>((start + k) % n)]);
  s.push_back(s.front());  // the first LINE again closes the outline

  struct Junction {
    Line before, after;
    int breaks;  // BREAKs between the two LINEs
  };
  std::vector<Junction> junctions;
  Line cur = s[0].line;
  const int m = static_cast<int>(s.size());
  auto join = [&](const Line& next, int breaks) {
    if (angle_between(cur.dir(), next.dir()) < colang_deg) {
      cur.b = next.b;  // LINE := LINE1 [+ BREAK] + LINE2
    } else {
      junctions.push_back({cur, next, breaks});  // CORNER
      cur = next;
    }
  };
  int i = 1;
  while (i < m) {
    auto L = [&](int k) { return k < m && s[static_cast<std::size_t>(k)].is_long; };
    auto S = [&](int k) { return k < m && !s[static_cast<std::size_t>(k)].is_long; };
    int run = 0;  // shorts from i
    while (run <= max_breaks && S(i + run)) ++run;
    if (L(i)) {  // LL??: reduce 2, shift 1
      join(s[static_cast<std::size_t>(i)].line, 0);
      i += 1;
    } else if (run <= max_breaks && L(i + run)) {  // LSL?: reduce 3, shift 2; LSSL: reduce 4, shift 3
      join(s[static_cast<std::size_t>(i + run)].line, run);
      i += run + 1;
    } else if (run > max_breaks) {  // LSSS: LINE := LINE + BREAK, the rest relabelled L
      cur.b = s[static_cast<std::size_t>(i)].line.b;
      for (int k = 1; k <= max_breaks && i + k < m; ++k) s[static_cast<std::size_t>(i + k)].is_long = true;
      i += 1;
    } else {  // LS* or LSS*: the end of the input
      break;
    }
  }
  // The copy of the first segment at the end gave the junction of the last
  // LINE with the first.
  for (const Junction& j : junctions) {
    const double ang = angle_between(j.before.dir(), j.after.dir());
    cv::Point2d c;
    if (j.breaks > 0 && ang > 180 - colang_deg) {
      corners.push_back(j.before.b);  // turned back across a BREAK: both ends
      corners.push_back(j.after.a);
    } else if (intersect(j.before, j.after, c)) {
      corners.push_back(c);
    }
  }
  return corners;
}

}  // namespace guidepath::decode::thesis
