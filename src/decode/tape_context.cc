// Stage 3c: a tape seen beside another.
//
// Where two tapes are in view (a branch, a crossing, two routes side by
// side) a chain may hold too few glyphs to be told from a foreign tape or to
// pass the wrong-fix bound on its own (window_match.cc): the rule counts
// every glyph of the layout as a place it could lie. But the other tape's
// position is evidence of the chain's: carried to the floor through the
// chain's glyph corners at a placement, the other tape's glyphs must land on
// glyphs of the layout, and almost everywhere the layout has no second tape
// there at all. The placements where they do land are a few at each place
// where tapes run side by side; the chain is matched against those alone,
// with the other tape's glyphs read as well (WindowMatcher::match_context).
//
// The placements are found from the glyphs' positions only, before any bit
// is compared, so that match_chains can fix the frame's shares of the limits
// first (chain_join.cc). Three steps, from cheap to exact, then a fourth:
//  1. The other chain B's glyph nearest chain A lies (along, left) mm from
//     A's glyph there, in A's own tape frame (the homography of A's glyphs):
//     a placement is kept only where the layout has a glyph off that
//     glyph's centre line within that distance (PlaceIndex::other_tape_mm,
//     precomputed), and
//  2. where the point (along, left) from that glyph's pose holds a printed
//     glyph (with a slack for A's frame being straight where the tape bends);
//  3. then exactly: A's glyph corners, placed on the floor at that
//     placement, fit the image -> floor homography; B's nearest glyph must
//     land within half a pitch of a glyph of the layout (not A's own), with
//     B's column axis along that route or against it, and B's farthest
//     glyph on the same route about where B's offsets put it. B is placed
//     there and a glyph either side (the extrapolation from A's strip may
//     err by a pitch along B: lens distortion, perspective across a strip),
//     its whole span on that route.
//  4. Each placement found is tried too with A a cell either side and B
//     where it was (DecodeOptions::context_shift_a), for A's own
//     extrapolation error (below).
#include <algorithm>
#include <cmath>
#include <limits>
#include <unordered_map>

#include "common/homography.h"
#include "decode/stages.h"

namespace guidepath::decode {

namespace {
// A grid cell's key: its column and row in one integer.
std::int64_t cell_key(std::int64_t i, std::int64_t j) { return (i << 32) ^ (j & 0xffffffff); }
std::int64_t cell_of(double v_mm, double cell_mm) { return static_cast<std::int64_t>(std::floor(v_mm / cell_mm)); }
}  // namespace

PlaceIndex::PlaceIndex(const gen::Layout& layout, double radius_mm) : radius_mm_(radius_mm), cell_mm_(layout.tape.pitch_mm()) {
  const std::vector<gen::Glyph> all = gen::layout_glyphs(layout);
  first_.resize(layout.routes.size());
  poses_.resize(layout.routes.size());
  other_mm_.resize(layout.routes.size());
  for (std::size_t r = 0; r < layout.routes.size(); ++r) {
    first_[r] = layout.routes[r].first_index;
    poses_[r].resize(layout.routes[r].count);
    other_mm_[r].assign(layout.routes[r].count, std::numeric_limits<float>::infinity());
  }
  std::vector<const gen::Glyph*> printed;
  for (const gen::Glyph& g : all) {
    poses_[static_cast<std::size_t>(g.route)][g.index - first_[static_cast<std::size_t>(g.route)]] = g.pose;
    if (!g.printed) continue;
    printed.push_back(&g);
    grid_.push_back({key(g.pose.x_mm, g.pose.y_mm), {static_cast<float>(g.pose.x_mm), static_cast<float>(g.pose.y_mm), g.route, g.index}});
  }
  std::sort(grid_.begin(), grid_.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  // other_tape_mm over a coarse grid of radius-sized cells: the 3 x 3 cells
  // around a glyph hold everything within the radius.
  const double half_band = 0.5 * layout.tape.band_mm();
  std::unordered_map<std::int64_t, std::vector<const gen::Glyph*>> coarse;
  for (const gen::Glyph* g : printed) coarse[cell_key(cell_of(g->pose.x_mm, radius_mm), cell_of(g->pose.y_mm, radius_mm))].push_back(g);
  for (const gen::Glyph& g : all) {
    const double ct = std::cos(g.pose.heading_rad), sn = std::sin(g.pose.heading_rad);
    const std::int64_t cx = cell_of(g.pose.x_mm, radius_mm), cy = cell_of(g.pose.y_mm, radius_mm);
    double best = std::numeric_limits<double>::infinity();
    for (std::int64_t i = cx - 1; i <= cx + 1; ++i)
      for (std::int64_t j = cy - 1; j <= cy + 1; ++j) {
        const auto it = coarse.find(cell_key(i, j));
        if (it == coarse.end()) continue;
        for (const gen::Glyph* h : it->second) {
          const double dx = h->pose.x_mm - g.pose.x_mm, dy = h->pose.y_mm - g.pose.y_mm;
          if (std::abs(-dx * sn + dy * ct) < half_band) continue;  // on its own centre line
          const double d = std::hypot(dx, dy);
          if (d <= radius_mm) best = std::min(best, d);
        }
      }
    other_mm_[static_cast<std::size_t>(g.route)][g.index - first_[static_cast<std::size_t>(g.route)]] = static_cast<float>(best);
    if (std::isfinite(best)) beside_.emplace_back(g.route, g.index);
  }
}

std::int64_t PlaceIndex::key(double x_mm, double y_mm) const { return cell_key(cell_of(x_mm, cell_mm_), cell_of(y_mm, cell_mm_)); }

const gen::Pose2* PlaceIndex::pose(int route, std::uint64_t index) const {
  if (route < 0 || static_cast<std::size_t>(route) >= poses_.size()) return nullptr;
  const auto& p = poses_[static_cast<std::size_t>(route)];
  const std::uint64_t f = first_[static_cast<std::size_t>(route)];
  return index >= f && index - f < p.size() ? &p[index - f] : nullptr;
}

double PlaceIndex::other_tape_mm(int route, std::uint64_t index) const {
  if (!pose(route, index)) return std::numeric_limits<double>::infinity();
  return other_mm_[static_cast<std::size_t>(route)][index - first_[static_cast<std::size_t>(route)]];
}

bool PlaceIndex::nearest(double x_mm, double y_mm, double r_mm, int& route, std::uint64_t& index) const {
  const std::int64_t cx = cell_of(x_mm, cell_mm_), cy = cell_of(y_mm, cell_mm_);
  const auto reach = static_cast<std::int64_t>(std::ceil(r_mm / cell_mm_));
  double best = r_mm;
  bool found = false;
  for (std::int64_t i = cx - reach; i <= cx + reach; ++i)
    for (std::int64_t j = cy - reach; j <= cy + reach; ++j) {
      const std::int64_t k = cell_key(i, j);
      auto it = std::lower_bound(grid_.begin(), grid_.end(), k, [](const auto& e, std::int64_t v) { return e.first < v; });
      for (; it != grid_.end() && it->first == k; ++it) {
        const double d = std::hypot(it->second.x - x_mm, it->second.y - y_mm);
        if (d <= best) {
          best = d;
          route = it->second.route;
          index = it->second.index;
          found = true;
        }
      }
    }
  return found;
}

namespace {

// The floor point (along, left) mm from a glyph's pose, read the route's way
// (sign +1) or against it (-1).
cv::Point2d from_pose(const gen::Pose2& p, double along, double left, double sign) {
  const double ct = std::cos(p.heading_rad), sn = std::sin(p.heading_rad);
  return {p.x_mm + sign * (along * ct - left * sn), p.y_mm + sign * (along * sn + left * ct)};
}

}  // namespace

std::optional<TapeContext> tape_context(const std::vector<GlyphRead>& glyphs, const std::vector<Chain>& chains, std::size_t a, const PlaceIndex& places,
                                        const gen::Layout& layout, const GlyphTemplate& t, const DecodeOptions& o) {
  const Chain& A = chains[a];
  if (A.glyph.size() < 2) return std::nullopt;
  const int M = t.modules, P = t.pitch_modules;
  const double m = layout.tape.module_mm, pitch = layout.tape.pitch_mm(), half = M / 2.0;
  const int span_a = A.offset.back() + 1;
  // A's tape frame (modules -> image) from all its glyphs.
  cv::Matx33d tape_to_image;
  {
    std::vector<cv::Point2f> src, dst;
    for (std::size_t k = 0; k < A.glyph.size(); ++k) add_glyph_corners(glyphs[static_cast<std::size_t>(A.glyph[k])], A.offset[k], t, src, dst);
    if (!fit_homography(src.data(), dst.data(), src.size(), tape_to_image, 2)) return std::nullopt;
  }
  const cv::Matx33d image_to_tape = tape_to_image.inv();
  // B: the chain off A's centre line (every glyph a glyph's width or more)
  // with the most glyphs read, and its glyph nearest A.
  struct Other {
    int b = -1, near_k = -1, reads = 0, a_offset = 0;
    double along_mm = 0, left_mm = 0, d_mm = 1e300;
  } best;
  for (std::size_t c = 0; c < chains.size(); ++c) {
    const Chain& B = chains[c];
    if (c == a || B.glyph.size() < 3) continue;
    int reads = 0;
    for (int g : B.glyph) reads += glyphs[static_cast<std::size_t>(g)].confidence >= o.min_confidence;
    if (reads <= best.reads) continue;
    Other cand;
    bool off_line = true;
    for (std::size_t k = 0; k < B.glyph.size(); ++k) {
      const cv::Point2d c0 = glyphs[static_cast<std::size_t>(B.glyph[k])].centre;
      const cv::Point2d q = apply_homography(image_to_tape, c0.x, c0.y);
      const int off = std::clamp(static_cast<int>(std::lround((q.x - half) / P)), 0, span_a - 1);
      const double along = (q.x - half - off * P) * m, left = (half - q.y) * m;
      off_line = off_line && std::abs(left) >= layout.tape.glyph_mm();  // a glyph's width off A's line: beside it, not on it (at a fork the branch's first glyphs are that close)
      const double d = std::hypot(along, left);
      if (d < cand.d_mm) cand = {static_cast<int>(c), static_cast<int>(k), reads, off, along, left, d};
    }
    if (!off_line || cand.d_mm > places.radius_mm()) continue;  // the index knows other tapes only that far (context_radius_pitches)
    best = cand;
  }
  if (best.b < 0) return std::nullopt;
  const Chain& B = chains[static_cast<std::size_t>(best.b)];
  const int span_b = B.offset.back() + 1;
  const std::size_t near_k = static_cast<std::size_t>(best.near_k);
  // B's glyph farthest along B from the near one: checks B's direction and length.
  const std::size_t far_k = near_k < B.glyph.size() / 2 ? B.glyph.size() - 1 : 0;
  const double D = best.d_mm;
  const double slack = 0.5 * pitch + 0.1 * D;
  TapeContext ctx;
  ctx.b = best.b;
  std::vector<cv::Point2d> img, floor;
  // Placements by the glyph at A's offset nearest B: only those with
  // another tape within the radius (PlaceIndex::beside) can be one.
  for (const auto& [ri, idx] : places.beside())
    for (int dir = 0; dir < (A.oriented ? 1 : 2); ++dir) {
      const gen::RouteLayout& rl = layout.routes[static_cast<std::size_t>(ri)];
      const bool rev = dir == 1;
      const double sign = rev ? -1 : 1;
      const auto p_near = static_cast<std::uint64_t>(rev ? span_a - 1 - best.a_offset : best.a_offset);
      if (idx < rl.first_index + p_near) continue;
      const std::uint64_t first = idx - p_near;
      if (first + static_cast<std::uint64_t>(span_a) > rl.first_index + rl.count) continue;
      auto index_at = [&](int offset) { return first + static_cast<std::uint64_t>(rev ? span_a - 1 - offset : offset); };
      // Step 1: a glyph off this one's line about as far as B is.
      if (places.other_tape_mm(ri, idx) > D + slack) continue;
      // Step 2: a printed glyph about where B's nearest glyph would be.
      const gen::Pose2& origin = *places.pose(ri, idx);
      const cv::Point2d approx = from_pose(origin, best.along_mm, best.left_mm, sign);
      int rb = -1;
      std::uint64_t jb = 0;
      if (!places.nearest(approx.x, approx.y, slack, rb, jb)) continue;
      // Step 3: A's corners at this placement -> the image -> floor
      // homography (floor relative to that glyph, for conditioning).
      img.clear();
      floor.clear();
      for (std::size_t k = 0; k < A.glyph.size(); ++k) {
        const GlyphRead& g = glyphs[static_cast<std::size_t>(A.glyph[k])];
        const std::uint64_t index = index_at(A.offset[k]);
        if (rl.is_omitted(index)) continue;
        const gen::Pose2& p = *places.pose(ri, index);
        for (int c = 0; c < 4; ++c) {
          const int ci = rev ? (c + 2) % 4 : c;
          const cv::Point2d f = from_pose(p, (kUnitSquare[c][0] * 2 * half - half) * m, (half - kUnitSquare[c][1] * 2 * half) * m, 1);
          floor.emplace_back(f.x - origin.x_mm, f.y - origin.y_mm);
          img.push_back(g.corners[static_cast<std::size_t>(ci)]);
        }
      }
      cv::Matx33d image_to_floor;
      if (img.size() < 8 || !fit_homography(img.data(), floor.data(), img.size(), image_to_floor, 0)) continue;
      auto to_floor = [&](const cv::Point2d& ip) {
        const cv::Point2d f = apply_homography(image_to_floor, ip.x, ip.y);
        return cv::Point2d(f.x + origin.x_mm, f.y + origin.y_mm);
      };
      // B's glyph nearest A on the layout's glyph there: any point of a
      // tape's centre line lies within half a pitch of one. Where the
      // extrapolation from A's strip errs along B (lens distortion, A's
      // perspective across the strip) the true glyph may be a neighbour:
      // those placements are tried too, and the bits decide.
      const double on_line = 0.5 * pitch;
      const GlyphRead& gn = glyphs[static_cast<std::size_t>(B.glyph[near_k])];
      const cv::Point2d fn = to_floor(gn.centre);
      if (!places.nearest(fn.x, fn.y, on_line, rb, jb)) continue;
      if (rb == ri && jb >= first && jb < first + static_cast<std::uint64_t>(span_a)) continue;  // A itself
      // B's column axis along its route there, or against it.
      const gen::Pose2& pb = *places.pose(rb, jb);
      const cv::Point2d axis = to_floor(gn.corners[1]) - to_floor(gn.corners[0]);
      const double cosang = (axis.x * std::cos(pb.heading_rad) + axis.y * std::sin(pb.heading_rad)) / (cv::norm(axis) + 1e-12);
      if (std::abs(cosang) < 0.7) continue;
      const bool rev_b = cosang < 0;
      if (rev_b && B.oriented) continue;  // its E glyphs say it runs the route's way
      // B's farthest glyph on the same route, about where B's offsets put it.
      const int qn = B.offset[near_k], qf = B.offset[far_k];
      const cv::Point2d ff = to_floor(glyphs[static_cast<std::size_t>(B.glyph[far_k])].centre);
      int rf = -1;
      std::uint64_t jf = 0;
      if (!places.nearest(ff.x, ff.y, on_line, rf, jf) || rf != rb) continue;
      const std::int64_t jf_expected = static_cast<std::int64_t>(jb) + (rev_b ? qn - qf : qf - qn);
      if (std::abs(static_cast<std::int64_t>(jf) - jf_expected) > 1 + span_b / 8) continue;
      const gen::RouteLayout& rlb = layout.routes[static_cast<std::size_t>(rb)];
      for (int delta = -1; delta <= 1; ++delta) {
        // B's offset q at index jb + delta + (q - qn), or - (q - qn) read against the route.
        const std::int64_t lowest = static_cast<std::int64_t>(jb) + delta - (rev_b ? span_b - 1 - qn : qn);
        if (lowest < static_cast<std::int64_t>(rlb.first_index) ||
            static_cast<std::uint64_t>(lowest) + static_cast<std::uint64_t>(span_b) > rlb.first_index + rlb.count)
          continue;
        ctx.placements.push_back({ri, first, rev, rb, static_cast<std::uint64_t>(lowest), rev_b});
      }
      if (static_cast<int>(ctx.placements.size()) > o.context_max_placements) return std::nullopt;
    }
  if (ctx.placements.empty()) return std::nullopt;
  // A a cell or more either side of each placement found, B where it was.
  // Where B's many glyphs pin B, A's glyphs alone tell A's placements
  // apart, and the acceptance rule's bound holds only over the placements
  // tried: A's extrapolation across the gap errs by a pitch along A as it
  // does along B, and where steps 1-3 left A's true placement out, a
  // neighbour of it disagreeing in one or two of A's few glyphs was the
  // best placement and fixed (a head hard-suite frame at the fork: A 7
  // glyphs placed a cell short, 1.9 mm off, with 2 of them 'corrected';
  // docs/DECISIONS.md, 'A chain beside another tape: its neighbours along it tried').
  if (o.context_shift_a > 0) {
    const std::size_t found = ctx.placements.size();
    for (std::size_t i = 0; i < found; ++i)
      for (int shift = -o.context_shift_a; shift <= o.context_shift_a; ++shift) {
        if (shift == 0) continue;
        ContextPlacement q = ctx.placements[i];
        const gen::RouteLayout& rl = layout.routes[static_cast<std::size_t>(q.route)];
        const std::int64_t first = static_cast<std::int64_t>(q.first) + shift;
        if (first < static_cast<std::int64_t>(rl.first_index) || first + span_a > static_cast<std::int64_t>(rl.first_index + rl.count)) continue;
        q.first = static_cast<std::uint64_t>(first);
        if (q.route_b == q.route && q.first < q.first_b + static_cast<std::uint64_t>(span_b) && q.first_b < q.first + static_cast<std::uint64_t>(span_a)) continue;  // on B
        if (std::find(ctx.placements.begin(), ctx.placements.end(), q) == ctx.placements.end()) ctx.placements.push_back(q);
      }
    if (static_cast<int>(ctx.placements.size()) > o.context_max_placements) return std::nullopt;
  }
  return ctx;
}

}  // namespace guidepath::decode
