#pragma once
// Least-squares plane-to-plane homographies for the decoder's inner loops:
// the normalised DLT (Hartley & Zisserman, Algorithm 4.2), then
// Levenberg-Marquardt on the reprojection error in the destination plane, the
// quantity cv::findHomography(method 0) minimises with its LM. Fixed-size
// matrices only: the decoder fits one per predicted cell and per chain, and
// OpenCV's allocations and generic solvers cost 15 % of a downward head's
// frame (perf, BM_DecodeHead).
#include <cmath>
#include <cstddef>
#include <opencv2/core.hpp>

namespace guidepath {

// The point (pu, pv) = G (x, y) and its derivatives by G's eight free
// entries (row-major, G(2, 2) = 1): the rows of the Jacobian of a fit.
inline void homography_point_jacobian(const cv::Matx33d& G, double x, double y, double& pu, double& pv, double ju[8], double jv[8]) {
  const double w = G(2, 0) * x + G(2, 1) * y + 1;
  pu = (G(0, 0) * x + G(0, 1) * y + G(0, 2)) / w;
  pv = (G(1, 0) * x + G(1, 1) * y + G(1, 2)) / w;
  const double a[8] = {x / w, y / w, 1 / w, 0, 0, 0, -pu * x / w, -pu * y / w};
  const double b[8] = {0, 0, 0, x / w, y / w, 1 / w, -pv * x / w, -pv * y / w};
  for (int k = 0; k < 8; ++k) {
    ju[k] = a[k];
    jv[k] = b[k];
  }
}

// The unit eigenvector of a symmetric positive semi-definite 9 x 9
// matrix's least eigenvalue (the DLT's solution), up to sign; false where
// the two least eigenvalues are too close to tell apart by inverse
// iteration (then cv::eigen).
bool least_eigenvector(const cv::Matx<double, 9, 9>& M, double v[9]);

// H with dst ~ H src, H(2, 2) = 1; false where the points are degenerate
// (fewer than 4, collinear, or a fit that maps a point to infinity).
// `iterations`: LM steps after the DLT (0: the DLT alone, which
// is exact for 4 points).
bool fit_homography(const cv::Point2d* src, const cv::Point2d* dst, std::size_t n, cv::Matx33d& H, int iterations = 10);
bool fit_homography(const cv::Point2f* src, const cv::Point2f* dst, std::size_t n, cv::Matx33d& H, int iterations = 10);

// A symmetric matrix summed in its upper triangle only (half the products
// of J^T J's accumulation; a product and its mirror are the same number):
// the lower triangle copied from it.
template <int N>
void mirror_upper(cv::Matx<double, N, N>& A) {
  for (int r = 1; r < N; ++r)
    for (int c = 0; c < r; ++c) A(r, c) = A(c, r);
}

// The inverse of a symmetric positive definite matrix (a fit's normal
// matrix J^T J) by its Cholesky factor, for the error figures computed
// from it on every frame: cv::invert's DECOMP_SVD (one-sided Jacobi) took
// 4 % of a downward head's frame for the 8 x 8 inverses of the guard's
// figures and the outline growth (decoder.cc; the pose's 6 x 6 too).
// Returns false (inv untouched) where a pivot falls below 1e-8 of its own
// diagonal entry (what is left of that parameter's information once the
// ones before it are fitted: the test is the same whatever the parameters'
// units): the matrix is near singular, and the caller's cv::invert with
// DECOMP_SVD (a pseudo-inverse) gives what it gave before. Above that the
// two inverses agree to rounding (tested).
template <int N>
bool invert_spd(const cv::Matx<double, N, N>& A, cv::Matx<double, N, N>& inv) {
  double L[N][N] = {};
  for (int j = 0; j < N; ++j) {
    if (!(A(j, j) > 0) || !std::isfinite(A(j, j))) return false;
    double d = A(j, j);
    for (int k = 0; k < j; ++k) d -= L[j][k] * L[j][k];
    if (!(d > 1e-8 * A(j, j))) return false;
    L[j][j] = std::sqrt(d);
    for (int i = j + 1; i < N; ++i) {
      double s = A(i, j);
      for (int k = 0; k < j; ++k) s -= L[i][k] * L[j][k];
      L[i][j] = s / L[j][j];
    }
  }
  // Li = L^-1 (lower triangular), then inv = Li^T Li.
  double Li[N][N] = {};
  for (int j = 0; j < N; ++j) {
    Li[j][j] = 1 / L[j][j];
    for (int i = j + 1; i < N; ++i) {
      double s = 0;
      for (int k = j; k < i; ++k) s -= L[i][k] * Li[k][j];
      Li[i][j] = s / L[i][i];
    }
  }
  for (int r = 0; r < N; ++r)
    for (int c = r; c < N; ++c) {
      double s = 0;
      for (int k = c; k < N; ++k) s += Li[k][r] * Li[k][c];
      inv(r, c) = inv(c, r) = s;
    }
  return true;
}

// A fit's normal matrix inverted: by invert_spd where it takes it, else by
// cv::invert's DECOMP_SVD (the pseudo-inverse of a nearly singular one);
// false where even that finds it singular.
template <int N>
bool invert_normal_matrix(const cv::Matx<double, N, N>& A, cv::Matx<double, N, N>& inv) {
  return invert_spd(A, inv) || cv::invert(A, inv, cv::DECOMP_SVD) > 0;
}

}  // namespace guidepath
