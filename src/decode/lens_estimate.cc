// Without a camera file, the lens's radial distortion from the tape itself
// (a plumb-line estimate): the floor is a plane and the layout gives each
// corner's floor position, so the corners seen must be one homography of
// them; a lens bends that map radially about the principal point. The
// homography (8 parameters) and one radial term are fitted together to the
// chain's corners by Gauss-Newton:
//   u_i(d) = c + (p_i - c) (1 + d |p_i - c|^2 / R^2),   G F_i ~ u_i(d),
// with c the frame's centre (taken for the principal point, as everywhere
// without a camera file), R its half diagonal (d is the radial shift at the
// frame's corner, as DecodeOptions::nominal_pose_distortions), F_i the
// floor points and p_i the corners seen, each weighted by its expected
// error. The term is kept only where the fit tells it from zero by
// lens_min_z standard deviations (scaled by the fit's reduced chi-square,
// so that a wrong model's residuals do not make it look surer).
#include <cmath>
#include <opencv2/core.hpp>

#include "decode/stages.h"

namespace guidepath::decode {

namespace {

// One Gauss-Newton pass over the 9 parameters (G with g33 = 1, then d):
// the normal equations and the weighted squared residual at the current
// parameters. A point's x residual depends on g11 g12 g13 g31 g32 d, its y
// residual on g21 g22 g23 g31 g32 d: each adds a 6 x 6 block.
double normal_equations(const std::vector<cv::Point2d>& floor, const std::vector<cv::Point2d>& seen, const std::vector<double>& rho,
                        const std::vector<double>& weight, const cv::Point2d& c, const cv::Matx33d& G, double d, cv::Matx<double, 9, 9>& A,
                        cv::Matx<double, 9, 1>& b) {
  static constexpr int kX[6] = {0, 1, 2, 6, 7, 8}, kY[6] = {3, 4, 5, 6, 7, 8};
  A = cv::Matx<double, 9, 9>::zeros();
  b = cv::Matx<double, 9, 1>::zeros();
  double chi2 = 0;
  for (std::size_t i = 0; i < floor.size(); ++i) {
    const double X = floor[i].x, Y = floor[i].y;
    const double hx = G(0, 0) * X + G(0, 1) * Y + G(0, 2), hy = G(1, 0) * X + G(1, 1) * Y + G(1, 2), hw = G(2, 0) * X + G(2, 1) * Y + G(2, 2);
    if (!(std::abs(hw) > 1e-12)) return -1;
    const double iw = 1 / hw, px = hx * iw, py = hy * iw;
    const cv::Point2d q = seen[i] - c, u = c + q * (1 + d * rho[i]);
    const double ex = px - u.x, ey = py - u.y, w = weight[i];
    chi2 += w * (ex * ex + ey * ey);
    // d(px) / d(g11 g12 g13 g31 g32 d), d(py) / d(g21 g22 g23 g31 g32 d).
    const double jx[6] = {X * iw, Y * iw, iw, -px * X * iw, -px * Y * iw, -q.x * rho[i]};
    const double jy[6] = {X * iw, Y * iw, iw, -py * X * iw, -py * Y * iw, -q.y * rho[i]};
    for (int a = 0; a < 6; ++a) {
      b(kX[a]) += w * jx[a] * ex;
      b(kY[a]) += w * jy[a] * ey;
      for (int k = 0; k <= a; ++k) {
        A(kX[a], kX[k]) += w * jx[a] * jx[k];
        A(kY[a], kY[k]) += w * jy[a] * jy[k];
      }
    }
  }
  for (int a = 0; a < 9; ++a)
    for (int k = a + 1; k < 9; ++k) A(a, k) = A(k, a);
  return chi2;
}

// Gauss-Newton from (G, d), at most four passes (the start is the chain's
// own fit, d = 0: the problem is nearly linear there); returns the
// chi-square of the last pass (negative where it fails) and leaves its
// normal matrix in A for the covariance.
double fit(const std::vector<cv::Point2d>& floor, const std::vector<cv::Point2d>& seen, const std::vector<double>& rho, const std::vector<double>& weight,
           const cv::Point2d& c, cv::Matx33d& G, double& d, cv::Matx<double, 9, 9>& A, double& chi2_start) {
  cv::Matx<double, 9, 1> b;
  double chi2 = -1;
  for (int it = 0; it < 4; ++it) {
    chi2 = normal_equations(floor, seen, rho, weight, c, G, d, A, b);
    if (chi2 < 0) return -1;
    if (it == 0) chi2_start = chi2;
    cv::Matx<double, 9, 1> step;
    if (!cv::solve(A, -b, step, cv::DECOMP_CHOLESKY)) return -1;
    G(0, 0) += step(0), G(0, 1) += step(1), G(0, 2) += step(2);
    G(1, 0) += step(3), G(1, 1) += step(4), G(1, 2) += step(5);
    G(2, 0) += step(6), G(2, 1) += step(7);
    d += step(8);
    if (std::abs(step(8)) < 1e-4) break;  // the frame's corner within 0.1 px
  }
  return chi2;
}

}  // namespace

LensEstimate estimate_radial_distortion(const std::vector<cv::Point2f>& floor_pts, const std::vector<cv::Point2f>& seen_pts,
                                        const std::vector<double>& sigma_px, const cv::Point2d& floor_mean, const cv::Matx33d& image_from_floor,
                                        const cv::Point2d& centre, double half_diagonal_px) {
  LensEstimate out;
  const std::size_t n = floor_pts.size();
  if (n < 12 || seen_pts.size() != n || sigma_px.size() != n || !(half_diagonal_px > 0)) return out;
  std::vector<cv::Point2d> floor(n), seen(n);
  std::vector<double> rho(n), weight(n);
  const double R2 = half_diagonal_px * half_diagonal_px;
  for (std::size_t i = 0; i < n; ++i) {
    floor[i] = cv::Point2d(floor_pts[i].x - floor_mean.x, floor_pts[i].y - floor_mean.y);
    seen[i] = cv::Point2d(seen_pts[i].x, seen_pts[i].y);
    const cv::Point2d q = seen[i] - centre;
    rho[i] = q.dot(q) / R2;
    weight[i] = 1 / (sigma_px[i] * sigma_px[i]);
  }
  if (!(std::abs(image_from_floor(2, 2)) > 1e-300)) return out;
  cv::Matx<double, 9, 9> A;
  cv::Matx33d G = image_from_floor * (1 / image_from_floor(2, 2));
  double d = 0;
  out.chi2_with = fit(floor, seen, rho, weight, centre, G, d, A, out.chi2_without);
  if (out.chi2_with < 0 || !std::isfinite(d)) return out;
  const cv::Matx<double, 9, 9> cov = A.inv(cv::DECOMP_CHOLESKY);
  const double dof = 2.0 * static_cast<double>(n) - 9;
  const double scale = std::max(1.0, out.chi2_with / dof);
  if (!(cov(8, 8) > 0)) return out;
  out.ok = true;
  out.d = d;
  out.sigma_d = std::sqrt(cov(8, 8) * scale);
  out.image_from_floor = G;
  return out;
}

std::vector<cv::Point2f> undistort_radial(const std::vector<cv::Point2f>& seen, double d, const cv::Point2d& centre, double half_diagonal_px) {
  std::vector<cv::Point2f> out(seen.size());
  const double R2 = half_diagonal_px * half_diagonal_px;
  for (std::size_t i = 0; i < seen.size(); ++i) {
    const cv::Point2d q = cv::Point2d(seen[i].x, seen[i].y) - centre;
    const cv::Point2d u = centre + q * (1 + d * q.dot(q) / R2);
    out[i] = cv::Point2f(static_cast<float>(u.x), static_cast<float>(u.y));
  }
  return out;
}

}  // namespace guidepath::decode
