// Stage 3 without a prior: every chain matched under one per-frame budget,
// and pieces of one tape joined across a gap too long for the chain fill
// (chain_fill.cc stops after fill_max_misses empty cells).
//
// At a declared crossing gen leaves out the lower tape's glyphs under the
// upper one (SPEC §2, docs/DECISIONS.md): a camera on the lower route sees
// its tape, a band's width or more of blank cells, then the same tape going
// on. A cable, a shadow or a foot across the tape does the same. The pieces
// are separate chains, each perhaps too short for the acceptance rule, while
// together they hold enough glyphs.
//
// A second chain B continues chain A when the homography of A's glyphs near
// its end (tape modules -> image) puts B's glyphs beyond that end, on A's
// centre line (within join_max_lateral modules) and aligned with A's column
// axis, at about A's predicted glyph size; or, where that homography runs
// off a bend, the bent strip through A's glyphs there does
// (join_bent_strip). Extrapolated over a gap the
// prediction of which cell B starts in may be off by a cell, so the join is
// a set of hypotheses: B's offset 0 at delta0 + r, |r| <= radius, plus A
// alone. B's glyphs predict the gap too, from its side: the placements both
// estimates allow are tried, or where they allow none in common, those
// either allows. A join is taken only when exactly one hypothesis with B is
// accepted, and the shorter piece lies about where the layout's floor
// geometry, through the longer piece's corners, puts it
// (join_fits_layout); else A stands alone.
//
// The budget: every chain in view is a unit (a chain with a continuation is
// one unit of several hypotheses), and the acceptance rule's limits are
// split equally between the units whose hypotheses' shape allows a fix at
// all (WindowMatcher::can_accept: an n-window with at most
// max_window_erasures erasures, and enough glyphs read to pass the
// foreign-tape limit), and within a unit between those hypotheses
// (WindowMatcher::match(..., share)). The shares are fixed before any bit is
// compared, so the union bound over everything the frame tried stays within
// max_wrong_fix and max_foreign_match: the bound holds for the frame, not
// for each tape in it. A chain that no hypothesis could fix, with another
// tape in view, is a unit of one hypothesis: the chain beside that tape
// (tape_context.cc), its placements found from positions alone; a chain
// whose only hypotheses are joins has that one as well, under the same
// share (context_beside_joins), taken where no join is.
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <optional>
#include <set>

#include "common/homography.h"
#include "decode/stages.h"

namespace guidepath::decode {

namespace {

struct Candidate {
  int b = -1;
  bool b_reversed = false;  // B's offsets run against A's
  int delta0 = 0;           // A-offset of B's offset 0 (estimated)
  int radius = 0;
  // The estimate made from B's side: the A-offset of B's offset 0 as B's
  // glyphs predict A's, give or take from_b_radius.
  std::optional<int> from_b;
  int from_b_radius = 0;
  // The placements tried: delta0 - radius .. delta0 + radius, and where
  // B's side estimated too, the placements both ranges hold (each is meant
  // to hold the true one), or where they hold none in common (one of them
  // is off), every placement from either's first to the other's last.
  std::pair<int, int> range() const {
    const int alo = delta0 - radius, ahi = delta0 + radius;
    if (!from_b) return {alo, ahi};
    const int blo = *from_b - from_b_radius, bhi = *from_b + from_b_radius;
    if (std::max(alo, blo) <= std::min(ahi, bhi)) return {std::max(alo, blo), std::min(ahi, bhi)};
    return {std::min(alo, blo), std::max(ahi, bhi)};
  }
};

// Chain a's tape frame (modules along and across -> image): fitted to all
// its glyphs, which says where another chain lies, and to those within
// join_fit_pitches of an end, which predict across a gap there (a curved
// tape is a homography only locally). Each fitted once per chain and only
// when another chain is looked for there (most frames hold one chain); a
// fit over fewer than two glyphs fails (nullptr).
class TapeFrame {
 public:
  TapeFrame(const std::vector<GlyphRead>& glyphs, const Chain& a, const GlyphTemplate& t, const DecodeOptions& o)
      : lo(a.offset.front()), hi(a.offset.back()), glyphs_(glyphs), a_(a), t_(t), fit_pitches_(o.join_fit_pitches) {}
  // Image -> tape, all glyphs.
  const cv::Matx33d* inv_all() const {
    Fit& f = fits_[0];
    if (!f.tried) {
      f.tried = true;
      f.ok = fit(lo, hi, f.H);
      if (f.ok) f.H = f.H.inv();
    }
    return f.ok ? &f.H : nullptr;
  }
  // Tape -> image near the high (or low) end.
  const cv::Matx33d* end(bool high) const {
    Fit& f = fits_[high ? 2 : 1];
    if (!f.tried) {
      f.tried = true;
      f.ok = high ? fit(hi - fit_pitches_, hi, f.H) : fit(lo, lo + fit_pitches_, f.H);
    }
    return f.ok ? &f.H : nullptr;
  }
  // Tape -> image near the high (or low) end as a bent strip (tape_arc.cc),
  // over the glyphs within twice join_fit_pitches of it: a curve's
  // curvature needs a longer stretch than its tangent.
  const TapeArcMap* arc_end(bool high) const {
    ArcFit& f = arcs_[high ? 1 : 0];
    if (!f.tried) {
      f.tried = true;
      std::vector<cv::Point2f> src, dst;
      const int reach = 2 * fit_pitches_;
      for (std::size_t k = 0; k < a_.glyph.size(); ++k) {
        if (high ? a_.offset[k] < hi - reach : a_.offset[k] > lo + reach) continue;
        add_glyph_corners(glyphs_[static_cast<std::size_t>(a_.glyph[k])], a_.offset[k], t_, src, dst);
      }
      f.ok = src.size() >= 16 && fit_tape_arc(src.data(), dst.data(), src.size(), f.map);
    }
    return f.ok ? &f.map : nullptr;
  }
  int lo, hi;  // a's first and last offsets

 private:
  bool fit(int lo_off, int hi_off, cv::Matx33d& H) const {
    std::vector<cv::Point2f> src, dst;
    for (std::size_t k = 0; k < a_.glyph.size(); ++k) {
      if (a_.offset[k] < lo_off || a_.offset[k] > hi_off) continue;
      add_glyph_corners(glyphs_[static_cast<std::size_t>(a_.glyph[k])], a_.offset[k], t_, src, dst);
    }
    if (src.size() < 8) return false;
    return fit_homography(src.data(), dst.data(), src.size(), H);
  }
  struct Fit {
    bool tried = false, ok = false;
    cv::Matx33d H;
  };
  const std::vector<GlyphRead>& glyphs_;
  const Chain& a_;
  const GlyphTemplate& t_;
  int fit_pitches_;
  mutable std::array<Fit, 3> fits_;  // all glyphs (inverted), low end, high end
  struct ArcFit {
    bool tried = false, ok = false;
    TapeArcMap map;
  };
  mutable std::array<ArcFit, 2> arcs_;  // low end, high end
};

// The tape point (modules along, across) whose image under `arc` is
// `image`, by Gauss-Newton from the nearest of the cell centres `from` ..
// `to` (numeric Jacobian; the map is smooth and near-affine over a cell).
std::optional<cv::Point2d> tape_point_on_arc(const TapeArcMap& arc, const cv::Point2d& image, int from, int to, const GlyphTemplate& t) {
  const int M = t.modules, P = t.pitch_modules;
  double best = 1e300;
  cv::Point2d x(0, 0);
  for (int p = std::min(from, to); p <= std::max(from, to); ++p) {
    const cv::Point2d c = arc.image_of(p * P + M / 2.0, M / 2.0);
    const double d = cv::norm(c - image);
    if (std::isfinite(d) && d < best) {
      best = d;
      x = {p * P + M / 2.0, M / 2.0};
    }
  }
  if (best >= 1e300) return std::nullopt;
  for (int it = 0; it < 6; ++it) {
    const cv::Point2d f = arc.image_of(x.x, x.y), fx = arc.image_of(x.x + 0.01, x.y), fy = arc.image_of(x.x, x.y + 0.01);
    const cv::Matx22d J((fx.x - f.x) / 0.01, (fy.x - f.x) / 0.01, (fx.y - f.y) / 0.01, (fy.y - f.y) / 0.01);
    const double det = J(0, 0) * J(1, 1) - J(0, 1) * J(1, 0);
    if (!std::isfinite(det) || std::abs(det) < 1e-12) return std::nullopt;
    const cv::Vec2d step = J.inv() * cv::Vec2d(image.x - f.x, image.y - f.y);
    x += cv::Point2d(step[0], step[1]);
    if (std::hypot(step[0], step[1]) < 1e-4) break;
  }
  if (cv::norm(arc.image_of(x.x, x.y) - image) > 0.5) return std::nullopt;
  return x;
}

// Where chain b lies in chain a's tape frame, if it continues a beyond one end.
std::optional<Candidate> continuation(const std::vector<GlyphRead>& glyphs, const TapeFrame& fa, const Chain& b, int bi, const GlyphTemplate& t,
                                      const DecodeOptions& o) {
  const int M = t.modules, P = t.pitch_modules;
  const int a_lo = fa.lo, a_hi = fa.hi;
  const cv::Matx33d* inv_all_p = fa.inv_all();
  if (!inv_all_p) return std::nullopt;
  const cv::Matx33d& inv_all = *inv_all_p;
  auto cell_of = [&](const cv::Matx33d& inv, const cv::Point2d& c) {
    const cv::Point2d q = apply_homography(inv, c.x, c.y);
    return cv::Point2d((q.x - M / 2.0) / P, q.y - M / 2.0);  // (offset in pitches, lateral in modules)
  };
  const double first = cell_of(inv_all, glyphs[static_cast<std::size_t>(b.glyph.front())].centre).x;
  const double last = cell_of(inv_all, glyphs[static_cast<std::size_t>(b.glyph.back())].centre).x;
  const bool beyond_hi = std::min(first, last) > a_hi + 0.5, beyond_lo = std::max(first, last) < a_lo - 0.5;
  if (beyond_hi == beyond_lo) return std::nullopt;  // overlapping A's span (another tape) or degenerate
  // A's glyphs near that end predict the gap.
  const cv::Matx33d* H_end = fa.end(beyond_hi);
  if (!H_end) return std::nullopt;
  const cv::Matx33d& H = *H_end;
  const cv::Matx33d inv = H.inv();
  // B's glyph nearest A.
  // B runs against A where its offsets fall in A's frame (on either side:
  // until 2026-12-22 a B before A's start was taken the other way round,
  // and its far glyph for its near one, so a pair could be joined only
  // from the chain beyond whose last glyph the other lies).
  const bool b_reversed = first > last;
  const std::size_t near_k = beyond_hi != b_reversed ? 0 : b.glyph.size() - 1;
  const GlyphRead& gn = glyphs[static_cast<std::size_t>(b.glyph[near_k])];
  // B's near glyph in A's tape frame near that end: its cell (in pitches)
  // and how far off A's centre line (modules), and whether it lies there as
  // a glyph of that cell would, aligned with the column axis and about the
  // predicted size. First by A's end homography; where that fails, by the
  // bent strip through A's glyphs there (tape_arc.cc): over a gap on a
  // curve the homography runs off the bend (a forward hard view, 6 cells
  // across an occluder on a 1 m bend: 9.5 modules off the centre line).
  auto fits = [&](const cv::Point2d& cell, const auto& image_of) -> bool {
    if (std::abs(cell.y) > o.join_max_lateral) return false;
    const double gap = beyond_hi ? cell.x - a_hi : a_lo - cell.x;
    if (gap > o.join_max_gap) return false;
    const int p = static_cast<int>(std::lround(cell.x));
    const cv::Point2d q0 = image_of(p * P, 0), q1 = image_of(p * P + M, 0), q3 = image_of(p * P, M);
    const cv::Point2d axis = q1 - q0, b_axis = gn.corners[1] - gn.corners[0];
    const double cosang = axis.dot(b_axis) / (cv::norm(axis) * cv::norm(b_axis) + 1e-12);
    if (!(std::abs(cosang) >= 0.9) || (cosang < 0) != b_reversed) return false;
    const double module_px = 0.5 * (cv::norm(axis) + cv::norm(q3 - q0)) / M;
    return std::abs(gn.module_px - module_px) <= 0.35 * module_px;
  };
  cv::Point2d cell = cell_of(inv, gn.centre);
  if (!fits(cell, [&](double x, double y) { return apply_homography(H, x, y); })) {
    const TapeArcMap* arc = o.join_bent_strip ? fa.arc_end(beyond_hi) : nullptr;
    if (!arc) return std::nullopt;
    const int from = beyond_hi ? a_hi + 1 : a_lo - 1, to = beyond_hi ? a_hi + o.join_max_gap : a_lo - o.join_max_gap;
    const auto x = tape_point_on_arc(*arc, gn.centre, from, to, t);
    if (!x) return std::nullopt;
    cell = cv::Point2d((x->x - M / 2.0) / P, x->y - M / 2.0);
    if (!fits(cell, [&](double u, double v) { return arc->image_of(u, v); })) return std::nullopt;
  }
  const int p = static_cast<int>(std::lround(cell.x));
  const double gap = beyond_hi ? cell.x - a_hi : a_lo - cell.x;
  Candidate c;
  c.b = bi;
  c.b_reversed = b_reversed;
  const int qn = b.offset[near_k];
  c.delta0 = b_reversed ? p + qn : p - qn;
  // Measured on the forward suites: over gaps up to 25 cells the predicted
  // cell was the right one in every join accepted; its neighbours are tried
  // too where the estimate falls between cells or the gap is longer.
  c.radius = std::abs(cell.x - p) > 0.3 || gap > 25 ? o.join_uncertain_radius : 0;
  return c;
}

// A and B merged with B's offset 0 at A-offset delta; offsets from 0.
Chain merged(const Chain& a, const Chain& b, bool b_reversed, int delta) {
  std::vector<std::pair<int, int>> all;  // (A-offset, glyph)
  for (std::size_t k = 0; k < a.glyph.size(); ++k) all.emplace_back(a.offset[k], a.glyph[k]);
  for (std::size_t k = 0; k < b.glyph.size(); ++k) all.emplace_back(b_reversed ? delta - b.offset[k] : delta + b.offset[k], b.glyph[k]);
  std::sort(all.begin(), all.end());
  Chain m;
  for (std::size_t k = 0; k < all.size(); ++k) {
    if (k > 0 && all[k].first == all[k - 1].first) return Chain{};  // overlapping cells: not this delta
    m.offset.push_back(all[k].first - all.front().first);
    m.glyph.push_back(all[k].second);
  }
  m.oriented = a.oriented || (b.oriented && !b_reversed);
  return m;
}

// Whether the join of B into A that the bits accepted at `match` lies
// where the layout puts it. The floor under the tape is a plane, so the
// homography from the floor (the layout's glyph corners at the accepted
// position, bends and all) to the image, fitted to the longer piece's
// glyphs, holds across the gap: the shorter piece's glyph nearest the
// longer must show within join_layout_max_pitches of a pitch (at its own
// module size) of where the fit maps its cell, and each next glyph of it
// within join_layout_max_step_pitches of where the one before showed, less
// where that one was predicted (a homography of the raw image leaves the
// lens' distortion, which grows with the distance but slowly from one cell
// to the next; a misplaced glyph jumps by a pitch).
// The placement comes from an extrapolation (A's end homography, or the
// bent strip), and where that misses the true cell a short B can agree
// with the bits by chance (4 glyphs within one error: 5 in 16) and its
// corners, a pitch off, pull the position (a forward moderate view: 11 mm,
// its nearest glyph 0.9 pitch off); a far piece can hold a glyph read a
// cell off within it (another: its 2nd glyph 0.79 pitch from its 1st's
// residual, the fix 12.5 mm off). The limits are no sharp line: a right
// join on the distorted head, 6 cells across an occluder, shows its
// nearest glyph 0.5 pitch off. The test only refuses, so the frame's
// budget holds; where it cannot be made (a piece cut by the border, too
// few corners) the join stands as the bits took it.
bool join_fits_layout(const std::vector<GlyphRead>& glyphs, const Chain& merged_chain, const std::vector<int>& b_glyphs, bool b_reversed,
                      const WindowMatch& match, const gen::Layout& layout, const GlyphTemplate& t, const DecodeOptions& o) {
  if (match.route < 0) return true;
  const gen::RouteLayout& route = layout.routes[static_cast<std::size_t>(match.route)];
  const int span = merged_chain.offset.back() + 1;
  // Each piece's glyphs with their corners on the floor (as the position's
  // fit takes them: Decoder::chain_geometry) and in the image (a B that
  // runs against A still has its corners in its own order, turned only
  // once the join is taken).
  struct Placed {
    std::array<cv::Point2d, 4> floor, image;
    double module_px;
    int offset;
  };
  std::array<std::vector<Placed>, 2> piece;  // A's, B's
  for (std::size_t k = 0; k < merged_chain.glyph.size(); ++k) {
    const int gi = merged_chain.glyph[k];
    const GlyphRead& g = glyphs[static_cast<std::size_t>(gi)];
    const int p = match.reversed ? span - 1 - merged_chain.offset[k] : merged_chain.offset[k];
    const std::uint64_t index = match.first_index + static_cast<std::uint64_t>(p);
    // A sampled cell's corners are its prediction aligned to its grid: kept
    // where read surely enough to count.
    if (route.is_omitted(index) || g.clipped || (g.sampled && g.confidence < o.min_confidence)) continue;
    const bool in_b = std::find(b_glyphs.begin(), b_glyphs.end(), gi) != b_glyphs.end();
    Placed f{};
    f.module_px = g.module_px;
    f.offset = merged_chain.offset[k];
    f.floor = glyph_floor_corners(layout, route, index, t.modules);
    for (int c = 0; c < 4; ++c) {
      const int ci = ((match.reversed ? c + 2 : c) + (in_b && b_reversed ? 2 : 0)) % 4;
      f.image[static_cast<std::size_t>(c)] = g.corners[static_cast<std::size_t>(ci)];
    }
    piece[in_b ? 1 : 0].push_back(f);
  }
  const bool b_longer = piece[1].size() > piece[0].size();
  const std::vector<Placed>& ref = piece[b_longer ? 1 : 0];
  std::vector<Placed>& test = piece[b_longer ? 0 : 1];
  if (test.empty() || ref.size() < 2) return true;
  std::vector<cv::Point2d> floor, image;
  double mx = 0, my = 0;
  for (const Placed& f : ref)
    for (int c = 0; c < 4; ++c) {
      floor.push_back(f.floor[static_cast<std::size_t>(c)]);
      image.push_back(f.image[static_cast<std::size_t>(c)]);
      mx += f.floor[static_cast<std::size_t>(c)].x / (4.0 * static_cast<double>(ref.size()));
      my += f.floor[static_cast<std::size_t>(c)].y / (4.0 * static_cast<double>(ref.size()));
    }
  for (auto& q : floor) q -= cv::Point2d(mx, my);
  cv::Matx33d G;
  if (!fit_homography(floor.data(), image.data(), floor.size(), G)) return true;
  // The test piece's glyphs from the reference piece outwards.
  const int ref_lo = std::min_element(ref.begin(), ref.end(), [](const Placed& x, const Placed& y) { return x.offset < y.offset; })->offset;
  const int ref_hi = std::max_element(ref.begin(), ref.end(), [](const Placed& x, const Placed& y) { return x.offset < y.offset; })->offset;
  const auto cells_off = [&](const Placed& x) { return x.offset > ref_hi ? x.offset - ref_hi : ref_lo - x.offset; };
  std::sort(test.begin(), test.end(), [&](const Placed& x, const Placed& y) { return cells_off(x) < cells_off(y); });
  cv::Point2d before(0, 0);  // the residual (shown less predicted) of the glyph before
  for (std::size_t i = 0; i < test.size(); ++i) {
    const Placed& f = test[i];
    cv::Point2d predicted(0, 0), seen(0, 0);
    for (int c = 0; c < 4; ++c) {
      const cv::Point2d q = f.floor[static_cast<std::size_t>(c)] - cv::Point2d(mx, my);
      const cv::Vec3d v = G * cv::Vec3d(q.x, q.y, 1);
      if (!(v[2] > 0)) return false;
      predicted += 0.25 * cv::Point2d(v[0] / v[2], v[1] / v[2]);
      seen += 0.25 * f.image[static_cast<std::size_t>(c)];
    }
    const cv::Point2d residual = seen - predicted;
    const double pitch_px = t.pitch_modules * f.module_px;
    if (i == 0 ? !(cv::norm(residual) <= o.join_layout_max_pitches * pitch_px) : !(cv::norm(residual - before) <= o.join_layout_max_step_pitches * pitch_px))
      return false;
    before = residual;
  }
  return true;
}

}  // namespace

std::vector<WindowMatch> match_chains(std::vector<GlyphRead>& glyphs, std::vector<Chain>& chains, const GlyphTemplate& t, const WindowMatcher& matcher,
                                      const DecodeOptions& o, const PlaceIndex* places) {
  // Units: each chain, or a chain with its continuation (the pair's
  // hypotheses: B at each placement, and A alone). B stays a unit of its own.
  struct Unit {
    std::size_t a = 0;
    std::optional<Candidate> join;
    std::vector<Chain> hypotheses;  // those whose shape allows a fix at all
    int placements = 0;             // the first `placements` hypotheses hold B
    std::optional<TapeContext> context;  // where no hypothesis could fix A: A beside another tape (tape_context.cc)
    bool live() const { return !hypotheses.empty() || context.has_value(); }
  };
  std::vector<Unit> units;
  std::set<std::pair<std::size_t, std::size_t>> paired;
  for (std::size_t ai = 0; ai < chains.size(); ++ai) {
    Unit u;
    u.a = ai;
    // A far piece the fill found for this chain (far_piece.cc): joined
    // where it was read, or a cell either side.
    for (std::size_t bi = 0; o.join_chains && chains[ai].tag >= 0 && bi < chains.size(); ++bi)
      if (bi != ai && chains[bi].far_piece_of == chains[ai].tag && !paired.count({std::min(ai, bi), std::max(ai, bi)})) {
        Candidate c;
        c.b = static_cast<int>(bi);
        c.delta0 = chains[bi].far_piece_at;
        c.radius = o.far_piece_radius;
        u.join = c;
      }
    if (!u.join && o.join_chains && chains[ai].glyph.size() >= 2) {
      const TapeFrame fa(glyphs, chains[ai], t, o);
      for (std::size_t bi = 0; bi < chains.size(); ++bi) {
        if (bi == ai || chains[bi].glyph.size() < 3) continue;
        if (paired.count({std::min(ai, bi), std::max(ai, bi)})) continue;  // joined from B's side
        const Chain& b = chains[bi];
        const auto c = continuation(glyphs, fa, b, static_cast<int>(bi), t, o);
        if (!c) continue;
        if (chains[ai].oriented && b.oriented && c->b_reversed) continue;  // their E glyphs disagree
        if (!u.join || b.glyph.size() > chains[static_cast<std::size_t>(u.join->b)].glyph.size()) u.join = c;
      }
      // The gap predicted from B's side too: across an occluder one piece's
      // glyphs may place the other between cells where the other's place
      // it on one (a head hard view: from a 22-glyph piece three placements
      // of a 5-glyph one, each refused at a third of the unit's share; from
      // the 5, one, which the three include). The placements both estimates
      // allow are tried, under the same share.
      if (u.join && o.join_both_sides) {
        const TapeFrame fb(glyphs, chains[static_cast<std::size_t>(u.join->b)], t, o);
        const auto back = continuation(glyphs, fb, chains[ai], static_cast<int>(ai), t, o);
        if (back && back->b_reversed == u.join->b_reversed) {
          // B-offset = A-offset + back->delta0 (or back->delta0 - A-offset, reversed).
          u.join->from_b = u.join->b_reversed ? back->delta0 : -back->delta0;
          u.join->from_b_radius = back->radius;
        }
      }
    }
    if (u.join) {
      paired.insert({std::min<std::size_t>(ai, static_cast<std::size_t>(u.join->b)), std::max<std::size_t>(ai, static_cast<std::size_t>(u.join->b))});
      const Chain& b = chains[static_cast<std::size_t>(u.join->b)];
      const auto [d_lo, d_hi] = u.join->range();
      for (int d = d_lo; d <= d_hi; ++d) {
        Chain m = merged(chains[ai], b, u.join->b_reversed, d);
        if (!m.glyph.empty() && matcher.can_accept(glyphs, m)) u.hypotheses.push_back(std::move(m));
      }
      u.placements = static_cast<int>(u.hypotheses.size());
    }
    if (matcher.can_accept(glyphs, chains[ai])) u.hypotheses.push_back(chains[ai]);
    units.push_back(std::move(u));
  }
  // A chain that nothing above could fix, with another tape in view: its
  // placements beside that tape (decided by positions only, like the rest).
  if (places && o.tape_context && chains.size() >= 2)
    for (Unit& u : units) {
      // A chain with no hypothesis, or (context_beside_joins) only joins
      // (too short alone), is tried beside the other tape, under the unit's share.
      const bool beside = u.hypotheses.empty() || (o.context_beside_joins && u.placements == static_cast<int>(u.hypotheses.size()));
      if (!beside || chains[u.a].glyph.size() < 4) continue;
      auto ctx = tape_context(glyphs, chains, u.a, *places, matcher.layout(), t, o);
      if (ctx && matcher.can_accept_context(glyphs, chains[u.a], chains[static_cast<std::size_t>(ctx->b)], *ctx)) u.context = std::move(ctx);
    }
  // One budget per frame: the limits split equally between the units that
  // could give a fix, and within a unit between its hypotheses. Whether a
  // hypothesis could is decided by its shape alone (glyphs read, runs), so
  // the shares are fixed before any bit is compared and the union bound
  // over everything tried stays within max_wrong_fix and max_foreign_match.
  const int live = static_cast<int>(std::count_if(units.begin(), units.end(), [](const Unit& u) { return u.live(); }));
  std::vector<WindowMatch> out(chains.size());
  std::vector<char> gone(chains.size(), 0), changed(chains.size(), 0);
  for (Unit& u : units) {
    if (gone[u.a]) continue;  // joined to an earlier chain
    if (u.hypotheses.empty() && u.context) {
      out[u.a] = matcher.match_context(glyphs, chains[u.a], chains[static_cast<std::size_t>(u.context->b)], *u.context, 1.0 / live);
      if (!out[u.a].accepted) out[u.a].reason = matcher.match(glyphs, chains[u.a], 1.0).reason + "; " + out[u.a].reason;  // why not alone, then why not beside
      continue;
    }
    if (u.hypotheses.empty()) {
      out[u.a] = matcher.match(glyphs, chains[u.a], 1.0);  // refused by its shape at any share: the reason
      continue;
    }
    const double share = 1.0 / (live * static_cast<double>(u.hypotheses.size() + (u.context ? 1 : 0)));
    int accepted = 0, chosen = -1;
    std::vector<WindowMatch> wm(u.hypotheses.size());
    for (std::size_t h = 0; h < u.hypotheses.size(); ++h) {
      wm[h] = matcher.match(glyphs, u.hypotheses[h], share);
      if (wm[h].accepted && static_cast<int>(h) < u.placements) {
        ++accepted;
        chosen = static_cast<int>(h);
      }
    }
    const auto b = u.join ? static_cast<std::size_t>(u.join->b) : 0;
    if (accepted == 1 && o.join_layout_max_pitches > 0 &&
        !join_fits_layout(glyphs, u.hypotheses[static_cast<std::size_t>(chosen)], chains[b].glyph, u.join->b_reversed, wm[static_cast<std::size_t>(chosen)],
                          matcher.layout(), t, o))
      accepted = 0;  // B lies off the layout's tape there: A alone
    if (accepted == 1 && !gone[b] && !changed[b]) {
      // B's glyphs turned into the joined chain's frame (column axis along
      // increasing offsets), as chain_glyphs leaves every chain.
      if (u.join->b_reversed)
        for (int g : chains[b].glyph) {
          auto& c = glyphs[static_cast<std::size_t>(g)].corners;
          std::rotate(c.begin(), c.begin() + 2, c.end());
        }
      gone[b] = 1;
      changed[u.a] = 1;
      chains[u.a] = std::move(u.hypotheses[static_cast<std::size_t>(chosen)]);
      out[u.a] = wm[static_cast<std::size_t>(chosen)];
    } else {
      // No join: A beside the other tape (a chain with only joins,
      // context_beside_joins), else A alone.
      bool beside = false;
      if (u.context) {
        out[u.a] = matcher.match_context(glyphs, chains[u.a], chains[static_cast<std::size_t>(u.context->b)], *u.context, share);
        beside = out[u.a].accepted;
      }
      if (!beside && u.placements < static_cast<int>(u.hypotheses.size()))
        out[u.a] = wm.back();  // A alone
      else if (!beside)
        out[u.a] = matcher.match(glyphs, chains[u.a], 1.0);  // A alone refused by its shape: the reason
    }
  }
  std::vector<Chain> kept;
  std::vector<WindowMatch> kept_match;
  std::vector<int> renumbered(chains.size(), -1);
  for (std::size_t i = 0; i < chains.size(); ++i)
    if (!gone[i]) {
      renumbered[i] = static_cast<int>(kept.size());
      kept.push_back(std::move(chains[i]));
      kept_match.push_back(std::move(out[i]));
    }
  // The other tape of a match read beside it, in the chains kept (none where
  // a join changed it or took it into another chain: the match stands, on
  // its own glyphs' geometry).
  for (WindowMatch& m : kept_match)
    if (m.beside_chain >= 0) {
      const auto b = static_cast<std::size_t>(m.beside_chain);
      m.beside_chain = changed[b] ? -1 : renumbered[b];
    }
  chains = std::move(kept);
  return kept_match;
}

}  // namespace guidepath::decode
