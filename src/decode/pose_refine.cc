// The calibrated camera's pose from all glyph corners, weighted: planar PnP
// (IPPE) to start, then Gauss-Newton on the reprojection error with each
// corner weighted by how well its glyph's size lets it be found, and Huber
// weights against corners that are off by far more than that.
//
// The covariance of (rvec, tvec) comes out of the same normal matrix, with
// the corners' systematic error added (the camera block's sigmas:
// decoder.cc's set_pose_sigmas; docs/DECISIONS.md, 'The camera pose's
// sigmas').
//
// Why weighted: a forward camera's far glyphs, the small ones, and a glyph
// cut by the image border are the long lever arm of the rotation about the
// tape's axis that a narrow strip of points hardly fixes; unweighted (OpenCV's
// solvePnPRefineLM) they set the yaw's scatter (bench/selfcal_suite; the
// weights: decoder.cc's corner_sigma_px).
#include <algorithm>
#include <array>
#include <cmath>
#include <opencv2/calib3d.hpp>

#include "decode/stages.h"

namespace guidepath::decode {

bool camera_pose_weighted(const std::vector<cv::Point3f>& floor_pts, const std::vector<cv::Point2f>& image_px, const std::vector<double>& sigma_px,
                          const cv::Matx33d& K, const cv::Mat& dist, cv::Vec3d& rvec, cv::Vec3d& tvec, cv::Matx66d* covariance,
                          const std::vector<std::array<cv::Point2d, 3>>* corner_bias_px) {
  const std::size_t n = floor_pts.size();
  if (n < 4 || image_px.size() != n || sigma_px.size() != n) return false;
  if (!cv::solvePnP(floor_pts, image_px, K, dist, rvec, tvec, false, cv::SOLVEPNP_IPPE)) return false;
  std::vector<cv::Point2d> proj;
  cv::Mat J;
  std::vector<cv::Point3d> obj(floor_pts.begin(), floor_pts.end());
  cv::Matx66d A;
  std::vector<double> weight(n, 0.0);  // each corner's at the last linearisation
  double chi2 = 0;  // the weighted squared residuals at the last linearisation
  for (int it = 0; it < 12; ++it) {
    cv::projectPoints(obj, rvec, tvec, K, dist, proj, J);
    A = cv::Matx66d::zeros();
    chi2 = 0;
    cv::Vec6d b = cv::Vec6d::all(0);
    for (std::size_t k = 0; k < n; ++k) {
      const double ex = proj[k].x - image_px[k].x, ey = proj[k].y - image_px[k].y;
      const double e = std::hypot(ex, ey) / sigma_px[k];
      // Huber at 3 sigma.
      const double w = (e <= 3 ? 1.0 : 3.0 / e) / (sigma_px[k] * sigma_px[k]);
      chi2 += w * (ex * ex + ey * ey);
      weight[k] = w;
      for (int r = 0; r < 2; ++r) {
        const double* jr = J.ptr<double>(static_cast<int>(2 * k + static_cast<std::size_t>(r)));
        const double er = r == 0 ? ex : ey;
        for (int a = 0; a < 6; ++a) {
          b[a] += w * jr[a] * er;
          for (int c = 0; c < 6; ++c) A(a, c) += w * jr[a] * jr[c];
        }
      }
    }
    cv::Vec6d d;
    if (!cv::solve(A, -b, d, cv::DECOMP_CHOLESKY)) return false;
    rvec += cv::Vec3d(d[0], d[1], d[2]);
    tvec += cv::Vec3d(d[3], d[4], d[5]);
    if (cv::norm(d) < 1e-9) break;
  }
  for (int k = 0; k < 3; ++k)
    if (!std::isfinite(rvec[k]) || !std::isfinite(tvec[k])) return false;
  if (covariance) {
    // The inverse of the weighted normal matrix is the covariance where the
    // corners err by their sigma_px; where they scatter more (a lens
    // calibrated less well than the weights assume, blur) the residuals
    // scale it up, never down.
    cv::Matx66d inv;
    if (cv::invert(A, inv, cv::DECOMP_CHOLESKY) == 0) return false;
    const double dof = std::max(1.0, 2.0 * static_cast<double>(n) - 6);
    *covariance = inv * std::max(1.0, chi2 / dof);
    // The corners' systematic error, as self_calibrate.cc adds it: each of
    // the three outline-growth modes' shift of the fit, A^-1 J^T W d, at
    // half the guard's figure, as one more standard deviation.
    if (corner_bias_px && corner_bias_px->size() == n) {
      cv::projectPoints(obj, rvec, tvec, K, dist, proj, J);
      for (int mode = 0; mode < 3; ++mode) {
        cv::Vec6d jd = cv::Vec6d::all(0);
        for (std::size_t k = 0; k < n; ++k) {
          const cv::Point2d& d = (*corner_bias_px)[k][static_cast<std::size_t>(mode)];
          for (int r = 0; r < 2; ++r) {
            const double* jr = J.ptr<double>(static_cast<int>(2 * k + static_cast<std::size_t>(r)));
            for (int a = 0; a < 6; ++a) jd[a] += weight[k] * jr[a] * (r == 0 ? d.x : d.y);
          }
        }
        const cv::Vec6d dp = inv * jd * kCornerBiasAsSigma;
        *covariance += dp * dp.t();
      }
    }
  }
  return true;
}

}  // namespace guidepath::decode
