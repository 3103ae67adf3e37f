// A glyph cell read by fitting every pixel of it to each pattern as the
// camera would image it (a matched filter), for cells too small for one
// sample a module: at 1.5-2.5 px a module under blur a module's centre
// holds as much of its neighbours as of itself, and the sampled read
// (read_cell_at) finds no glyph in half the cells that hold one
// (docs/DECISIONS.md, "Small cells read by their pixels").
//
// Model: grey(p) = a + slope * K_T(p), K_T the pattern's ink coverage at
// pixel p blurred by a Gaussian of sigma_px (image; a pixel's own box adds
// 1/12 px^2), carried to module units through the cell's homography at its
// centre (so the blur is wider along a foreshortened axis). The module
// axes' blur is taken separable (the covariance's diagonal), so K_T is a
// sum over inked modules of a column weight times a row weight, each a
// difference of two normal CDFs. For each pattern the fit's residual is
// minimised over the grid's shift and the blur; the read is the pattern of
// least residual, its statistic the other bit's least residual less it, in
// units of the noise variance the best fit leaves (twice the log
// likelihood ratio for Gaussian noise).
#include <algorithm>
#include <array>
#include <cmath>
#include <memory>
#include <vector>

#include "decode/stages.h"

namespace guidepath::decode {

namespace {

// Normal CDF by table: the fit evaluates twelve a pixel per shift and blur.
struct NormalCdf {
  static constexpr double kRange = 6, kStep = 1.0 / 64;
  std::array<double, 769> table{};
  NormalCdf() {
    for (std::size_t i = 0; i < table.size(); ++i) table[i] = 0.5 * std::erfc(-(-kRange + static_cast<double>(i) * kStep) / std::sqrt(2.0));
  }
  double operator()(double x) const {
    if (x <= -kRange) return 0;
    if (x >= kRange) return 1;
    const double f = (x + kRange) / kStep;
    const auto i = static_cast<std::size_t>(f);
    const double w = f - static_cast<double>(i);
    return table[i] + w * (table[std::min(i + 1, table.size() - 1)] - table[i]);
  }
};

const NormalCdf& normal_cdf() {
  static const NormalCdf cdf;
  return cdf;
}

// The patterns a cell may hold (cell_patterns), and their rows.
struct Patterns {
  static constexpr std::size_t kMax = 4;
  std::vector<std::vector<std::vector<bool>>> ink;
  std::vector<int> bit;
  std::vector<std::vector<bool>> rows;               // the distinct rows of all patterns
  std::vector<std::vector<std::size_t>> row_of;      // [pattern][r]: its row in `rows`
  explicit Patterns(const GlyphTemplate& t) {
    cell_patterns(t, ink, bit);
    for (const auto& pat : ink) {
      row_of.emplace_back();
      for (const auto& row : pat) {
        auto it = std::find(rows.begin(), rows.end(), row);
        if (it == rows.end()) it = rows.insert(rows.end(), row);
        row_of.back().push_back(static_cast<std::size_t>(it - rows.begin()));
      }
    }
  }
};

struct Pixel {
  double u, v, grey;
};

}  // namespace

void cell_patterns(const GlyphTemplate& t, std::vector<std::vector<std::vector<bool>>>& ink, std::vector<int>& bit) {
  const int M = t.modules;
  ink = {t.ink[0], t.ink[1]};
  bit = {0, 1};
  for (int b = 0; b < 2; ++b) {
    std::vector<std::vector<bool>> turned(static_cast<std::size_t>(M), std::vector<bool>(static_cast<std::size_t>(M)));
    for (int r = 0; r < M; ++r)
      for (int c = 0; c < M; ++c) turned[static_cast<std::size_t>(r)][static_cast<std::size_t>(c)] = t.inked(b, M - 1 - r, M - 1 - c);
    if (turned != t.ink[0] && turned != t.ink[1]) {
      ink.push_back(turned);
      bit.push_back(b);
    }
  }
}

CellMatch match_cell(const cv::Mat& grey, const std::array<cv::Point2d, 4>& q, const GlyphTemplate& t, const CellMatchOptions& o) {
  CellMatch out;
  const int M = t.modules;
  if (M > 8) return out;
  const cv::Matx33d H = square_to_quad(q, M);
  const cv::Matx33d Hinv = H.inv();
  // The pixels whose centres lie within `margin` modules of the cell
  // (quiet zone: 2 modules across, 3 along to the next glyph).
  const double margin = o.margin_modules;
  double x0 = 1e18, y0 = 1e18, x1 = -1e18, y1 = -1e18;
  for (const auto& [mu, mv] : {std::pair{-margin, -margin}, {M + margin, -margin}, {M + margin, M + margin}, {-margin, M + margin}}) {
    const cv::Vec3d h = H * cv::Vec3d(mu, mv, 1);
    if (h[2] <= 0) return out;
    x0 = std::min(x0, h[0] / h[2]);
    x1 = std::max(x1, h[0] / h[2]);
    y0 = std::min(y0, h[1] / h[2]);
    y1 = std::max(y1, h[1] / h[2]);
  }
  if (!(std::isfinite(x0) && std::isfinite(y0) && std::isfinite(x1) && std::isfinite(y1))) return out;
  if (x0 < 0 || y0 < 0 || x1 > grey.cols - 1 || y1 > grey.rows - 1) return out;  // cut by the border: the sampled read handles it
  if ((x1 - x0) * (y1 - y0) > o.max_pixels) return out;
  thread_local std::vector<Pixel> px;
  px.clear();
  for (int y = static_cast<int>(std::ceil(y0)); y <= static_cast<int>(y1); ++y) {
    const auto* row = grey.ptr<unsigned char>(y);
    for (int x = static_cast<int>(std::ceil(x0)); x <= static_cast<int>(x1); ++x) {
      const cv::Vec3d m = Hinv * cv::Vec3d(x, y, 1);
      if (m[2] == 0) continue;
      const double u = m[0] / m[2], v = m[1] / m[2];
      if (u < -margin || v < -margin || u > M + margin || v > M + margin) continue;
      px.push_back({u, v, static_cast<double>(row[x])});
    }
  }
  const auto n = static_cast<double>(px.size());
  if (px.size() < 16) return out;
  double si = 0, sii = 0;
  for (const Pixel& p : px) {
    si += p.grey;
    sii += p.grey * p.grey;
  }
  const double var_i = sii - si * si / n;
  // The cell's Jacobian (module -> pixel) at its centre.
  const double c0 = 0.5 * M, e = 0.5;
  const cv::Point2d pc = apply_homography(H, c0, c0), pu = apply_homography(H, c0 + e, c0), pv = apply_homography(H, c0, c0 + e);
  const double j00 = (pu.x - pc.x) / e, j10 = (pu.y - pc.y) / e, j01 = (pv.x - pc.x) / e, j11 = (pv.y - pc.y) / e;
  const double det = j00 * j11 - j01 * j10;
  if (std::abs(det) < 1e-9) return out;
  // J^-1 (rows a, b); the module covariance J^-1 s^2 J^-T's diagonal.
  const double a0 = j11 / det, a1 = -j01 / det, b0 = -j10 / det, b1 = j00 / det;
  const NormalCdf& cdf = normal_cdf();
  const Patterns& pats = per_template<Patterns>(t);
  const std::size_t np = pats.ink.size(), nrows = pats.rows.size();
  if (np > Patterns::kMax) return out;
  std::array<double, Patterns::kMax> best{}, best_slope{}, best_u{}, best_v{};
  best.fill(1e300);
  // The column weights enter through each distinct row's coverage, which
  // depends on the shift along (i) only; the row weights on the shift across
  // (j) only: both cached per shift for the blur at hand.
  const int Q = std::clamp(o.max_shift_quarters, 0, 3);
  const std::size_t npx = px.size(), W = static_cast<std::size_t>(M);
  thread_local std::vector<double> row_cache, wr_cache;
  row_cache.resize(7 * npx * nrows);
  wr_cache.resize(7 * npx * W);
  bool row_ok[7] = {}, wr_ok[7] = {};
  double cached_sigma = -1;
  // Residual of each pattern at shift (i, j) quarter modules and blur
  // sigma_px; returns the least.
  auto fit = [&](int i, int j, double sigma_px) {
    if (sigma_px != cached_sigma) {
      std::fill(row_ok, row_ok + 7, false);
      std::fill(wr_ok, wr_ok + 7, false);
      cached_sigma = sigma_px;
    }
    const double s2 = sigma_px * sigma_px + 1.0 / 12;
    const double iu = 1 / std::sqrt(s2 * (a0 * a0 + a1 * a1)), iv = 1 / std::sqrt(s2 * (b0 * b0 + b1 * b1));
    const double du = 0.25 * i, dv = 0.25 * j;
    double* rows = &row_cache[static_cast<std::size_t>(i + Q) * npx * nrows];
    double* wrs = &wr_cache[static_cast<std::size_t>(j + Q) * npx * W];
    if (!row_ok[i + Q]) {
      row_ok[i + Q] = true;
      double wc[8];
      for (std::size_t k = 0; k < npx; ++k) {
        const double u = px[k].u - du;
        double prev = cdf(-u * iu);
        for (int c = 0; c < M; ++c) {
          const double nu = cdf((c + 1 - u) * iu);
          wc[c] = nu - prev;
          prev = nu;
        }
        for (std::size_t d = 0; d < nrows; ++d) {
          double x = 0;
          for (int c = 0; c < M; ++c)
            if (pats.rows[d][static_cast<std::size_t>(c)]) x += wc[c];
          rows[k * nrows + d] = x;
        }
      }
    }
    if (!wr_ok[j + Q]) {
      wr_ok[j + Q] = true;
      for (std::size_t k = 0; k < npx; ++k) {
        const double v = px[k].v - dv;
        double prev = cdf(-v * iv);
        for (int r = 0; r < M; ++r) {
          const double nv = cdf((r + 1 - v) * iv);
          wrs[k * W + static_cast<std::size_t>(r)] = nv - prev;
          prev = nv;
        }
      }
    }
    std::array<double, Patterns::kMax> sk{}, skk{}, sik{};
    for (std::size_t k = 0; k < npx; ++k) {
      const double* rv = &rows[k * nrows];
      const double* wr = &wrs[k * W];
      const double grey_k = px[k].grey;
      for (std::size_t pt = 0; pt < np; ++pt) {
        const std::size_t* ro = pats.row_of[pt].data();
        double K = 0;
        for (std::size_t r = 0; r < W; ++r) K += wr[r] * rv[ro[r]];
        sk[pt] += K;
        skk[pt] += K * K;
        sik[pt] += K * grey_k;
      }
    }
    double least = 1e300;
    for (std::size_t pt = 0; pt < np; ++pt) {
      const double var_k = skk[pt] - sk[pt] * sk[pt] / n, cov = sik[pt] - sk[pt] * si / n;
      if (var_k <= 1e-9) continue;
      const double slope = cov / var_k;
      // Ink darker than paper (the decoder reads the inverted image for
      // light-on-dark): a fit of the other sign is no glyph of this pattern.
      const double rss = slope < 0 ? var_i - cov * cov / var_k : var_i;
      if (rss < best[pt]) {
        best[pt] = rss;
        best_slope[pt] = slope;
        best_u[pt] = du;
        best_v[pt] = dv;
      }
      least = std::min(least, rss);
    }
    return least;
  };
  // Shifts coarse to fine, as read_cell_at: every other quarter, then
  // uphill from the best, at the middle blur; then the other blurs at the
  // best shift, and uphill again at the best of them. The path follows the
  // best pattern at each step, so it favours no bit.
  const auto& sigmas = o.sigmas_px;
  if (sigmas.empty()) return out;
  double memo[7][7];
  bool done[7][7];
  int bi = 0, bj = 0;
  double b = 1e300;
  auto uphill = [&](double sigma_px) {
    auto score = [&](int i, int j) {
      if (!done[i + Q][j + Q]) {
        done[i + Q][j + Q] = true;
        memo[i + Q][j + Q] = fit(i, j, sigma_px) + 1e-9 * (std::abs(i) + std::abs(j));
      }
      return memo[i + Q][j + Q];
    };
    for (bool moved = true; moved;) {
      moved = false;
      const int ci = bi, cj = bj;
      for (int di = -1; di <= 1; ++di)
        for (int dj = -1; dj <= 1; ++dj) {
          const int i = ci + di, j = cj + dj;
          if ((di == 0 && dj == 0) || std::abs(i) > Q || std::abs(j) > Q) continue;
          const double sc = score(i, j);
          if (sc < b) {
            b = sc;
            bi = i;
            bj = j;
            moved = true;
          }
        }
    }
  };
  const double mid = sigmas[sigmas.size() / 2];
  std::fill(&done[0][0], &done[0][0] + 49, false);
  for (int i = -Q; i <= Q; ++i)
    for (int j = -Q; j <= Q; ++j)
      if (i % 2 == 0 && j % 2 == 0) {
        const double sc = fit(i, j, mid) + 1e-9 * (std::abs(i) + std::abs(j));
        done[i + Q][j + Q] = true;
        memo[i + Q][j + Q] = sc;
        if (sc < b) {
          b = sc;
          bi = i;
          bj = j;
        }
      }
  // A blank or covered cell (an occluder, past the tape's end) fits no
  // pattern well at any shift of the coarse grid: not worth the rest.
  if (var_i <= 0 || 1 - b / var_i < o.coarse_min_explained) return out;
  uphill(mid);
  double best_sigma = mid, bs = b;
  for (const double sg : sigmas) {
    if (sg == mid) continue;
    const double sc = fit(bi, bj, sg);
    if (sc < bs) {
      bs = sc;
      best_sigma = sg;
    }
  }
  if (best_sigma != mid) {
    std::fill(&done[0][0], &done[0][0] + 49, false);
    done[bi + Q][bj + Q] = true;
    memo[bi + Q][bj + Q] = b = bs;
    uphill(best_sigma);
  }
  std::size_t k1 = 0;
  for (std::size_t k = 1; k < np; ++k)
    if (best[k] < best[k1]) k1 = k;
  double other = 1e300;
  for (std::size_t k = 0; k < np; ++k)
    if (pats.bit[k] != pats.bit[k1]) other = std::min(other, best[k]);
  const double dof = std::max(1.0, n - 4);
  const double noise = std::max(best[k1] / dof, o.min_noise_var);
  out.contrast = -best_slope[k1];
  out.explained = var_i > 0 ? 1 - best[k1] / var_i : 0;
  out.statistic = (other - best[k1]) / noise;
  out.shift_u = best_u[k1];
  out.shift_v = best_v[k1];
  out.bit = pats.bit[k1];
  out.turned = k1 >= 2;
  out.present = true;
  return out;
}

}  // namespace guidepath::decode
