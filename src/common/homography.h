#pragma once
// Least-squares plane-to-plane homographies for the decoder's inner loops:
// the normalised DLT (Hartley & Zisserman, Algorithm 4.2), then
// Levenberg-Marquardt on the reprojection error in the destination plane, the
// quantity cv::findHomography(method 0) minimises with its LM. Fixed-size
// matrices only: the decoder fits one per predicted cell and per chain, and
// OpenCV's allocations and generic solvers cost 15 % of a downward head's
// frame (perf, BM_DecodeHead).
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

}  // namespace guidepath
