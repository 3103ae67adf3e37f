// The tape's far piece past an occluder, found by its structure.
//
// A forward camera sees its tape run on past an occluder (a box, a foot, a
// cable) as small glyphs, 1-2 px a module, that the detector does not find
// and that the chain fill's prediction across the covered cells misses: a
// dozen cells on from the chain's last read the bent strip (tape_arc.cc)
// through its glyphs errs by a few modules along the tape and, on a curve,
// across it (bench/decode_suite forward hard: past 6-10 empty cells half
// the predicted cells lie more than 0.6 module off, past 10 half of them
// more than 2). There the cells are read where the image shows the tape:
// every glyph of a template shares some inked modules (eh5: column 0 and
// the middle row) and some paper ones (eh5: rows 1 and 3 inside), and the
// gap to the next glyph and the quiet zone either side are paper, whatever
// the bits. Each cell past the gap is scored by that contrast (paper less
// ink, a few dozen grey levels from one lattice of the strip) at every
// shift of the strip within half a pitch along and 6 modules across; the
// path of consecutive cells, the shift drifting by at most a module from
// one to the next, whose scores sum the largest gives the far piece's
// cells and shifts. A shift by half a pitch along puts the middle row's ink
// in the gap: no such path scores well across both bits.
//
// The cells are then read there (read_cell_at, by their pixels where
// small), each read moving the shift by its grid's alignment, and on from
// the piece's own reads. The cell the piece starts in is only as sure as
// the bent strip's extrapolation, so the piece is no part of its chain:
// match_chains (chain_join.cc) joins it under the frame's budget at that
// cell and the ones either side, and takes the join only where exactly one
// of them is accepted.
#include <algorithm>
#include <cmath>

#include "common/homography.h"
#include "decode/stages.h"

namespace guidepath::decode {

namespace {

// Sample points (tape modules relative to the cell's corner 0) whose grey
// levels are ink or paper in every glyph of the template.
struct Structure {
  std::vector<cv::Point2d> ink, paper;
  explicit Structure(const GlyphTemplate& t) {
    const int M = t.modules, P = t.pitch_modules, quiet = (t.band_modules - M) / 2;
    for (int r = 0; r < M; ++r)
      for (int c = 0; c < M; ++c) {
        const bool a = t.inked(0, r, c), b = t.inked(1, r, c);
        if (a && b) ink.emplace_back(c + 0.5, r + 0.5);
        else if (!a && !b) paper.emplace_back(c + 0.5, r + 0.5);
      }
    // The gap's middle column, and the quiet zone's middle rows.
    for (int r = 0; r < M; ++r) paper.emplace_back(M + (P - M) / 2.0, r + 0.5);
    if (quiet > 0)
      for (int c = 0; c < M; ++c) {
        paper.emplace_back(c + 0.5, -quiet / 2.0);
        paper.emplace_back(c + 0.5, M + quiet / 2.0);
      }
  }
};

}  // namespace

std::vector<std::pair<int, GlyphRead>> find_far_piece(const cv::Mat& grey, const std::vector<GlyphRead>& glyphs, const std::map<int, int>& at,
                                                       const GlyphTemplate& t, const FarPieceOptions& fo, const CellReadOptions& co) {
  std::vector<std::pair<int, GlyphRead>> piece;
  if (at.size() < static_cast<std::size_t>(fo.min_chain_glyphs)) return piece;
  const int M = t.modules, P = t.pitch_modules;
  // The far end: the smaller glyphs (the mean of three at each end: one
  // blurred or damaged outline misjudges its size).
  double lo_px = 0, hi_px = 0;
  {
    auto a = at.begin();
    auto b = at.rbegin();
    for (int k = 0; k < 3; ++k, ++a, ++b) {
      lo_px += glyphs[static_cast<std::size_t>(a->second)].module_px / 3;
      hi_px += glyphs[static_cast<std::size_t>(b->second)].module_px / 3;
    }
  }
  const int dir = hi_px <= lo_px ? 1 : -1;
  const int end = dir > 0 ? at.rbegin()->first : at.begin()->first;
  // A view along the tape: its far glyphs small. Past an occluder in a
  // downward view the far piece is as large as the near one, detected, and
  // joined by match_chains (chain_join.cc) on its own.
  if (std::min(lo_px, hi_px) > fo.max_far_module_ratio * std::max(lo_px, hi_px)) return piece;
  // The bent strip through the glyphs nearest that end.
  std::vector<std::pair<int, int>> near;  // |offset - end|, offset
  for (const auto& [off, g] : at) near.emplace_back(std::abs(off - end), off);
  std::sort(near.begin(), near.end());
  std::vector<cv::Point2f> src, dst;
  for (std::size_t k = 0; k < near.size() && k < static_cast<std::size_t>(fo.fit_glyphs); ++k)
    add_glyph_corners(glyphs[static_cast<std::size_t>(at.at(near[k].second))], near[k].second, t, src, dst);
  TapeArcMap arc;
  if (!fit_tape_arc(src.data(), dst.data(), src.size(), arc)) return piece;
  const Structure* st = &per_template<Structure>(t);
  if (st->ink.empty() || st->paper.empty()) return piece;
  const auto in_image = [&](const cv::Point2d& p) { return p.x >= 0 && p.y >= 0 && p.x <= grey.cols - 1 && p.y <= grey.rows - 1; };
  // The grey level at every half module of the strip the search covers
  // (every sample point and shift falls on that lattice: a tenth of the
  // strip's evaluations of scoring each shift of each cell), NaN outside
  // the image.
  double sx0 = 1e9, sx1 = -1e9, sy0 = 1e9, sy1 = -1e9;
  for (const auto* v : {&st->ink, &st->paper})
    for (const auto& s : *v) {
      sx0 = std::min(sx0, s.x);
      sx1 = std::max(sx1, s.x);
      sy0 = std::min(sy0, s.y);
      sy1 = std::max(sy1, s.y);
    }
  // Only the cells whose centre lies in the image (a downward head's view
  // ends a cell or two past its chain).
  int cells = fo.min_gap - 1;
  while (cells < fo.max_gap && in_image(arc.image_of((end + dir * (cells + 1)) * P + M / 2.0, M / 2.0))) ++cells;
  if (cells - fo.min_gap + 1 < fo.run_cells) return piece;
  const int p_a = end + dir * fo.min_gap, p_b = end + dir * cells;
  const double x0 = std::min(p_a, p_b) * P + sx0 - fo.max_shift_along, x1 = std::max(p_a, p_b) * P + sx1 + fo.max_shift_along;
  const double y0 = sy0 - fo.max_shift_across, y1 = sy1 + fo.max_shift_across;
  const int nx = static_cast<int>(std::lround((x1 - x0) * 2)) + 1, ny = static_cast<int>(std::lround((y1 - y0) * 2)) + 1;
  std::vector<double> lattice(static_cast<std::size_t>(nx) * static_cast<std::size_t>(ny));
  for (int ix = 0; ix < nx; ++ix)
    for (int iy = 0; iy < ny; ++iy) {
      const cv::Point2d q = arc.image_of(x0 + 0.5 * ix, y0 + 0.5 * iy);
      lattice[static_cast<std::size_t>(ix) * static_cast<std::size_t>(ny) + static_cast<std::size_t>(iy)] = in_image(q) ? sample_bilinear(grey, q.x, q.y) : std::nan("");
    }
  auto grey_at = [&](double x, double y) {
    const auto ix = static_cast<std::size_t>(std::lround((x - x0) * 2)), iy = static_cast<std::size_t>(std::lround((y - y0) * 2));
    return lattice[ix * static_cast<std::size_t>(ny) + iy];
  };
  // Scores of cell j (end + dir * j) at shift (du, dv) modules; NaN where a
  // sample leaves the image.
  const int nu = 2 * fo.max_shift_along + 1, nv = 2 * fo.max_shift_across + 1;
  std::vector<double> score(static_cast<std::size_t>(cells + 1) * static_cast<std::size_t>(nu * nv), std::nan(""));
  auto at_score = [&](int j, int iu, int iv) -> double& {
    return score[(static_cast<std::size_t>(j) * static_cast<std::size_t>(nu) + static_cast<std::size_t>(iu)) * static_cast<std::size_t>(nv) + static_cast<std::size_t>(iv)];
  };
  for (int j = fo.min_gap; j <= cells; ++j) {
    const int p = end + dir * j;
    for (int iu = 0; iu < nu; ++iu)
      for (int iv = 0; iv < nv; ++iv) {
        const double du = iu - fo.max_shift_along, dv = iv - fo.max_shift_across;
        double ink = 0, paper = 0;
        for (const auto& s : st->ink) ink += grey_at(p * P + s.x + du, s.y + dv);
        for (const auto& s : st->paper) paper += grey_at(p * P + s.x + du, s.y + dv);
        at_score(j, iu, iv) = paper / static_cast<double>(st->paper.size()) - ink / static_cast<double>(st->ink.size());  // NaN if any sample was
      }
  }
  // The strip's extrapolation drifts from cell to cell: the piece is the
  // path of consecutive cells, each showing the structure (min_contrast or
  // more) at a shift at most a module from the one before, with the largest
  // sum of scores (dynamic programming over cells and shifts), and at least
  // run_cells long.
  const std::size_t ns = static_cast<std::size_t>(nu * nv);
  std::vector<double> sum(score.size(), -1);  // -1: no path ends there
  std::vector<int> len(score.size(), 0), from(score.size(), -1);
  auto idx = [&](int jj, int iu, int iv) { return static_cast<std::size_t>(jj) * ns + static_cast<std::size_t>(iu * nv + iv); };
  double best = 0;
  std::size_t best_end = 0;
  for (int jj = fo.min_gap; jj <= cells; ++jj)
    for (int iu = 0; iu < nu; ++iu)
      for (int iv = 0; iv < nv; ++iv) {
        const double sc = at_score(jj, iu, iv);
        if (!(std::isfinite(sc) && sc >= fo.min_contrast)) continue;
        const std::size_t k = idx(jj, iu, iv);
        sum[k] = sc;
        len[k] = 1;
        if (jj > fo.min_gap)
          for (int a = std::max(0, iu - fo.max_drift_along); a <= std::min(nu - 1, iu + fo.max_drift_along); ++a)
            for (int b2 = std::max(0, iv - 1); b2 <= std::min(nv - 1, iv + 1); ++b2) {
              const std::size_t k0 = idx(jj - 1, a, b2);
              if (sum[k0] >= 0 && sum[k0] + sc > sum[k]) {
                sum[k] = sum[k0] + sc;
                len[k] = len[k0] + 1;
                from[k] = static_cast<int>(k0);
              }
            }
        if (len[k] >= fo.run_cells && sum[k] > best) {
          best = sum[k];
          best_end = k;
        }
      }
  if (!(best > 0)) return piece;
  // The path's shift at each of its cells.
  std::map<int, std::pair<double, double>> path;
  for (int k = static_cast<int>(best_end); k >= 0; k = from[static_cast<std::size_t>(k)]) {
    const int jj = k / static_cast<int>(ns), r = k % static_cast<int>(ns);
    path[jj] = {r / nv - fo.max_shift_along, r % nv - fo.max_shift_across};
  }
  const int best_j = path.begin()->first;
  // Read on from there; once the piece holds a few reads, from their own
  // homography (the strip's extrapolation drifts).
  double du = path.begin()->second.first, dv = path.begin()->second.second;
  double align_u = 0, align_v = 0;  // the reads' grid alignment, carried on
  int misses = 0;
  std::vector<cv::Point2f> ps, pd;
  for (int j = best_j; j <= best_j + fo.max_cells && misses < fo.max_misses; ++j) {
    const int p = end + dir * j;
    if (const auto on = path.find(j); on != path.end()) {
      du = on->second.first + align_u;
      dv = on->second.second + align_v;
    }
    std::array<cv::Point2d, 4> q;
    bool ok = true;
    cv::Matx33d H;
    const bool own = piece.size() >= 3;
    if (own) {
      ps.clear();
      pd.clear();
      for (std::size_t k = piece.size() >= 4 ? piece.size() - 4 : 0; k < piece.size(); ++k) add_glyph_corners(piece[k].second, piece[k].first, t, ps, pd);
      if (!fit_homography(ps.data(), pd.data(), ps.size(), H, 2)) break;
    }
    for (int c = 0; c < 4 && ok; ++c) {
      const double x = p * P + kUnitSquare[c][0] * M, y = kUnitSquare[c][1] * M;
      if (own) {
        const cv::Vec3d v = H * cv::Vec3d(x, y, 1);
        ok = v[2] > 0;
        q[static_cast<std::size_t>(c)] = {v[0] / v[2], v[1] / v[2]};
      } else {
        q[static_cast<std::size_t>(c)] = arc.image_of(x + du, y + dv);
      }
      ok = ok && in_image(q[static_cast<std::size_t>(c)]);
    }
    if (!ok) break;
    const CellRead r = read_cell_at(grey, q, t, co);
    if (!r.present || r.turned || r.glyph.confidence < fo.min_confidence) {
      ++misses;
      continue;
    }
    misses = 0;
    if (!own) {
      du += r.shift_u;
      dv += r.shift_v;
      align_u += r.shift_u;
      align_v += r.shift_v;
    }
    piece.emplace_back(p, r.glyph);
    piece.back().second.far_piece = true;
  }
  if (static_cast<int>(piece.size()) < fo.min_piece_glyphs) piece.clear();
  return piece;
}

}  // namespace guidepath::decode
