// The motion blur along the tape, measured on the glyphs' edges: how far
// the grey level takes to rise from ink to paper on the sides whose profile
// runs along the tape (a blur along the tape widens them) against those
// whose profile runs across it (the optics' blur alone).
//
// Why: a cell the chain fill reads at its predicted place (chain_fill.cc)
// is a 5 x 5 grid sampled at predicted module centres, or its pixels fitted
// to each pattern (cell_match.cc). Where the blur along the tape passes
// about three of that cell's modules, both read E and H alike confidently
// wrong: views drawn from the SPEC with a linear blur of 1.5 and 2 modules
// at the principal point (more of the far cells' smaller ones) misread 19
// of 1,780 and 21 of 1,735 cells under 4 px a module read by their samples
// at 0.75 or more, which the acceptance rule counts at 1e-4 (bench/spec_sweep
// --motion-blur; docs/DECISIONS.md, 'Motion blur along the tape'). The
// decoder gives each such read the blur in its own modules
// (GlyphRead::blur_modules), acceptance_class demotes it and the decoder
// erases it past DecodeOptions::blur_erase_modules.
//
// The width of an edge is the contrast over its steepest slope: for a step
// blurred by a Gaussian of sigma s it is sqrt(2 pi) s, and by a box of
// length L on top of that about L once L passes 2 s. The blur's length is
// then sqrt(along^2 - across^2) of the two widths (of the frame's medians:
// a width per glyph is noisy), which is nearly L for a long blur and
// smaller than L for a short one; the rule's thresholds are set on the
// measured length (bench/spec_sweep, where the true blur is known).
#include <algorithm>
#include <cmath>
#include <tuple>
#include <vector>

#include "decode/stages.h"

namespace guidepath::decode {

namespace {

// The edge width (px) at module coordinates (u, v) on a side, read along
// the image direction of the module-frame normal (du, dv) pointing out of
// the ink: the contrast over the steepest rise of the grey level, by
// central differences over 1 px, within `reach` px either side. -1 where
// the profile leaves the image or shows no rise.
double edge_width(const cv::Mat& grey, const cv::Matx33d& image_from_module, double u, double v, double du, double dv, double contrast,
                  double reach) {
  const cv::Point2d P = apply_homography(image_from_module, u, v);
  cv::Point2d n = apply_homography(image_from_module, u + 0.5 * du, v + 0.5 * dv) - P;
  const double nl = cv::norm(n);
  if (!(nl > 1e-9)) return -1;
  n *= 1 / nl;
  constexpr double step_px = 0.5;
  const int count = static_cast<int>(std::ceil(reach / step_px));
  double prev2 = -1, prev = -1, best = 0;
  for (int j = -count - 1; j <= count + 1; ++j) {
    const double s = sample_bilinear(grey, P.x + j * step_px * n.x, P.y + j * step_px * n.y);
    if (s < 0) return -1;
    if (prev2 >= 0) best = std::max(best, s - prev2);  // the slope at the previous sample, over 2 steps = 1 px
    prev2 = prev;
    prev = s;
  }
  if (!(best > 0.05 * contrast)) return -1;
  return contrast / best;
}

double median_of(std::vector<double>& v) {
  if (v.empty()) return 0;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

// Where both bits agree (so a cell read wrong is measured as well as one
// read right): the sides of shared ink whose profile runs along the tape
// (the module columns run along it) and those whose profile runs across,
// each where the ink continues a module either way along the side (a bar's
// side, not its end, which a blur along the bar would shorten), and the
// modules that give the ink and paper levels (shared, and their neighbours
// along the tape the same: the middle of a bar along the tape, which the
// blur leaves as it is). For eh5: the spine's outer and inner sides along,
// the middle bar's two sides across.
struct SharedSides {
  struct Side {
    double u, v, du, dv;  // a point on the side (module coordinates) and its outward normal
  };
  std::vector<Side> along, across;
  std::vector<cv::Point2d> ink_at, paper_at;  // module centres
  explicit SharedSides(const GlyphTemplate& t) {
    const int M = t.modules;
    const auto ink = [&](int r, int c) { return r >= 0 && r < M && c >= 0 && c < M && t.inked(0, r, c) && t.inked(1, r, c); };
    const auto paper = [&](int r, int c) { return r < 0 || r >= M || c < 0 || c >= M || (!t.inked(0, r, c) && !t.inked(1, r, c)); };
    for (int r = 0; r < M; ++r)
      for (int c = 0; c < M; ++c) {
        if (!ink(r, c)) {
          if (paper(r, c) && paper(r, c - 1) && paper(r, c + 1)) paper_at.emplace_back(c + 0.5, r + 0.5);
          continue;
        }
        if (ink(r - 1, c) && ink(r + 1, c)) {
          if (paper(r, c - 1)) along.push_back({static_cast<double>(c), r + 0.5, -1, 0});
          if (paper(r, c + 1)) along.push_back({c + 1.0, r + 0.5, 1, 0});
        }
        if (ink(r, c - 1) && ink(r, c + 1)) {  // a bar along the tape: its middle, and its sides across
          ink_at.emplace_back(c + 0.5, r + 0.5);
          if (paper(r - 1, c)) across.push_back({c + 0.5, static_cast<double>(r), 0, -1});
          if (paper(r + 1, c)) across.push_back({c + 0.5, r + 1.0, 0, 1});
        }
      }
  }
};

}  // namespace

TapeBlur measure_tape_blur(const cv::Mat& grey, const std::vector<GlyphRead>& glyphs, const GlyphTemplate& t, int max_glyphs) {
  TapeBlur out;
  const int M = t.modules;
  if (M < 3 || M > 8) return out;
  const SharedSides& sides = per_template<SharedSides>(t);
  if (sides.along.empty() || sides.across.empty() || sides.ink_at.empty() || sides.paper_at.empty()) return out;
  // The largest glyphs, detected before read at a cell: their edges are the
  // most pixels long and the least cut by their neighbours' blurred ink
  // (cells count too: under a long blur few glyphs are detected).
  std::vector<std::tuple<bool, double, std::size_t>> by_size;
  for (std::size_t i = 0; i < glyphs.size(); ++i) {
    const GlyphRead& g = glyphs[i];
    if (g.clipped || g.far_piece || g.masked || g.module_px < kBlurMinModulePx || (g.sampled && g.confidence <= 0)) continue;
    by_size.emplace_back(g.sampled, -g.module_px, i);
  }
  std::sort(by_size.begin(), by_size.end());
  if (static_cast<int>(by_size.size()) > max_glyphs) by_size.resize(static_cast<std::size_t>(max_glyphs));
  std::vector<double> along, across;
  for (const auto& [sampled, neg_px, i] : by_size) {
    const GlyphRead& g = glyphs[i];
    const cv::Matx33d H = square_to_quad(g.corners, M);
    const auto level = [&](const std::vector<cv::Point2d>& at) {
      double sum = 0;
      for (const cv::Point2d& m : at) {
        const cv::Point2d p = apply_homography(H, m.x, m.y);
        const double s = sample_bilinear(grey, p.x, p.y);
        if (s < 0) return -1.0;
        sum += s;
      }
      return sum / static_cast<double>(at.size());
    };
    const double ink = level(sides.ink_at), paper = level(sides.paper_at);
    if (ink < 0 || paper < 0 || paper - ink < kBlurMinContrast) continue;
    const double contrast = paper - ink;
    // A third of a module either side of the edge, 1.5 to 2.5 px: a sharp
    // edge's one steep pixel where the outline or the cell's grid puts it
    // within a pixel, and the middle of a long blur's ramp (its slope is
    // the same all along it), short of the bar's other side a module away.
    const double reach = std::clamp(g.module_px / 3, 1.5, 2.5);
    bool measured = false;
    for (const auto& sd : sides.along)
      if (const double w = edge_width(grey, H, sd.u, sd.v, sd.du, sd.dv, contrast, reach); w > 0) along.push_back(w), measured = true;
    for (const auto& sd : sides.across)
      if (const double w = edge_width(grey, H, sd.u, sd.v, sd.du, sd.dv, contrast, reach); w > 0) across.push_back(w), measured = true;
    out.glyphs += measured;
  }
  if (along.size() < 3 || across.size() < 3) return out;
  out.edge_along_px = median_of(along);
  out.edge_across_px = median_of(across);
  out.along_px = std::sqrt(std::max(0.0, out.edge_along_px * out.edge_along_px - out.edge_across_px * out.edge_across_px));
  out.measured = true;
  return out;
}

}  // namespace guidepath::decode
