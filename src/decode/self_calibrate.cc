// Focal length and pose from the glyphs of one frame (self_calibrate.h).
#include "decode/self_calibrate.h"

#include <algorithm>
#include <cmath>
#include <opencv2/calib3d.hpp>

#include "common/error.h"
#include "common/format.h"
#include "common/rectangle.h"

namespace guidepath::decode {

void SelfCalibrationOptions::check() const {
  if (!(max_focal_sigma > 0 && max_focal_sigma < 1)) throw InputError("self-calibration: max_focal_sigma must be in (0, 1)");
  if (!(min_corner_sigma_px >= 0)) throw InputError("self-calibration: min_corner_sigma_px must be >= 0");
}

namespace {

struct Problem {
  const std::vector<cv::Point2d>& floor;
  const std::vector<cv::Point2d>& image;
  cv::Vec2d pp;
};

// Residuals (pixels) of p = (rvec, t, log f) or (rvec, t) with f fixed.
void residuals(const Problem& pr, const double* p, int np, double fixed_f, std::vector<double>& out) {
  cv::Matx33d R;
  cv::Rodrigues(cv::Vec3d(p[0], p[1], p[2]), R);
  const double f = np == 7 ? std::exp(p[6]) : fixed_f;
  out.resize(2 * pr.floor.size());
  for (std::size_t k = 0; k < pr.floor.size(); ++k) {
    const cv::Vec3d X = R * cv::Vec3d(pr.floor[k].x, pr.floor[k].y, 0) + cv::Vec3d(p[3], p[4], p[5]);
    const double z = X[2] > 1e-9 ? X[2] : 1e-9;
    out[2 * k] = f * X[0] / z + pr.pp[0] - pr.image[k].x;
    out[2 * k + 1] = f * X[1] / z + pr.pp[1] - pr.image[k].y;
  }
}

double cost(const std::vector<double>& r) {
  double c = 0;
  for (double x : r) c += x * x;
  return c;
}

// Levenberg-Marquardt with a forward-difference Jacobian; returns J^T J at the optimum.
cv::Mat refine(const Problem& pr, double* p, int np, double fixed_f, double& final_cost) {
  std::vector<double> r0, r1;
  residuals(pr, p, np, fixed_f, r0);
  double c0 = cost(r0), lambda = 1e-3;
  cv::Mat JtJ;
  const int m = static_cast<int>(r0.size());
  for (int it = 0; it < 20; ++it) {
    cv::Mat J(m, np, CV_64F);
    for (int k = 0; k < np; ++k) {
      double pk[7];
      std::copy(p, p + np, pk);
      const double h = 1e-6 * std::max(1.0, std::abs(p[k]));
      pk[k] += h;
      residuals(pr, pk, np, fixed_f, r1);
      for (int i = 0; i < m; ++i) J.at<double>(i, k) = (r1[static_cast<std::size_t>(i)] - r0[static_cast<std::size_t>(i)]) / h;
    }
    const cv::Mat rv(m, 1, CV_64F, r0.data());
    JtJ = J.t() * J;
    const cv::Mat g = -(J.t() * rv);
    bool improved = false;
    double gain = 0;
    for (int tries = 0; tries < 12; ++tries) {
      cv::Mat A = JtJ.clone();
      for (int k = 0; k < np; ++k) A.at<double>(k, k) *= 1 + lambda;
      cv::Mat d;
      if (!cv::solve(A, g, d, cv::DECOMP_CHOLESKY)) {
        lambda *= 10;
        continue;
      }
      double pn[7];
      for (int k = 0; k < np; ++k) pn[k] = p[k] + d.at<double>(k);
      residuals(pr, pn, np, fixed_f, r1);
      const double c1 = cost(r1);
      if (c1 < c0) {
        std::copy(pn, pn + np, p);
        r0.swap(r1);
        gain = c0 - c1;
        c0 = c1;
        lambda = std::max(lambda / 10, 1e-12);
        improved = true;
        break;
      }
      lambda *= 10;
    }
    if (!improved || gain < 1e-7 * (c0 + 1e-12)) break;  // converged: the last step changed the cost by less than 1e-7
  }
  final_cost = c0;
  return JtJ;
}

// Pose from the floor -> image homography for focal f (normalised units).
bool pose_from_homography(const cv::Matx33d& H, double f, cv::Matx33d& R, cv::Vec3d& t) {
  const cv::Matx33d Kinv(1 / f, 0, 0, 0, 1 / f, 0, 0, 0, 1);
  const cv::Matx33d B = Kinv * H;
  cv::Vec3d b1(B(0, 0), B(1, 0), B(2, 0)), b2(B(0, 1), B(1, 1), B(2, 1)), b3(B(0, 2), B(1, 2), B(2, 2));
  double lambda = 2 / (cv::norm(b1) + cv::norm(b2));
  if (b3[2] * lambda < 0) lambda = -lambda;  // the floor in front of the camera
  const cv::Vec3d r1 = b1 * lambda, r2 = b2 * lambda, r3 = r1.cross(r2);
  const cv::Matx33d Q(r1[0], r2[0], r3[0], r1[1], r2[1], r3[1], r1[2], r2[2], r3[2]);
  cv::SVD svd(cv::Mat(Q), cv::SVD::FULL_UV);
  cv::Mat Rm = svd.u * svd.vt;
  if (cv::determinant(Rm) < 0) return false;
  R = cv::Matx33d(Rm);
  t = b3 * lambda;
  return t[2] > 0;
}

}  // namespace

SelfCalibration self_calibrate(const std::vector<cv::Point2d>& floor_mm, const std::vector<cv::Point2d>& image_px, const cv::Vec2d& pp,
                               const SelfCalibrationOptions& o, std::optional<double> known_f, std::optional<cv::Matx33d> image_from_floor) {
  SelfCalibration sc;
  const std::size_t n = std::min(floor_mm.size(), image_px.size());
  if (n < 8) {
    sc.reason = "fewer than two glyphs' corners";
    return sc;
  }
  const double s = 1000;  // pixel normalisation
  // 1. The minimal solver per square.
  std::vector<double> fs;
  rect::SolveOptions so;
  so.principal_point = pp;
  for (std::size_t g = 0; g + 3 < n; g += 4) {
    rect::Quad q;
    for (int c = 0; c < 4; ++c) q[static_cast<std::size_t>(c)] = cv::Vec2d(image_px[g + static_cast<std::size_t>(c)].x, image_px[g + static_cast<std::size_t>(c)].y);
    const rect::Solution r = rect::solve_clc(q, so);
    if (r.ok()) fs.push_back(r.f_px);
  }
  sc.glyph_n = static_cast<int>(fs.size());
  if (!fs.empty()) {
    std::nth_element(fs.begin(), fs.begin() + static_cast<std::ptrdiff_t>(fs.size() / 2), fs.end());
    sc.glyph_f_px = fs[fs.size() / 2];
  }
  // 2. The joint estimate.
  std::vector<cv::Point2d> u;
  for (std::size_t k = 0; k < n; ++k) u.emplace_back((image_px[k].x - pp[0]) / s, (image_px[k].y - pp[1]) / s);
  const std::vector<cv::Point2d> fl(floor_mm.begin(), floor_mm.begin() + static_cast<std::ptrdiff_t>(n));
  cv::Matx33d H;
  if (image_from_floor) {
    // u = (image - pp) / s of the same fit.
    H = cv::Matx33d(1 / s, 0, -pp[0] / s, 0, 1 / s, -pp[1] / s, 0, 0, 1) * *image_from_floor;
  } else {
    const cv::Mat Hm = cv::findHomography(fl, u, 0);
    if (Hm.empty()) {
      sc.reason = "degenerate glyph geometry";
      return sc;
    }
    H = cv::Matx33d(Hm);
  }
  double f0;
  if (known_f) {
    f0 = *known_f / s;
  } else {
    // Zhang's constraints with K = diag(f, f, 1): h1' w h2 = 0, h1' w h1 = h2' w h2, w = diag(1/f^2, 1/f^2, 1).
    const double a1 = H(0, 0) * H(0, 1) + H(1, 0) * H(1, 1), b1 = H(2, 0) * H(2, 1);
    const double a2 = H(0, 0) * H(0, 0) + H(1, 0) * H(1, 0) - H(0, 1) * H(0, 1) - H(1, 1) * H(1, 1), b2 = H(2, 0) * H(2, 0) - H(2, 1) * H(2, 1);
    const double w = -(a1 * b1 + a2 * b2) / (a1 * a1 + a2 * a2);
    if (w > 0 && std::isfinite(w)) f0 = 1 / std::sqrt(w);
    else if (sc.glyph_f_px > 0) f0 = sc.glyph_f_px / s;
    else {
      sc.reason = "the focal length is unobservable here (the floor is seen face on, or from a view without perspective)";
      return sc;
    }
  }
  cv::Matx33d R;
  cv::Vec3d t;
  if (!pose_from_homography(H, f0, R, t)) {
    sc.reason = "no camera pose fits the glyphs";
    return sc;
  }
  // Back to pixels: t unchanged (floor mm), the rotation unchanged.
  const Problem pr{fl, image_px, pp};
  cv::Vec3d rvec;
  cv::Rodrigues(R, rvec);
  double p[7] = {rvec[0], rvec[1], rvec[2], t[0], t[1], t[2], std::log(f0 * s)};
  double final_cost = 0;
  const int np = known_f ? 6 : 7;
  const cv::Mat JtJ = refine(pr, p, np, known_f.value_or(0), final_cost);
  cv::Rodrigues(cv::Vec3d(p[0], p[1], p[2]), sc.R);
  sc.t = cv::Vec3d(p[3], p[4], p[5]);
  sc.rms_px = std::sqrt(final_cost / static_cast<double>(2 * n));
  if (known_f) {
    sc.f_px = *known_f;
    sc.status = sc.t[2] > 0 ? "known" : "unobservable";
    return sc;
  }
  sc.f_px = std::exp(p[6]);
  // sigma of log f from the covariance sigma^2 (J^T J)^-1, sigma the fit's
  // residual (at least min_corner_sigma_px): sigma_f = f sigma_log_f.
  const double dof = std::max(1.0, static_cast<double>(2 * n - np));
  const double sigma = std::max(o.min_corner_sigma_px, std::sqrt(final_cost / dof));
  cv::Mat cov;
  if (JtJ.empty() || cv::invert(JtJ, cov, cv::DECOMP_SVD) == 0) {
    sc.status = "unobservable";
    sc.reason = "the focal length is unobservable here";
    return sc;
  }
  const double var_log_f = cov.at<double>(6, 6) * sigma * sigma;
  sc.sigma_f_px = sc.f_px * std::sqrt(std::max(0.0, var_log_f));
  if (!(sc.sigma_f_px <= o.max_focal_sigma * sc.f_px) || !(sc.t[2] > 0)) {
    sc.status = "uncertain";
    sc.reason = "the focal length is too uncertain in this view (predicted sigma " + fmt(100 * sc.sigma_f_px / sc.f_px, 1) + " % of f, at most " +
                fmt(100 * o.max_focal_sigma, 1) + " %; a camera looking straight down sees the floor face on)";
    return sc;
  }
  sc.status = "ok";
  return sc;
}

bool FocalTracker::add(double f_px, double sigma_px) {
  if (!(f_px > 0) || !(sigma_px > 0)) return false;
  if (n_ > 0 && std::abs(f_px - f_) > 4 * std::sqrt(sigma_px * sigma_px + var_)) {
    ++rejected_;
    // Many rejections in a row: the estimate was wrong (or the lens changed): start again.
    if (rejected_ > 2 * n_ + 5) {
      n_ = 0;
      rejected_ = 0;
    } else {
      return false;
    }
  }
  if (n_ == 0) {
    f_ = f_px;
    var_ = sigma_px * sigma_px;
  } else {
    const double v = sigma_px * sigma_px;
    const double nv = 1 / (1 / var_ + 1 / v);
    f_ = nv * (f_ / var_ + f_px / v);
    var_ = nv;
  }
  ++n_;
  return true;
}

double FocalTracker::sigma_px() const { return std::max(std::sqrt(var_), floor_ * f_); }

}  // namespace guidepath::decode
