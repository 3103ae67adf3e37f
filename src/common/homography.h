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

// H with dst ~ H src, H(2, 2) = 1; false where the points are degenerate
// (fewer than 4, collinear, or a fit that maps a point to infinity).
// `iterations`: LM steps after the DLT (0: the DLT alone, which
// is exact for 4 points).
bool fit_homography(const cv::Point2d* src, const cv::Point2d* dst, std::size_t n, cv::Matx33d& H, int iterations = 10);
bool fit_homography(const cv::Point2f* src, const cv::Point2f* dst, std::size_t n, cv::Matx33d& H, int iterations = 10);

}  // namespace guidepath
