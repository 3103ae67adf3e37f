// Stage 2b: glyphs the detector missed, read where the chain predicts them.
//
// The detector needs each glyph as one clean connected component; damage,
// wear scratches, dirt and shadows break or merge components, and an
// occluder splits the tape into pieces. But once a chain is known, the tape
// itself says where every other glyph must be: glyph p's corners lie at
// tape coordinates (p P + {0, M}, {0, M}) modules, and the homography of the
// nearest read glyphs maps them into the image (the thesis' neighbour
// prediction, DESIGN "ordering", carried through gaps and past the ends).
// At each predicted cell the 5 x 5 grid is aligned by the modules that every
// glyph shares (ink in both bits, paper in both) and then classified on the
// modules where the bits differ. A detected glyph found where the chain
// predicts one is adopted, so chains broken by an occluder are joined.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <opencv2/imgproc.hpp>

#include "common/homography.h"
#include "decode/stages.h"

namespace guidepath::decode {

namespace {

const auto& apply = apply_homography;

bool masked_at(std::uint32_t mask, int M, int r, int c) { return mask != 0 && r * M + c < 32 && ((mask >> (r * M + c)) & 1u) != 0; }

// The template's modules by role, and the 180-degree turned patterns (a
// glyph read against the chain's direction) that are not themselves a bit.
struct Roles {
  std::vector<std::pair<int, int>> common_ink, common_paper, differing;
  std::vector<std::vector<std::vector<bool>>> patterns;  // [0], [1]: the bits; then turned ones
  std::vector<int> pattern_bit;              // the bit each pattern reads as
  std::vector<std::uint32_t> scratch_masks;  // module r * M + c along one scratch line
  std::vector<std::uint32_t> edge_masks;     // the first or last j columns: beyond an occluder's edge across the glyph
  int differ = 1;
  // How many modules of each role `mask` leaves.
  struct Left {
    int ink = 0, paper = 0, differ = 0;
  };
  Left left_by(std::uint32_t mask, int M) const {
    Left n;
    for (const auto& [r, c] : common_ink) n.ink += !masked_at(mask, M, r, c);
    for (const auto& [r, c] : common_paper) n.paper += !masked_at(mask, M, r, c);
    for (const auto& [r, c] : differing) n.differ += !masked_at(mask, M, r, c);
    return n;
  }
  explicit Roles(const GlyphTemplate& t) {
    const int M = t.modules;
    for (int r = 0; r < M; ++r)
      for (int c = 0; c < M; ++c) {
        const bool a = t.inked(0, r, c), b = t.inked(1, r, c);
        if (a && b) common_ink.emplace_back(r, c);
        else if (!a && !b) common_paper.emplace_back(r, c);
        else differing.emplace_back(r, c);
      }
    differ = std::max(1, static_cast<int>(differing.size()));
    // Scratch lines (wear lifts the ink along a line across the tape, up
    // to about 30 degrees off square; render_view.cc draws them so): the
    // modules within 0.75 module of the line c = c0 + slope (r - centre),
    // c0 in half modules. Lines that leave fewer than 5 modules where the
    // bits differ would decide on too little.
    const double centre = 0.5 * (M - 1);
    for (int h = 0; M * M <= 32 && h <= 2 * (M - 1); ++h)
      for (const double slope : {-0.5, -0.25, 0.0, 0.25, 0.5}) {
        std::uint32_t m = 0;
        for (int r = 0; r < M; ++r)
          for (int c = 0; c < M; ++c)
            if (std::abs(c - (0.5 * h + slope * (r - centre))) <= 0.75) m |= 1u << (r * M + c);
        if (left_by(m, M).differ >= 5 && std::find(scratch_masks.begin(), scratch_masks.end(), m) == scratch_masks.end()) scratch_masks.push_back(m);
      }
    // An occluder lying across the tape hides the columns on one side of
    // its edge. Masks that leave at least 2 modules where the bits differ
    // (the image border's rule, fill_clipped_min_differ) and 4 shared ink
    // and 2 shared paper to level the grid.
    for (int j = 1; M * M <= 32 && j < M; ++j)
      for (const bool left : {true, false}) {
        std::uint32_t m = 0;
        for (int r = 0; r < M; ++r)
          for (int c = 0; c < M; ++c)
            if (left ? c < j : c >= M - j) m |= 1u << (r * M + c);
        const Left n = left_by(m, M);
        if (n.differ >= 2 && n.ink >= 4 && n.paper >= 2) edge_masks.push_back(m);
      }
    cell_patterns(t, patterns, pattern_bit);
    // The tape seen through a cell placed s modules along from a glyph's
    // own (2 <= s <= P - 2, beyond what the grid's alignment moves): the
    // last columns of glyph a, the gap's paper, the first columns of the
    // next glyph b, for each pair of bits. Between an H and the next glyph
    // (s = 4) that is H without its bar: H's shared modules but for three,
    // which classify allows, and every differing module H's.
    const int P = t.pitch_modules;
    for (int sh = 2; M <= 8 && sh <= P - 2; ++sh)
      for (int a = 0; a < 2; ++a)
        for (int b = 0; b < 2; ++b) {
          std::uint64_t ink = 0;  // bit r * M + c
          for (int r = 0; r < M; ++r)
            for (int c = 0; c < M; ++c) {
              const int u = c + sh;  // tape column from glyph a's first
              if (u < M ? t.inked(a, r, u) : u >= P && u - P < M && t.inked(b, r, u - P)) ink |= std::uint64_t{1} << (r * M + c);
            }
          if (std::find(straddles.begin(), straddles.end(), ink) == straddles.end()) straddles.push_back(ink);
        }
  }
  std::vector<std::uint64_t> straddles;  // the ink of cells 2 .. P - 2 modules along from a glyph's place
};


// The grey levels of the shared modules left by `mask`: ink and paper
// means, and how many of those modules lie on the wrong side of their
// middle. ok when at least 4 ink and 2 paper modules are left.
struct SharedLevels {
  bool ok = false;
  double ink = 0, paper = 0;
  int wrong = 0;
};

SharedLevels shared_levels(const double (&v)[8][8], const Roles& roles, int M, std::uint32_t mask) {
  SharedLevels out;
  int ni = 0, np = 0;
  for (const auto& [r, c] : roles.common_ink)
    if (!masked_at(mask, M, r, c)) {
      out.ink += v[r][c];
      ++ni;
    }
  for (const auto& [r, c] : roles.common_paper)
    if (!masked_at(mask, M, r, c)) {
      out.paper += v[r][c];
      ++np;
    }
  if (ni < 4 || np < 2) return out;
  out.ink /= ni;
  out.paper /= np;
  const double mid = 0.5 * (out.ink + out.paper);
  for (const auto& [r, c] : roles.common_ink) out.wrong += !masked_at(mask, M, r, c) && v[r][c] >= mid;
  for (const auto& [r, c] : roles.common_paper) out.wrong += !masked_at(mask, M, r, c) && v[r][c] <= mid;
  out.ok = true;
  return out;
}

// A cell's 5 x 5 samples classified with the modules of `mask` (bit
// r * M + c) left out: present when the shared modules left show at least
// min_contrast grey levels and all but a few (3 of all, 1 where a scratch
// is masked) lie on their side of the middle; confidence as detect_glyphs',
// the score gap over the modules left where the bits differ.
struct Classified {
  bool present = false, turned = false;
  int bit = 0;
  double confidence = 0, contrast = 0;
  int shared_wrong = 0;  // shared modules left on the wrong side of the middle
};

Classified classify(const double (&v)[8][8], const Roles& roles, int M, std::uint32_t mask, double min_contrast, bool bit_gap, bool straddle_check) {
  auto on = [&](int r, int c) { return !masked_at(mask, M, r, c); };
  Classified out;
  const SharedLevels sl = shared_levels(v, roles, M, mask);
  if (!sl.ok) return out;
  const double ink = sl.ink, paper = sl.paper;
  out.contrast = paper - ink;
  if (paper - ink < min_contrast) return out;  // blank tape, an occluder, floor
  // The shared modules on their side of the middle, but for a few (damaged
  // modules, a scratch): the bits are told apart on the other modules.
  if (sl.wrong > (mask ? 1 : 3)) return out;
  out.shared_wrong = sl.wrong;
  double score[8] = {};
  const std::size_t np_ = roles.patterns.size();
  int n_on = 0, differ_on = 0;
  double x[8][8];  // each module left: how ink-like, 0 (paper) to 1 (ink)
  for (int r = 0; r < M; ++r)
    for (int c = 0; c < M; ++c)
      if (on(r, c)) {
        ++n_on;
        differ_on += roles.patterns[0][static_cast<std::size_t>(r)][static_cast<std::size_t>(c)] != roles.patterns[1][static_cast<std::size_t>(r)][static_cast<std::size_t>(c)];
        x[r][c] = std::clamp((paper - v[r][c]) / (paper - ink), 0.0, 1.0);
      }
  for (std::size_t k = 0; k < np_; ++k) {
    score[k] = 0;
    for (int r = 0; r < M; ++r)
      for (int c = 0; c < M; ++c)
        if (on(r, c)) score[k] += std::abs(x[r][c] - (roles.patterns[k][static_cast<std::size_t>(r)][static_cast<std::size_t>(c)] ? 1.0 : 0.0));
  }
  std::size_t k1 = 0;
  for (std::size_t k = 1; k < np_; ++k)
    if (score[k] < score[k1]) k1 = k;
  double second = 1e9;
  for (std::size_t k = 0; k < np_; ++k)
    if (bit_gap ? roles.pattern_bit[k] != roles.pattern_bit[k1] : k != k1) second = std::min(second, score[k]);
  if (score[k1] > 0.25 * n_on) return out;
  // A cell that reads better as the tape between two glyphs than as one
  // (its prediction drifted by about half a pitch: past an occluder, from
  // a worn glyph's skewed outline) holds no glyph (Roles::straddles; a
  // head hard view read three cells so, 3-4 modules off the glyphs, each
  // a sure H, and a shorter chain adopted a longer one's glyphs a cell off
  // past them). A pattern's score, the sum over the modules left of
  // |x - ink|, is the sum of x plus (1 - 2 x) over its ink modules.
  if (straddle_check && !roles.straddles.empty()) {
    double y[64], all_paper = 0;
    std::uint64_t left = 0;
    for (int r = 0; r < M; ++r)
      for (int c = 0; c < M; ++c)
        if (on(r, c)) {
          all_paper += x[r][c];
          y[r * M + c] = 1 - 2 * x[r][c];
          left |= std::uint64_t{1} << (r * M + c);
        }
    for (const std::uint64_t pat : roles.straddles) {
      double sc = all_paper;
      for (std::uint64_t m = pat & left; m; m &= m - 1) sc += y[__builtin_ctzll(m)];
      if (sc < score[k1] - 1e-9) return out;  // a tie (the modules that tell them apart left out) keeps the read
    }
  }
  out.present = true;
  if (k1 >= 2) {
    // Turned against the chain: the cell holds a glyph but not one we can
    // read forwards. An erasure.
    out.turned = true;
  } else {
    out.bit = static_cast<int>(k1);
    out.confidence = std::clamp((second - score[k1]) / (mask ? std::max(1, differ_on) : roles.differ), 0.0, 1.0);
  }
  return out;
}

// The scratch line (Roles::scratch_masks) the shared modules support best:
// the line's shared ink lifted at least half-way to paper, at most one
// shared module left off its side of the middle; the fewest such, then the
// most lifted, then the narrowest. Chosen on the shared modules only, so
// the choice favours neither bit. 0 when no line fits.
std::uint32_t scratch_mask(const double (&v)[8][8], const Roles& roles, int M) {
  std::uint32_t best = 0;
  int best_wrong = 2, best_n = 0;
  double best_lift = 0.5;
  for (const std::uint32_t m : roles.scratch_masks) {
    const SharedLevels sl = shared_levels(v, roles, M, m);
    if (!sl.ok || sl.paper - sl.ink <= 0) continue;
    const double ink = sl.ink, paper = sl.paper;
    const int wrong = sl.wrong;
    double lifted = 0;
    int nl = 0;
    for (const auto& [r, c] : roles.common_ink)
      if (masked_at(m, M, r, c)) {
        lifted += std::clamp((paper - v[r][c]) / (paper - ink), 0.0, 1.0);
        ++nl;
      }
    if (nl == 0) continue;
    const double lift = lifted / nl;  // ink-ness of the line's shared ink: 0 lifted to paper
    const int n = __builtin_popcount(m);
    if (lift > 0.5) continue;
    if (wrong < best_wrong || (wrong == best_wrong && (lift < best_lift || (lift == best_lift && n < best_n)))) {
      best = m;
      best_wrong = wrong;
      best_lift = lift;
      best_n = n;
    }
  }
  return best;
}

// A chain's fill run on across an occluder onto the tape's far piece, a
// chain of its own: those end cells, cut. The near piece's fill reads on
// across the covered cells and onto the far piece, whose own fill read
// those cells too (another chain's reading of a cell is not adopted), so
// the two chains overlap and chain_join.cc, which joins a far piece that
// lies beyond a chain's end, cannot join them; extrapolated across the
// occluder the near piece's cells there are also off (a forward hard view:
// its cells 12, 14, 15 and 19 lay on the far piece's 0, 1, 2 and 5 and
// read three glyphs unsurely; a downward hard view over the loop, refused
// at 19 glyphs read, fixes once its pieces are joined: test
// Fill.OverrunOntoTheFarPieceCut). A chain's run of sampled cells at one
// end is cut from the first of them that lies on a longer chain's glyph
// (centres within half a pitch, about the same size, the same column
// axis); the join then places the far piece under the acceptance rule's
// budget. Only a shorter chain's end is cut: where the near piece held
// more glyphs, the far piece is the chain that overran (a forward hard
// view's 34-glyph chain, cut back to 22 where its cells lay on a 19-glyph
// chain reading every other cell of the same stretch, lost its fix).
// Decided by positions alone.
template <class Moved>
void cut_overruns(std::vector<GlyphRead>& glyphs, std::vector<Chain>& chains, const GlyphTemplate& t, Moved&& moved_to) {
  const int P = t.pitch_modules;
  // Whether glyph g of chain x lies on a glyph of a longer chain (of as
  // many glyphs, an earlier one).
  auto on_other = [&](std::size_t x, int g) {
    const GlyphRead& a = glyphs[static_cast<std::size_t>(g)];
    const cv::Point2d xa = a.corners[1] - a.corners[0];
    for (std::size_t y = 0; y < chains.size(); ++y) {
      if (y == x || chains[y].glyph.size() < chains[x].glyph.size() || (chains[y].glyph.size() == chains[x].glyph.size() && y > x)) continue;
      for (const int h : chains[y].glyph) {
        const GlyphRead& b = glyphs[static_cast<std::size_t>(h)];
        const cv::Point2d xb = b.corners[1] - b.corners[0];
        if (cv::norm(a.centre - b.centre) <= 0.5 * P * std::min(a.module_px, b.module_px) && std::max(a.module_px, b.module_px) <= 1.4 * std::min(a.module_px, b.module_px) &&
            xa.dot(xb) >= 0.9 * cv::norm(xa) * cv::norm(xb))
          return true;
      }
    }
    return false;
  };
  // The longest first: a chain is cut against chains that are cut already.
  std::vector<std::size_t> order(chains.size());
  for (std::size_t x = 0; x < order.size(); ++x) order[x] = x;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return chains[a].glyph.size() > chains[b].glyph.size(); });
  for (const std::size_t x : order) {
    Chain& c = chains[x];
    const int n = static_cast<int>(c.glyph.size());
    // The sampled runs at either end: [0, lo_run) and [n - hi_run, n).
    int lo_run = 0, hi_run = 0;
    while (lo_run < n && glyphs[static_cast<std::size_t>(c.glyph[static_cast<std::size_t>(lo_run)])].sampled) ++lo_run;
    while (hi_run < n - lo_run && glyphs[static_cast<std::size_t>(c.glyph[static_cast<std::size_t>(n - 1 - hi_run)])].sampled) ++hi_run;
    if (lo_run == n) continue;  // no detected glyph: no end to cut back to
    int keep_lo = 0, keep_hi = n;  // kept: [keep_lo, keep_hi)
    for (int k = n - hi_run; k < n; ++k)
      if (on_other(x, c.glyph[static_cast<std::size_t>(k)])) {
        keep_hi = k;
        break;
      }
    for (int k = lo_run - 1; k >= 0; --k)
      if (on_other(x, c.glyph[static_cast<std::size_t>(k)])) {
        keep_lo = k + 1;
        break;
      }
    if (keep_lo == 0 && keep_hi == n) continue;
    const int first = c.offset[static_cast<std::size_t>(keep_lo)];
    std::vector<int> g(c.glyph.begin() + keep_lo, c.glyph.begin() + keep_hi), off;
    for (int k = keep_lo; k < keep_hi; ++k) off.push_back(c.offset[static_cast<std::size_t>(k)] - first);
    c.glyph = std::move(g);
    c.offset = std::move(off);
    if (first != 0) moved_to(c.tag, -first);
  }
}

}  // namespace

// tape_chain.cc links two glyphs across a gap by the first one's own frame,
// which at 2 px modules, far ahead of a forward camera, misjudges the
// perspective: a gap of two missed glyphs taken for one, and everything past
// it read a cell off ("best position disagrees with 6 of 30 glyphs", the far
// six). Each gap is counted again by the homography of up to four glyphs on
// its near side (the larger glyphs, corners surer), or where those do not
// tell, of four on its far side, gaps taken from the near end on, so that
// each near-side fit stands on glyphs already placed. A count is
// changed only where the fit puts the far glyph within a third of a pitch
// of one cell and more than half a pitch from the linked one; the
// acceptance rule still checks every bit, so a miscount costs a fix, never
// gives a wrong one.
void recount_gaps(const std::vector<GlyphRead>& glyphs, Chain& ch, const GlyphTemplate& t, int fit_iterations, bool from_far_side) {
  const int M = t.modules, P = t.pitch_modules;
  const std::size_t n = ch.glyph.size();
  if (n < 3) return;
  auto glyph = [&](std::size_t k) -> const GlyphRead& { return glyphs[static_cast<std::size_t>(ch.glyph[k])]; };
  // The near end: the larger glyphs (-1: a glyph adopted by another chain).
  std::size_t lo = 0, hi = n - 1;
  while (lo < n && ch.glyph[lo] < 0) ++lo;
  while (hi > lo && ch.glyph[hi] < 0) --hi;
  if (hi <= lo) return;
  const bool near_low = glyph(lo).module_px >= glyph(hi).module_px;
  std::vector<cv::Point2f> src, dst;
  for (std::size_t step = 1; step < n; ++step) {
    // The gap between chain positions a (near side) and b (far side).
    const std::size_t a = near_low ? step - 1 : n - step, b = near_low ? step : n - 1 - step;
    const int jump = std::abs(ch.offset[b] - ch.offset[a]);
    if (jump < 2 || ch.glyph[a] < 0 || ch.glyph[b] < 0) continue;
    // The cell count from the glyphs on one side of the gap (near: a and
    // before it; far: b and beyond), predicting the other side's glyph:
    // the count when the fit puts that glyph within a third of a pitch of
    // one cell and more than half a pitch from the linked one.
    auto count_from = [&](bool from_near, int glyphs_used) -> int {
      src.clear();
      dst.clear();
      const std::size_t from = from_near ? a : b;
      const int away = (from_near == near_low) ? -1 : 1;  // chain index step away from the gap
      for (int m = 0, used = 0; used < glyphs_used; ++m) {
        const std::ptrdiff_t k = static_cast<std::ptrdiff_t>(from) + away * m;
        if (k < 0 || k >= static_cast<std::ptrdiff_t>(n)) break;
        if (ch.glyph[static_cast<std::size_t>(k)] < 0) continue;
        add_glyph_corners(glyph(static_cast<std::size_t>(k)), ch.offset[static_cast<std::size_t>(k)], t, src, dst);
        ++used;
      }
      cv::Matx33d H;
      if (src.size() < 8 || !fit_homography(src.data(), dst.data(), src.size(), H, fit_iterations)) return -1;
      // From the near side the far glyph lies dir cells on; from the far
      // side the near glyph lies dir cells back.
      const int dir = (near_low ? 1 : -1) * (from_near ? 1 : -1);
      const int base = ch.offset[from];
      auto centre_at = [&](int cells) { return apply(H, (base + dir * cells) * P + M / 2.0, M / 2.0); };
      const cv::Point2d target = glyph(from_near ? b : a).centre;
      int best = -1;
      double best_d = 1e9, linked_d = 1e9;
      for (int j = 1; j <= jump + 2; ++j) {
        const cv::Point2d c = centre_at(j), prev = centre_at(j - 1);
        const double pitch_px = cv::norm(c - prev);
        if (!(pitch_px > 1)) break;
        const double d = cv::norm(target - c) / pitch_px;
        if (d < best_d) {
          best_d = d;
          best = j;
        }
        if (j == jump) linked_d = d;
      }
      if (best < 1 || best_d > 1.0 / 3) return -1;
      if (best != jump && linked_d < 0.5) return -1;
      return best;
    };
    // Near the chain's near end the near side may hold only a glyph or two
    // (blur and scratches on the largest glyphs leave them undetected): a
    // homography of two glyphs' corners misjudged a gap of two cells for one
    // in a forward hard view, and every later glyph read a cell off. Where
    // the near side does not tell, the far side's four glyphs count the gap
    // backwards (bench/decode_suite 2300 forward/warehouse/hard: 1,973 ->
    // 1,980 read).
    int best = count_from(true, 4);
    if (best < 0 && from_far_side) best = count_from(false, 4);
    if (best < 0 || best == jump) continue;
    // Every glyph past the gap moves by the difference.
    const int shift = best - jump;
    if (near_low)
      for (std::size_t k = b; k < n; ++k) ch.offset[k] += shift;
    else
      for (std::size_t k = 0; k <= b; ++k) ch.offset[k] -= shift;
  }
  const int first = ch.offset.front();
  for (int& off : ch.offset) off -= first;
}

// Reads the cell whose corners are predicted at q (chain frame: column axis
// towards higher offsets). The grid is shifted by up to max_shift_quarters / 4
// module to where the shared modules show the most contrast.
CellRead read_cell_at(const cv::Mat& grey, const std::array<cv::Point2d, 4>& q, const GlyphTemplate& t, const CellReadOptions& co) {
  const double min_contrast = co.min_contrast, rescue_below = co.rescue_below;
  const int max_shift_quarters = co.max_shift_quarters;
  const Roles& roles = per_template<Roles>(t);
  const int M = t.modules;
  const cv::Matx33d H = square_to_quad(q, M);
  double v[8][8];
  // The grid's shift in quarter modules: the shared modules' contrast,
  // less a little per module moved (the predicted place wins ties: no
  // drift on blank tape). Searched coarse to fine: every other quarter,
  // then uphill quarter by quarter from the best (about 17 of the 49
  // shifts instead of all).
  const int Q = std::clamp(max_shift_quarters, 0, 3);
  // A cell cut by the image border: the modules whose centre lies outside
  // the image (half a pixel in) are left out (hidden) of the alignment and
  // the read; shifts that move another one out are not tried (score_at).
  std::uint32_t hidden = 0;
  const bool clip = co.clipped_min_differ > 0 && M * M <= 32;
  auto enough_left = [&] {
    const Roles::Left n = roles.left_by(hidden, M);
    return n.ink >= 4 && n.paper >= 2 && n.differ >= co.clipped_min_differ;
  };
  if (clip) {
    for (int r = 0; r < M; ++r)
      for (int c = 0; c < M; ++c) {
        const cv::Point2d p = apply(H, c + 0.5, r + 0.5);
        if (!(p.x >= 0.5 && p.y >= 0.5 && p.x <= grey.cols - 1.5 && p.y <= grey.rows - 1.5)) hidden |= 1u << (r * M + c);
      }
    if (hidden && !enough_left()) return {};
  }
  const double cell_module_px = quad_module_px(q, M);
  // A read's corners and centre: the cell's grid shifted by (su, sv) modules.
  auto place = [&](GlyphRead& g, double su, double sv) {
    for (int k = 0; k < 4; ++k) g.corners[static_cast<std::size_t>(k)] = apply(H, kUnitSquare[k][0] * M + su, kUnitSquare[k][1] * M + sv);
    g.centre = apply(H, M / 2.0 + su, M / 2.0 + sv);
  };
  // The read by the cell's pixels (match_cell), kept when it is sure
  // enough; its corners where the fit aligned the grid.
  auto matched = [&]() -> std::optional<CellRead> {
    const CellMatch m = match_cell(grey, q, t);
    if (!m.present || m.turned || m.contrast < min_contrast || m.explained < co.match_min_explained || m.statistic < co.match_min_statistic) return std::nullopt;
    CellRead r;
    r.present = r.sampled = true;
    r.contrast = m.contrast;
    r.shift_u = m.shift_u;
    r.shift_v = m.shift_v;
    GlyphRead& g = r.glyph;
    g.sampled = g.matched = true;
    g.bit = m.bit;
    g.statistic = m.statistic;
    // Its class in the acceptance rule goes by the statistic
    // (WindowMatcher::glyph_class: weak below matched_ordinary_statistic,
    // ordinary from it, never sure), not by this confidence: the statistic
    // is no calibrated likelihood (the model leaves out JPEG, dirt and the
    // neighbours' blur), so the classes rest on the reads' measured error
    // rates (docs/DECISIONS.md). The confidence stays under
    // weak_confidence, below every read by the samples.
    g.confidence = std::min(co.rescue_min_confidence - 0.01, 0.25 + 0.2 * std::log2(m.statistic / co.match_min_statistic + 1) / 6);
    place(g, m.shift_u, m.shift_v);
    g.module_px = cell_module_px;
    return r;
  };
  const bool match = co.match_below_px > 0 && !hidden && cell_module_px < co.match_below_px;
  // Below 1.5 px a module one sample a module reads blur: the pixels only.
  if (match && cell_module_px < 1.5) return matched().value_or(CellRead{});
  // The best shift with the modules of `hid` left out: {score, i, j}.
  struct Shift {
    double score = -1e9;
    int i = 0, j = 0;
  };
  auto align = [&](std::uint32_t hid) -> Shift {
    double memo[7][7];
    bool done[7][7] = {};
    auto score_at = [&](int i, int j) -> double {
      double& m = memo[i + Q][j + Q];
      if (done[i + Q][j + Q]) return m;
      done[i + Q][j + Q] = true;
      const double du = 0.25 * i, dv = 0.25 * j;
      bool inside = true;
      // The mean grey of one role's modules left by hid.
      auto mean_of = [&](const std::vector<std::pair<int, int>>& modules) {
        double sum = 0;
        int n = 0;
        for (const auto& [r, c] : modules) {
          if (masked_at(hid, M, r, c)) continue;
          const cv::Point2d p = apply(H, c + 0.5 + du, r + 0.5 + dv);
          const double s = sample_bilinear(grey, p.x, p.y);
          if (s < 0) inside = false;
          sum += s;
          ++n;
        }
        return sum / n;
      };
      const double ink = mean_of(roles.common_ink), paper = mean_of(roles.common_paper);
      if (!inside) return m = -1e9;
      const double contrast = paper - ink;
      return m = contrast - 0.5 * (std::abs(du) + std::abs(dv));
    };
    Shift b;
    for (int i = -Q; i <= Q; ++i)
      for (int j = -Q; j <= Q; ++j)
        if (i % 2 == 0 && j % 2 == 0) {
          const double sc = score_at(i, j);
          if (sc > b.score || (sc == b.score && std::abs(i) + std::abs(j) < std::abs(b.i) + std::abs(b.j))) b = {sc, i, j};
        }
    for (bool moved = true; moved && b.score > -1e8;) {
      moved = false;
      const int ci = b.i, cj = b.j;
      for (int di = -1; di <= 1; ++di)
        for (int dj = -1; dj <= 1; ++dj) {
          const int i = ci + di, j = cj + dj;
          if ((di == 0 && dj == 0) || std::abs(i) > Q || std::abs(j) > Q) continue;
          const double sc = score_at(i, j);
          if (sc > b.score) {
            b = {sc, i, j};
            moved = true;
          }
        }
    }
    return b;
  };
  auto sample_grid = [&](double bu, double bv, std::uint32_t hid, double (&out)[8][8]) {
    for (int r = 0; r < M; ++r)
      for (int c = 0; c < M; ++c) {
        const cv::Point2d p = apply(H, c + 0.5 + bu, r + 0.5 + bv);
        out[r][c] = masked_at(hid, M, r, c) ? 0 : sample_bilinear(grey, p.x, p.y);
      }
  };
  const Shift sh = align(hidden);
  double bu = 0.25 * sh.i, bv = 0.25 * sh.j;
  CellRead out;
  if (sh.score < -1e8) return out;
  out.shift_u = bu;
  out.shift_v = bv;
  sample_grid(bu, bv, hidden, v);
  if (clip) {
    for (int r = 0; r < M; ++r)
      for (int c = 0; c < M; ++c)
        if (v[r][c] < 0) hidden |= 1u << (r * M + c);  // a module where the bits differ moved out by the shift
    if (hidden && !enough_left()) return out;
  }
  // The read over every module; where it fails or is unsure, again with
  // the modules along the scratch line the shared modules show left out.
  const bool bit_gap = co.bit_gap;
  Classified cl = classify(v, roles, M, hidden, min_contrast, bit_gap, co.straddle_check);
  out.contrast = cl.contrast;
  out.sampled = true;
  if (hidden) {
    // Cut by the border: no scratch mask on top of the border's (too few
    // modules would decide), and kept only as surely as a scratch read.
    if (!cl.present || cl.turned || cl.confidence < co.rescue_min_confidence) return out;
  }
  bool masked = hidden != 0;
  // Below 3 px a module a scratch half a module wide is blurred into its
  // neighbours: forward moderate views read 21 of 185 such cells wrong,
  // at 1.5-2.5 px a module (bench/decode_suite).
  if (!hidden && rescue_below >= 0 && cell_module_px >= 3 && (!cl.present || cl.confidence < rescue_below)) {
    if (const std::uint32_t m = scratch_mask(v, roles, M)) {
      const Classified cm = classify(v, roles, M, m, min_contrast, bit_gap, co.straddle_check);
      if (cm.present && !cm.turned && cm.confidence >= std::max(rescue_below, co.rescue_min_confidence)) {
        cl = cm;
        masked = true;
      }
    }
  }
  if (!hidden && co.occluded_side != 0 && cell_module_px >= 3 && (!cl.present || cl.confidence < co.rescue_min_confidence) && !masked) {
    // An occluder covers the neighbouring cell on occluded_side, and its
    // edge crosses this one: the columns beyond the edge are left out
    // (Roles::edge_masks on that side) and the grid aligned again on the
    // rest. The mask is chosen on the shared modules alone, so the choice
    // favours neither bit: of those whose shared modules left lie all but
    // one on their side of the middle with enough contrast, the one that
    // leaves the most contrast (the edge's half-covered column goes too).
    double best_contrast = -1;
    Classified ce;
    Shift se_best;
    for (const std::uint32_t m : roles.edge_masks) {
      if (((m & 1u) != 0) != (co.occluded_side < 0)) continue;  // module (0, 0) is in every low-side mask
      const Shift se = align(m);
      if (se.score < -1e8) continue;
      double ve[8][8];
      sample_grid(0.25 * se.i, 0.25 * se.j, m, ve);
      const SharedLevels sl = shared_levels(ve, roles, M, m);
      if (!sl.ok || sl.wrong > 1 || sl.paper - sl.ink < min_contrast || sl.paper - sl.ink <= best_contrast) continue;
      best_contrast = sl.paper - sl.ink;
      ce = classify(ve, roles, M, m, min_contrast, bit_gap, co.straddle_check);
      se_best = se;
    }
    if (ce.present && !ce.turned && ce.confidence >= co.rescue_min_confidence) {
      cl = ce;
      masked = true;
      bu = 0.25 * se_best.i;
      bv = 0.25 * se_best.j;
      out.shift_u = bu;
      out.shift_v = bv;
    }
  }
  if (match && !masked && (!cl.present || (!cl.turned && cl.confidence < co.rescue_min_confidence))) {
    if (auto m = matched()) {
      // A read of the samples that the pixels contradict is neither.
      if (!cl.present || cl.bit == m->glyph.bit) return *m;
      cl.confidence = 0;
    }
  }
  if (!cl.present) return out;
  out.present = true;
  GlyphRead& g = out.glyph;
  g.sampled = true;
  g.masked = masked;
  g.clipped = hidden != 0;
  g.bit = cl.bit;
  g.confidence = cl.confidence;
  g.shared_wrong = cl.shared_wrong;
  // With max_shared_wrong: a grid that leaves more shared modules on the
  // wrong side of the middle sits off the glyph or reads it through heavy
  // blur. On views drawn from the SPEC alone such reads under
  // rescue_min_confidence were misread 70 times in 688 (bench/spec_sweep,
  // docs/DECISIONS.md): an erasure; acceptance_class counts the surer ones
  // as weak. In small cells only (max_shared_wrong_below_px): the sweep's
  // misreads are there, and in larger ones on our suites such grids were
  // mostly dirt, wear and scratches on cells read right.
  if (!masked && grid_suspect(cl.shared_wrong, cell_module_px, co.max_shared_wrong, co.max_shared_wrong_below_px) && cl.confidence < co.rescue_min_confidence)
    g.confidence = 0;
  out.turned = cl.turned;
  g.directed = false;
  place(g, bu, bv);
  g.module_px = quad_module_px(g.corners, M);
  return out;
}

void fill_chains(const cv::Mat& grey, std::vector<GlyphRead>& glyphs, std::vector<Chain>& chains, const GlyphTemplate& t, const DecodeOptions& o, int enough_reads) {
  if (!o.fill_chains) return;
  const int M = t.modules, P = t.pitch_modules;
  const Roles roles(t);  // shared modules, for the chain's own contrast
  std::vector<int> owner(glyphs.size(), -1);
  std::vector<int> owned(chains.size(), 0);  // glyphs each chain holds now
  for (std::size_t c = 0; c < chains.size(); ++c)
    for (int g : chains[c].glyph) {
      owner[static_cast<std::size_t>(g)] = static_cast<int>(c);
      ++owned[c];
    }
  const std::size_t detected = glyphs.size();
  bool enough_read = false;  // a chain read enough_reads glyphs
  for (std::size_t c = 0; c < chains.size(); ++c) chains[c].tag = static_cast<int>(c);
  // Far pieces found past an occluder (far_piece.cc): the chain's tag, the
  // offset its first cell had then, and the reads (offset, glyph).
  struct FarPiece {
    int tag, first;
    std::vector<std::pair<int, GlyphRead>> cells;
    int at = 0;  // its first cell's offset in its chain's final frame
  };
  std::vector<FarPiece> far_pieces;
  for (std::size_t ci = 0; ci < chains.size(); ++ci) {
    Chain& ch = chains[ci];
    if (o.recount_gaps) recount_gaps(glyphs, ch, t, o.fill_fit_iterations, o.recount_from_far_side);
    std::map<int, int> at;  // offset -> glyph; glyphs adopted by a longer chain (-1) are gone
    for (std::size_t k = 0; k < ch.glyph.size(); ++k)
      if (ch.glyph[k] >= 0) at[ch.offset[k]] = ch.glyph[k];
    if (at.size() < 2) continue;  // one glyph's own frame predicts too loosely
    int fit_glyphs = 4;
    // Fits by the offsets they were made from, in order: neighbouring cells
    // share their nearest glyphs, and the glyphs of `at` keep their corners
    // while this chain is filled (adoption only takes other chains' glyphs).
    std::map<std::vector<int>, std::optional<cv::Matx33d>> fits;
    // ... and bent-strip fits (tape_arc.cc) where the fill extrapolates far
    // small cells (use_arc).
    std::map<std::vector<int>, std::optional<TapeArcMap>> arcs;
    std::optional<TapeArcMap> last_arc;  // the last of them: the next one's start
    bool use_arc = false;
    std::vector<std::pair<int, int>> near;  // |offset - p|, offset
    std::vector<int> key;
    std::vector<cv::Point2f> src, dst;
    auto predict = [&](int p, std::array<cv::Point2d, 4>& q) -> bool {
      near.clear();
      for (const auto& [off, g] : at) near.emplace_back(std::abs(off - p), off);
      const std::size_t K = std::min<std::size_t>(static_cast<std::size_t>(fit_glyphs), near.size());
      std::partial_sort(near.begin(), near.begin() + static_cast<std::ptrdiff_t>(K), near.end());
      key.clear();
      for (std::size_t k = 0; k < K; ++k) key.push_back(near[k].second);
      // The K nearest glyphs' corners as fit correspondences.
      auto gather = [&] {
        src.clear();
        dst.clear();
        for (std::size_t k = 0; k < K; ++k) add_glyph_corners(glyphs[static_cast<std::size_t>(at[near[k].second])], near[k].second, t, src, dst);
      };
      if (use_arc) {
        auto ia = arcs.find(key);
        if (ia == arcs.end()) {
          gather();
          TapeArcMap A;
          const bool fitted = fit_tape_arc(src.data(), dst.data(), src.size(), A, 8, last_arc ? &*last_arc : nullptr);
          if (fitted) last_arc = A;
          ia = arcs.emplace(key, fitted ? std::optional<TapeArcMap>(A) : std::nullopt).first;
        }
        if (ia->second) {
          for (int c = 0; c < 4; ++c) {
            const cv::Point2d v = ia->second->image_of(p * P + kUnitSquare[c][0] * M, kUnitSquare[c][1] * M);
            if (!std::isfinite(v.x) || !std::isfinite(v.y)) return false;
            q[static_cast<std::size_t>(c)] = v;
          }
          return true;
        }
      }
      auto it = fits.find(key);
      if (it == fits.end()) {
        gather();
        cv::Matx33d H;
        // A prediction needs a fraction of a module, not the position's
        // accuracy: DLT and two refining steps take a tenth of a forward
        // moderate frame less than ten (callgrind) and read about as well
        // (docs/DECISIONS.md: forward hard loses 10 of 2,300 frames).
        it = fits.emplace(key, fit_homography(src.data(), dst.data(), src.size(), H, o.fill_fit_iterations) ? std::optional<cv::Matx33d>(H) : std::nullopt)
                 .first;
      }
      if (!it->second) return false;
      const cv::Matx33d& Hm = *it->second;
      for (int c = 0; c < 4; ++c) {
        const cv::Vec3d v = Hm * cv::Vec3d(p * P + kUnitSquare[c][0] * M, kUnitSquare[c][1] * M, 1);
        if (v[2] <= 0) return false;
        q[static_cast<std::size_t>(c)] = {v[0] / v[2], v[1] / v[2]};
      }
      return true;
    };
    // Contrast of the chain's own glyphs: a predicted cell must show a good
    // part of it.
    double contrast = 1e9;
    {
      std::vector<double> cs;
      for (const auto& [off, g] : at) {
        double ink = 0, paper = 0;
        const cv::Matx33d H = square_to_quad(glyphs[static_cast<std::size_t>(g)].corners, M);
        for (const auto& [r, c] : roles.common_ink) {
          const cv::Point2d p = apply(H, c + 0.5, r + 0.5);
          ink += std::max(0.0, sample_bilinear(grey, p.x, p.y));
        }
        for (const auto& [r, c] : roles.common_paper) {
          const cv::Point2d p = apply(H, c + 0.5, r + 0.5);
          paper += std::max(0.0, sample_bilinear(grey, p.x, p.y));
        }
        cs.push_back(paper / static_cast<double>(roles.common_paper.size()) - ink / static_cast<double>(roles.common_ink.size()));
      }
      std::nth_element(cs.begin(), cs.begin() + static_cast<std::ptrdiff_t>(cs.size() / 2), cs.end());
      contrast = cs[cs.size() / 2];
    }
    const double min_contrast = std::max(12.0, 0.35 * contrast);
    const double rescue_below = o.fill_scratch_masks ? o.min_confidence : -1;
    // Visit one cell: adopt a detected glyph there, or read the cell.
    // Returns 1 when a glyph was found, 0 when none, and -1 where the cell
    // holds a glyph of a longer chain whose frame runs against this one's:
    // this chain runs into it (the far piece of a tape whose near piece the
    // longer chain is). Such a glyph is not taken: re-read in this chain's
    // frame its E glyphs would be erasures (a forward view's 30-glyph chain
    // lost its five E glyphs so to its 6-glyph far piece, and the frame its
    // fix). The pieces are joined by match_chains (chain_join.cc), which
    // turns the far piece round, under the frame's budget. A longer chain
    // running the same way is adopted from as before (an occluder's pieces
    // merge here).
    const int self = static_cast<int>(ci);
    // Cells read in the image and found empty: their contrast (an occluder
    // shows next to none).
    std::map<int, double> empty;
    // Cells under this many px a module are read by their pixels where the
    // samples fail: 0 in the first pass.
    double match_below_px = 0;
    // E glyphs read turned against the chain's frame (erasures).
    int turned_reads = 0;
    // How a predicted cell is read, in this pass.
    auto cell_options = [&](int clipped_min_differ, int occluded_side) {
      return CellReadOptions{min_contrast, 3, o.fill_bit_gap, rescue_below, o.weak_confidence, clipped_min_differ, occluded_side,
                             match_below_px, o.fill_match_min_statistic, o.fill_match_min_explained, o.cell_max_shared_wrong,
                             o.cell_max_shared_wrong_below_px, o.fill_straddle_check};
    };
    auto visit = [&](int p, int clipped_min_differ = 0, int occluded_side = 0) -> int {
      std::array<cv::Point2d, 4> q;
      if (!predict(p, q)) return 0;
      cv::Point2d centre(0, 0);
      for (const auto& c : q) centre += 0.25 * c;
      const double module_px = quad_module_px(q, M);
      const cv::Point2d axis = q[1] - q[0];
      for (std::size_t gi = 0; gi < glyphs.size(); ++gi) {
        GlyphRead& g = glyphs[gi];
        if (owner[gi] == self || std::abs(g.module_px - module_px) > 0.35 * module_px) continue;
        const double dist = cv::norm(g.centre - centre);
        // A longer chain's glyph within half a pitch holds the cell (a
        // prediction far out may be off by a few modules, and the glyph may
        // be a cell that chain read itself); where that chain's frame runs
        // against this one's, this chain stops there.
        if (owner[gi] >= 0 && owned[static_cast<std::size_t>(owner[gi])] > owned[ci] && dist <= 0.5 * P * module_px &&
            (g.corners[1] - g.corners[0]).dot(axis) < 0)
          return -1;
        if (dist > 1.5 * module_px || gi >= detected || g.sampled) continue;  // another chain's reading of a cell is not adopted
        // At the border the detected outline is cut there: the cell is read
        // on what is left instead (its corners would enter the position).
        if (clipped_min_differ > 0 && g.clipped) continue;
        // Its corners turned to the chain's frame.
        int rot = 0;
        double best = 1e300;
        for (int r = 0; r < 4; ++r) {
          double d = 0;
          for (int k = 0; k < 4; ++k) d += cv::norm(g.corners[static_cast<std::size_t>((k + r) % 4)] - q[static_cast<std::size_t>(k)]);
          if (d < best) {
            best = d;
            rot = r;
          }
        }
        const cv::Point2d gaxis = g.corners[static_cast<std::size_t>((1 + rot) % 4)] - g.corners[static_cast<std::size_t>(rot)];
        if (gaxis.dot(axis) < 0.9 * cv::norm(gaxis) * cv::norm(axis)) continue;  // another tape's glyph
        std::array<cv::Point2d, 4> turned;
        for (int k = 0; k < 4; ++k) turned[static_cast<std::size_t>(k)] = g.corners[static_cast<std::size_t>((k + rot) % 4)];
        // Read it again in the chain's frame (an E turned against it is an erasure).
        CellReadOptions co = cell_options(clipped_min_differ, occluded_side);  // no contrast floor, not by its pixels
        co.min_contrast = 0;
        co.match_below_px = 0;
        const CellRead s = read_cell_at(grey, turned, t, co);
        g.corners = turned;
        turned_reads += s.turned;
        if (s.present) {
          g.bit = s.glyph.bit;
          g.confidence = s.glyph.confidence;
          g.shared_wrong = s.glyph.shared_wrong;
        } else {
          g.confidence = 0;
        }
        g.directed = false;
        if (owner[gi] >= 0) {
          Chain& other = chains[static_cast<std::size_t>(owner[gi])];
          for (std::size_t k = 0; k < other.glyph.size(); ++k)
            if (other.glyph[k] == static_cast<int>(gi)) other.glyph[k] = -1;
          --owned[static_cast<std::size_t>(owner[gi])];
        }
        owner[gi] = self;
        ++owned[ci];
        at[p] = static_cast<int>(gi);
        return 1;
      }
      if (module_px < (clipped_min_differ > 0 ? 2.5 : match_below_px > 0 ? o.fill_match_min_px : 1.5)) return 0;
      const CellReadOptions co = cell_options(clipped_min_differ, occluded_side);
      CellRead s = read_cell_at(grey, q, t, co);
      turned_reads += s.turned;
      if (!s.present) {
        if (s.sampled && clipped_min_differ == 0) empty[p] = std::abs(s.contrast);
        return 0;
      }
      // A small cell read unsurely, checked against a second prediction:
      // the bent strip through the chain's fill_match_extrapolate_glyphs
      // nearest glyphs (the four nearest, sampled cells among them, drift
      // off a far field). The surer of the two reads is kept; where they
      // read different bits, neither (docs/DECISIONS.md, "Misreads by
      // class on views drawn from the SPEC").
      if (o.fill_cross_check && !s.turned && s.glyph.confidence >= o.min_confidence && s.glyph.confidence < o.sure_confidence &&
          module_px < o.fill_match_below_px && !s.glyph.matched && !s.glyph.masked) {
        const int fit_before = fit_glyphs;
        const bool arc_before = use_arc;
        fit_glyphs = o.fill_match_extrapolate_glyphs;
        use_arc = o.fill_match_arc;
        std::array<cv::Point2d, 4> q2;
        const bool second = predict(p, q2);
        fit_glyphs = fit_before;
        use_arc = arc_before;
        if (second) {
          const CellRead s2 = read_cell_at(grey, q2, t, co);
          if (s2.present && !s2.turned && s2.glyph.confidence >= o.min_confidence) {
            if (s2.glyph.bit != s.glyph.bit) s.glyph.confidence = 0;
            else if (s2.glyph.confidence > s.glyph.confidence) s = s2;
          }
        }
      }
      empty.erase(p);
      glyphs.push_back(s.glyph);
      owner.push_back(self);
      ++owned[ci];
      at[p] = static_cast<int>(glyphs.size()) - 1;
      return 1;
    };
    // Interior gaps first, then outwards from both ends while the
    // prediction stays in the image.
    auto fill_pass = [&] {
      const int lo = at.begin()->first, hi = at.rbegin()->first;
      for (int p = lo + 1; p < hi; ++p)
        if (!at.count(p)) visit(p);
      for (int dir : {1, -1}) {
        int misses = 0;
        fit_glyphs = 4;
        use_arc = false;
        for (int p = dir > 0 ? hi + 1 : lo - 1, steps = 0; steps < 400; p += dir, ++steps) {
          std::array<cv::Point2d, 4> q;
          // Four small glyphs far ahead, one of them outlined a little small,
          // can put the fit's horizon just past the end (the cell maps
          // behind the camera); the longer baseline then predicts it.
          if (!predict(p, q)) {
            if (fit_glyphs == o.fill_extrapolate_glyphs) break;
            fit_glyphs = o.fill_extrapolate_glyphs;
            if (!predict(p, q)) break;
          }
          // Past an occluder far ahead the cells are small and many are
          // covered: the matching pass reads on across more of them.
          const double module_px = quad_module_px(q, M);
          const bool far_small = match_below_px > 0 && module_px < match_below_px;
          if (misses >= (far_small ? o.fill_match_max_misses : o.fill_max_misses)) break;
          bool inside = true;
          for (const auto& c : q) inside = inside && c.x >= 0 && c.y >= 0 && c.x <= grey.cols - 1 && c.y <= grey.rows - 1;
          if (!inside) {
            // The cell the image border cuts: read on what is left of it.
            if (o.fill_clipped_min_differ > 0) visit(p, o.fill_clipped_min_differ);
            break;
          }
          int found = visit(p);
          // The cell right past a read one, missed where the four nearest
          // glyphs put it: read again where the longer baseline below puts
          // it (their corners at 4-6 px a module under blur and scratches
          // put a cell one pitch on up to two modules off, more than the
          // grid's alignment searches: forward hard 249 -> 256 of 300).
          if (found == 0 && misses == 0 && o.fill_retry_longer_baseline) {
            fit_glyphs = far_small ? o.fill_match_extrapolate_glyphs : o.fill_extrapolate_glyphs;
            use_arc = o.fill_match_arc && far_small;
            found = visit(p);
          }
          if (found < 0) break;
          if (found > 0) misses = 0;
          else ++misses;
          // Across empty cells (an occluder, blank tape) a longer baseline
          // extrapolates better: on the head's hard suite the fill reached
          // glyphs past a 3-cell occluder that the four nearest missed by a
          // module (bench/decode_suite: 56.3 -> 58.7 % read, forward moderate
          // 88.3 -> 90.0 %).
          // Far ahead the four nearest glyphs are small, their corners the
          // least sure and a few pitches apart: in the matching pass the
          // cells there are predicted from a longer stretch of the chain
          // (fill_match_extrapolate_glyphs, 40), which lands on the far cells
          // a short baseline drifts off (docs/DECISIONS.md: 24 glyphs and 20
          // misses instead of 12, forward hard 190 -> 237 of 300). The head's
          // large cells keep the short one: there the longer homography bent
          // off curved tape (head hard 280 -> 243).
          fit_glyphs = misses >= 1 ? (far_small ? o.fill_match_extrapolate_glyphs : o.fill_extrapolate_glyphs) : 4;
          // There the tape is predicted as a bent strip (tape_arc.cc): across
          // an occluder on a curve the homography runs off the bend.
          use_arc = o.fill_match_arc && misses >= 1 && far_small;
        }
      }
      use_arc = false;
      // Cells beside a covered one (an occluder: next to no contrast) read
      // again with the columns on its side left out.
      if (o.fill_occluder_edges) {
        auto covered = [&](int p) {
          const auto it = empty.find(p);
          return it != empty.end() && it->second < o.fill_covered_contrast * contrast;
        };
        std::vector<int> retry;
        for (const auto& [p, c] : empty)
          if (!covered(p) && !at.count(p) && covered(p + 1) != covered(p - 1)) retry.push_back(p);
        for (const int p : retry) visit(p, 0, covered(p + 1) ? 1 : -1);
      }
    };
    fill_pass();
    // A chain its E glyphs did not orient (none detected surely, or as
    // many each way) runs in an arbitrary frame: where the fill read more E
    // glyphs turned against it than along it, the frame is the wrong way
    // round and every E in it an erasure (a forward hard view read 20 H
    // glyphs and erased every E glyph). It is turned round and filled
    // again: its H glyphs keep their bits (H is symmetric), the E glyphs
    // read along the old frame are erasures now, and the cells left out
    // are read along the new one. The chain stays unoriented, so the window
    // decoder still tries both directions under its bound.
    int along_reads = 0;
    for (const auto& [off, g] : at) along_reads += glyphs[static_cast<std::size_t>(g)].bit == 1 && glyphs[static_cast<std::size_t>(g)].confidence >= o.min_confidence;
    auto kept_when_turned = [&](int g) {
      // Erased E glyphs (detected ones read turned in this frame) and the E
      // glyphs read along it are left out, so that their cells are read
      // again.
      const GlyphRead& gr = glyphs[static_cast<std::size_t>(g)];
      return gr.confidence >= o.min_confidence && gr.bit == 0;
    };
    const auto kept = std::count_if(at.begin(), at.end(), [&](const auto& e) { return kept_when_turned(e.second); });
    if (o.fill_reorient && !ch.oriented && turned_reads >= 2 && turned_reads > 2 * along_reads && kept >= 2) {
      std::map<int, int> flipped;
      for (const auto& [off, g] : at) {
        GlyphRead& gr = glyphs[static_cast<std::size_t>(g)];
        if (!kept_when_turned(g)) {
          gr.confidence = 0;
          continue;
        }
        std::rotate(gr.corners.begin(), gr.corners.begin() + 2, gr.corners.end());
        flipped[-off] = g;
      }
      at.swap(flipped);
      fits.clear();
      arcs.clear();
      empty.clear();
      fill_pass();
    }
    // Too few glyphs read to be fixed surely, and no longer chain read
    // enough: filled again with the small cells the samples fail read by
    // their pixels (match_cell, about 50 us a cell, so only where needed;
    // the second pass also predicts from the cells the first read). Told by
    // the count of reads alone, never by their bits, so the frame's one
    // acceptance test keeps its whole budget.
    int reads = 0;
    for (const auto& [off, g] : at) reads += glyphs[static_cast<std::size_t>(g)].confidence >= o.min_confidence;
    if (o.fill_match_below_px > 0 && reads < enough_reads && !enough_read) {
      match_below_px = o.fill_match_below_px;
      empty.clear();
      fill_pass();
      reads = 0;
      for (const auto& [off, g] : at) reads += glyphs[static_cast<std::size_t>(g)].confidence >= o.min_confidence;
      // Still too few: the tape's far piece past an occluder, found where
      // the image shows its structure (far_piece.cc), a chain of its own.
      if (o.fill_far_piece && reads < enough_reads) {
        auto cells = find_far_piece(grey, glyphs, at, t, FarPieceOptions{}, cell_options(0, 0));
        if (!cells.empty()) far_pieces.push_back({ch.tag, at.begin()->first, std::move(cells)});
      }
    }
    enough_read = enough_read || reads >= enough_reads;
    ch.glyph.clear();
    ch.offset.clear();
    const int first = at.begin()->first;
    for (const auto& [off, g] : at) {
      ch.glyph.push_back(g);
      ch.offset.push_back(off - first);
    }
  }
  // Chains whose glyphs were adopted by another keep the rest.
  std::map<int, int> moved;  // tag -> how far its offsets moved here
  for (auto& ch : chains) {
    Chain kept;
    kept.oriented = ch.oriented;
    kept.tag = ch.tag;
    for (std::size_t k = 0; k < ch.glyph.size(); ++k)
      if (ch.glyph[k] >= 0) {
        kept.glyph.push_back(ch.glyph[k]);
        kept.offset.push_back(ch.offset[k]);
      }
    if (!kept.offset.empty()) {
      const int first = kept.offset.front();
      for (int& off : kept.offset) off -= first;
      moved[ch.tag] = first;
    }
    ch = std::move(kept);
  }
  // Each far piece's place in its chain's final frame.
  std::vector<FarPiece> placed;
  for (FarPiece& fp : far_pieces) {
    const auto mv = moved.find(fp.tag);
    if (mv == moved.end()) continue;
    std::sort(fp.cells.begin(), fp.cells.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
    fp.at = fp.cells.front().first - fp.first - mv->second;
    placed.push_back(std::move(fp));
  }
  if (o.fill_cut_overruns)
    cut_overruns(glyphs, chains, t, [&](int tag, int delta) {
      // A chain's frame moved by delta: its far pieces with it.
      for (FarPiece& fp : placed)
        if (fp.tag == tag) fp.at += delta;
    });
  // Each far piece a chain.
  for (FarPiece& fp : placed) {
    Chain piece;
    piece.far_piece_of = fp.tag;
    piece.far_piece_at = fp.at;
    for (auto& [off, g] : fp.cells) {
      piece.glyph.push_back(static_cast<int>(glyphs.size()));
      piece.offset.push_back(off - fp.cells.front().first);
      glyphs.push_back(std::move(g));
    }
    chains.push_back(std::move(piece));
  }
  chains.erase(std::remove_if(chains.begin(), chains.end(), [](const Chain& c) { return c.glyph.empty(); }), chains.end());
  std::stable_sort(chains.begin(), chains.end(), [](const Chain& a, const Chain& b) { return a.glyph.size() > b.glyph.size(); });
}

}  // namespace guidepath::decode
