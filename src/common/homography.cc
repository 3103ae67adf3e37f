// Least-squares homographies (homography.h).
#include "common/homography.h"

#include <cmath>
#include <vector>

namespace guidepath {

namespace {

// Similarity taking the points' centroid to 0 and their mean distance from
// it to sqrt(2) (H&Z 4.4.4). (Scaling each axis apart, by its mean absolute
// deviation, read as many views: bench/decode_suite.)
template <class P>
bool normaliser(const P* p, std::size_t n, cv::Matx33d& T) {
  double mx = 0, my = 0;
  for (std::size_t i = 0; i < n; ++i) {
    mx += p[i].x;
    my += p[i].y;
  }
  mx /= static_cast<double>(n);
  my /= static_cast<double>(n);
  double d = 0;
  for (std::size_t i = 0; i < n; ++i) d += std::hypot(p[i].x - mx, p[i].y - my);
  d /= static_cast<double>(n);
  if (!(d > 1e-12)) return false;
  const double s = std::sqrt(2.0) / d;
  T = cv::Matx33d(s, 0, -s * mx, 0, s, -s * my, 0, 0, 1);
  return true;
}

}  // namespace

// Inverse iteration, x <- (M + eps I)^-1 x, by the Cholesky factor L once
// (M + eps I = L L^T; eps a 1e-14 of the trace keeps an exact fit's rank-8
// matrix factorable) and L^-1, so that each step is two triangular
// products and no division. Started from the column of (M + eps I)^-1
// with the largest diagonal entry (sum_i v_ij^2 / lambda_i: a column where
// the least eigenvalue's vector is not small); each step shrinks the other
// eigenvectors' share by the ratio of the least eigenvalue to theirs, so a
// DLT's well-separated least one takes two or three. Where 60 steps do
// not settle it (two nearly equal least eigenvalues), false: cv::eigen's
// Jacobi sweeps then (4.3 us a matrix, this 1-2 us).
bool least_eigenvector(const cv::Matx<double, 9, 9>& M, double v[9]) {
  double trace = 0;
  for (int k = 0; k < 9; ++k) trace += M(k, k);
  if (!(trace > 0) || !std::isfinite(trace)) return false;
  const double eps = 1e-14 * trace;
  double L[9][9] = {}, inv_diag[9];
  for (int j = 0; j < 9; ++j) {
    double d = M(j, j) + eps;
    for (int k = 0; k < j; ++k) d -= L[j][k] * L[j][k];
    if (!(d > 0)) return false;
    L[j][j] = std::sqrt(d);
    inv_diag[j] = 1 / L[j][j];
    for (int i = j + 1; i < 9; ++i) {
      double sum = M(i, j);
      for (int k = 0; k < j; ++k) sum -= L[i][k] * L[j][k];
      L[i][j] = sum * inv_diag[j];
    }
  }
  // Li = L^-1 (lower triangular), column by column.
  double Li[9][9] = {};
  for (int j = 0; j < 9; ++j) {
    Li[j][j] = inv_diag[j];
    for (int i = j + 1; i < 9; ++i) {
      double sum = 0;
      for (int k = j; k < i; ++k) sum -= L[i][k] * Li[k][j];
      Li[i][j] = sum * inv_diag[i];
    }
  }
  // (M + eps I)^-1 = Li^T Li: its diagonal, and the start.
  int start = 0;
  double best = -1;
  for (int j = 0; j < 9; ++j) {
    double d = 0;
    for (int i = j; i < 9; ++i) d += Li[i][j] * Li[i][j];
    if (d > best) {
      best = d;
      start = j;
    }
  }
  double x[9] = {}, y[9], z[9];
  x[start] = 1;
  for (int it = 0; it < 60; ++it) {
    for (int i = 0; i < 9; ++i) {  // z = Li x
      double sum = 0;
      for (int k = 0; k <= i; ++k) sum += Li[i][k] * x[k];
      z[i] = sum;
    }
    double norm = 0;
    for (int i = 0; i < 9; ++i) {  // y = Li^T z
      double sum = 0;
      for (int k = i; k < 9; ++k) sum += Li[k][i] * z[k];
      y[i] = sum;
      norm += sum * sum;
    }
    if (!(norm > 0) || !std::isfinite(norm)) return false;
    const double inv_norm = 1 / std::sqrt(norm);
    double moved = 0, flipped = 0;
    for (int i = 0; i < 9; ++i) {
      y[i] *= inv_norm;
      moved += std::abs(y[i] - x[i]);
      flipped += std::abs(y[i] + x[i]);
      x[i] = y[i];
    }
    if (it > 0 && std::min(moved, flipped) < 1e-14) {
      for (int i = 0; i < 9; ++i) v[i] = x[i];
      return true;
    }
  }
  return false;
}

namespace {

template <class P>
bool fit(const P* src, const P* dst, std::size_t n, cv::Matx33d& H, int iterations) {
  if (n < 4) return false;
  cv::Matx33d Ts, Td;
  if (!normaliser(src, n, Ts) || !normaliser(dst, n, Td)) return false;
  // Normalised points (few: the decoder's fits hold 16 to 200); b is
  // reused below for the destination about its centroid.
  thread_local std::vector<cv::Point2d> a, b;
  a.resize(n);
  b.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    a[i] = {Ts(0, 0) * src[i].x + Ts(0, 2), Ts(1, 1) * src[i].y + Ts(1, 2)};
    b[i] = {Td(0, 0) * dst[i].x + Td(0, 2), Td(1, 1) * dst[i].y + Td(1, 2)};
  }
  // DLT: h minimises |A h| with |h| = 1, the eigenvector of A^T A with the
  // least eigenvalue; two rows of A per point.
  cv::Matx<double, 9, 9> AtA = cv::Matx<double, 9, 9>::zeros();
  for (std::size_t i = 0; i < n; ++i) {
    const double x = a[i].x, y = a[i].y, u = b[i].x, v = b[i].y;
    const double r1[9] = {x, y, 1, 0, 0, 0, -u * x, -u * y, -u};
    const double r2[9] = {0, 0, 0, x, y, 1, -v * x, -v * y, -v};
    for (int r = 0; r < 9; ++r)
      for (int c = r; c < 9; ++c) AtA(r, c) += r1[r] * r1[c] + r2[r] * r2[c];
  }
  for (int r = 0; r < 9; ++r)
    for (int c = 0; c < r; ++c) AtA(r, c) = AtA(c, r);
  double h[9];
  if (!least_eigenvector(AtA, h)) {
    cv::Matx<double, 9, 1> values;
    cv::Matx<double, 9, 9> vectors;
    if (!cv::eigen(AtA, values, vectors)) return false;
    for (int k = 0; k < 9; ++k) h[k] = vectors(8, k);
  }
  cv::Matx33d Hn;
  for (int k = 0; k < 9; ++k) Hn(k / 3, k % 3) = h[k];
  // Then over the eight free entries, the residual in the destination's
  // own units (about its centroid), from the normalised source.
  const cv::Matx33d Tc(1, 0, -Td(0, 2) / Td(0, 0), 0, 1, -Td(1, 2) / Td(1, 1), 0, 0, 1);  // dst -> dst about its centroid
  Hn = Tc * Td.inv() * Hn;
  if (!(std::abs(Hn(2, 2)) > 1e-12)) return false;
  Hn *= 1 / Hn(2, 2);
  for (std::size_t i = 0; i < n; ++i) b[i] = {dst[i].x + Tc(0, 2), dst[i].y + Tc(1, 2)};
  auto cost_of = [&](const cv::Matx33d& G, double& c) {
    c = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const double w = G(2, 0) * a[i].x + G(2, 1) * a[i].y + 1;
      if (!(std::abs(w) > 1e-12)) return false;
      c += std::pow((G(0, 0) * a[i].x + G(0, 1) * a[i].y + G(0, 2)) / w - b[i].x, 2) +
           std::pow((G(1, 0) * a[i].x + G(1, 1) * a[i].y + G(1, 2)) / w - b[i].y, 2);
    }
    return true;
  };
  double c0;
  if (!cost_of(Hn, c0)) return false;
  // Levenberg-Marquardt (a step that raises the cost is retried with
  // more damping; a strip of glyphs leaves the perspective entries weakly
  // held, where an undamped step can overshoot).
  double lambda = 1e-3;
  for (int it = 0; it < iterations && n > 4 && c0 > 1e-24; ++it) {
    cv::Matx<double, 8, 8> JtJ = cv::Matx<double, 8, 8>::zeros();
    cv::Vec<double, 8> g = cv::Vec<double, 8>::all(0);
    for (std::size_t i = 0; i < n; ++i) {
      double pu, pv, ju[8], jv[8];
      homography_point_jacobian(Hn, a[i].x, a[i].y, pu, pv, ju, jv);
      const double ru = pu - b[i].x, rv = pv - b[i].y;
      for (int r = 0; r < 8; ++r) {
        g[r] -= ju[r] * ru + jv[r] * rv;
        for (int c = r; c < 8; ++c) JtJ(r, c) += ju[r] * ju[c] + jv[r] * jv[c];
      }
    }
    for (int r = 0; r < 8; ++r)
      for (int c = 0; c < r; ++c) JtJ(r, c) = JtJ(c, r);
    bool improved = false;
    double gain = 0;
    for (int tries = 0; tries < 8 && !improved; ++tries) {
      cv::Matx<double, 8, 8> A = JtJ;
      for (int k = 0; k < 8; ++k) A(k, k) *= 1 + lambda;
      cv::Vec<double, 8> d;
      double c1;
      cv::Matx33d Hc = Hn;
      if (cv::solve(A, g, d, cv::DECOMP_CHOLESKY)) {
        for (int k = 0; k < 8; ++k) Hc(k / 3, k % 3) += d[k];
        if (cost_of(Hc, c1) && c1 < c0) {
          gain = c0 - c1;
          Hn = Hc;
          c0 = c1;
          lambda = std::max(lambda / 10, 1e-9);
          improved = true;
          break;
        }
      }
      lambda *= 10;
    }
    if (!improved || gain < 1e-12 * c0) break;  // at the minimum
  }
  H = Tc.inv() * Hn * Ts;
  if (!(std::abs(H(2, 2)) > 1e-300)) return false;
  H *= 1 / H(2, 2);
  for (int k = 0; k < 9; ++k)
    if (!std::isfinite(H(k / 3, k % 3))) return false;
  return true;
}

}  // namespace

bool fit_homography(const cv::Point2d* src, const cv::Point2d* dst, std::size_t n, cv::Matx33d& H, int iterations) {
  return fit(src, dst, n, H, iterations);
}

bool fit_homography(const cv::Point2f* src, const cv::Point2f* dst, std::size_t n, cv::Matx33d& H, int iterations) {
  return fit(src, dst, n, H, iterations);
}

}  // namespace guidepath
