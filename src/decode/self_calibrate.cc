// Focal length and pose from the glyphs of one frame (self_calibrate.h).
#include "decode/self_calibrate.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <opencv2/calib3d.hpp>

#include "common/error.h"
#include "common/format.h"
#include "common/rectangle.h"
#include "decode/stages.h"

namespace guidepath::decode {

void SelfCalibrationOptions::check() const {
  if (!(max_focal_sigma > 0 && max_focal_sigma < 1)) throw InputError("self-calibration: max_focal_sigma must be in (0, 1)");
  if (!(min_corner_sigma_px >= 0)) throw InputError("self-calibration: min_corner_sigma_px must be >= 0");
  if (!(max_fit_rms_px > 0)) throw InputError("self-calibration: max_fit_rms_px must be > 0");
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

// The normal equations of the residuals at p: J^T J and -J^T r, J by
// forward differences, 7 x 7 whether or not f is fixed (np = 6: the f row
// and column are the identity's, so f's step is 0). Summed by hand: a
// 240 x 7 product through cv::Mat's gemm cost more than the residuals.
void normal_equations(const Problem& pr, const double* p, int np, double fixed_f, const std::vector<double>& r0, std::vector<double>& r1,
                      std::vector<double>& J, cv::Matx<double, 7, 7>& JtJ, cv::Vec<double, 7>& g) {
  const std::size_t m = r0.size();
  J.resize(m * 7);
  for (int k = 0; k < np; ++k) {
    double pk[7];
    std::copy(p, p + np, pk);
    const double h = 1e-6 * std::max(1.0, std::abs(p[k]));
    pk[k] += h;
    residuals(pr, pk, np, fixed_f, r1);
    for (std::size_t i = 0; i < m; ++i) J[i * 7 + static_cast<std::size_t>(k)] = (r1[i] - r0[i]) / h;
  }
  JtJ = cv::Matx<double, 7, 7>::zeros();
  g = cv::Vec<double, 7>::all(0);
  for (std::size_t i = 0; i < m; ++i) {
    const double* row = &J[i * 7];
    for (int a = 0; a < np; ++a) {
      g[a] -= row[a] * r0[i];
      for (int b = a; b < np; ++b) JtJ(a, b) += row[a] * row[b];
    }
  }
  for (int a = 0; a < np; ++a)
    for (int b = 0; b < a; ++b) JtJ(a, b) = JtJ(b, a);
  for (int a = np; a < 7; ++a) JtJ(a, a) = 1;
}

// (J^T J)^-1 per unit corner variance; false where J^T J is singular.
bool scaled_inverse(const cv::Matx<double, 7, 7>& JtJ, cv::Matx<double, 7, 7>& inv) {
  // Inverted scaled to a unit diagonal (Jacobi): the parameters' units
  // (radians, millimetres, log f) differ by orders, and cv::invert's SVD
  // zeroes singular values below DBL_EPSILON of the largest. Unscaled, a
  // downward view's flat valley in f (reciprocal condition 1e-18..1e-24)
  // was cut off, leaving a variance of 1e-7: straight-down views were
  // self-calibrated at f = 45,000 to 5,800,000 px "within 2 %". Scaled,
  // the same views give 100..8,000 (unobservable) and oblique ones what
  // they gave before (their reciprocal condition is 1e-4 scaled).
  cv::Matx<double, 7, 7> S, Si;
  for (int a = 0; a < 7; ++a) {
    if (!(JtJ(a, a) > 0)) return false;
    for (int b = 0; b < 7; ++b) S(a, b) = JtJ(a, b) / std::sqrt(JtJ(a, a) * JtJ(b, b));
  }
  if (!(cv::invert(S, Si, cv::DECOMP_SVD) > 1e-13)) return false;
  for (int a = 0; a < 7; ++a)
    for (int b = 0; b < 7; ++b) inv(a, b) = Si(a, b) / std::sqrt(JtJ(a, a) * JtJ(b, b));
  return true;
}

// The variance of log f (p[6]) per unit corner variance: (J^T J)^-1 at
// (6, 6); infinite where J^T J is singular (f unobservable).
double log_f_variance(const cv::Matx<double, 7, 7>& JtJ) {
  cv::Matx<double, 7, 7> inv;
  if (!scaled_inverse(JtJ, inv) || !std::isfinite(inv(6, 6)) || !(inv(6, 6) > 0)) return std::numeric_limits<double>::infinity();
  return inv(6, 6);
}

// The covariance of the pose (rvec, t) at the optimum, f's uncertainty included
// where it was fitted (np = 7). The fit weighs every corner alike, but
// they do not err alike (a far glyph's corners by several times a near
// one's, and those far glyphs are the rotation's lever arm), so with each
// corner's standard deviation (corner_sigma_px) the covariance is the
// sandwich (J^T J)^-1 J^T S J (J^T J)^-1, S their variances, scaled up
// where the residuals exceed them; without, sigma^2 (J^T J)^-1 at the flat
// sigma. Ainv: (J^T J)^-1 by scaled_inverse.
struct FitAtOptimum {  // refine()'s last linearisation
  cv::Matx<double, 7, 7> JtJ;
  std::vector<double> J, r;  // J row-major, 7 columns; the residuals
};

bool pose_covariance(const FitAtOptimum& fit, const cv::Matx<double, 7, 7>& Ainv, int np, const std::vector<double>& corner_sigma_px, double flat_sigma,
                     const std::vector<std::array<cv::Point2d, 3>>& corner_bias_px, cv::Matx66d& cov) {
  const std::vector<double>& J = fit.J;
  const std::vector<double>& r0 = fit.r;
  cv::Matx<double, 7, 7> C;
  const std::size_t m = r0.size();
  if (corner_sigma_px.size() * 2 == m) {
    cv::Matx<double, 7, 7> B = cv::Matx<double, 7, 7>::zeros();
    double chi2 = 0;
    for (std::size_t i = 0; i < m; ++i) {
      const double v = corner_sigma_px[i / 2] * corner_sigma_px[i / 2];
      chi2 += r0[i] * r0[i] / v;
      const double* row = &J[i * 7];
      for (int a = 0; a < np; ++a) {
        const double va = v * row[a];
        for (int b = a; b < np; ++b) B(a, b) += va * row[b];  // mirrored below
      }
    }
    for (int a = 0; a < np; ++a)
      for (int b = 0; b < a; ++b) B(a, b) = B(b, a);
    C = Ainv * B * Ainv * std::max(1.0, chi2 / std::max(1.0, static_cast<double>(m) - np));
  } else {
    C = Ainv * (flat_sigma * flat_sigma);
  }
  // The corners' systematic error (decoder.cc's bias_modes: every glyph's
  // outline grown along its columns, across them, or both, by the guard's
  // figure), each mode's shift of the fit (J^T J)^-1 J^T d taken as one
  // more standard deviation: the noise alone left the self-calibrated
  // pose's error at 1.0-1.4 of its sigma at the median on the SPEC sweep
  // (1.8-2.2 at the flat sigma), f turning the outlines' growth into
  // height and tilt.
  if (corner_bias_px.size() * 2 == m)
    for (int mode = 0; mode < 3; ++mode) {
      cv::Vec<double, 7> jd = cv::Vec<double, 7>::all(0);
      for (std::size_t i = 0; i < m; ++i) {
        const cv::Point2d& d = corner_bias_px[i / 2][static_cast<std::size_t>(mode)];
        const double di = i % 2 == 0 ? d.x : d.y;
        const double* row = &J[i * 7];
        for (int a = 0; a < np; ++a) jd[a] += row[a] * di;
      }
      const cv::Vec<double, 7> dp = Ainv * jd * kCornerBiasAsSigma;
      C += dp * dp.t();
    }
  for (int a = 0; a < 6; ++a)
    for (int b = 0; b < 6; ++b) cov(a, b) = C(a, b);
  for (int a = 0; a < 6; ++a)
    if (!std::isfinite(cov(a, a)) || !(cov(a, a) >= 0)) return false;
  return true;
}

// Levenberg-Marquardt with a forward-difference Jacobian; returns J^T J at
// the optimum (and with `at`, J and the residuals there).
cv::Matx<double, 7, 7> refine(const Problem& pr, double* p, int np, double fixed_f, double& final_cost, FitAtOptimum* at = nullptr) {
  std::vector<double> r0, r1, J;
  residuals(pr, p, np, fixed_f, r0);
  double c0 = cost(r0), lambda = 1e-3;
  cv::Matx<double, 7, 7> JtJ;
  cv::Vec<double, 7> g;
  for (int it = 0; it < 20; ++it) {
    normal_equations(pr, p, np, fixed_f, r0, r1, J, JtJ, g);
    bool improved = false;
    double gain = 0;
    for (int tries = 0; tries < 12; ++tries) {
      cv::Matx<double, 7, 7> A = JtJ;
      for (int k = 0; k < np; ++k) A(k, k) *= 1 + lambda;
      cv::Vec<double, 7> d;
      if (!cv::solve(A, g, d, cv::DECOMP_CHOLESKY)) {
        lambda *= 10;
        continue;
      }
      double pn[7];
      for (int k = 0; k < np; ++k) pn[k] = p[k] + d[k];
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
  // J^T J at the optimum (the loop's last is one step before it).
  normal_equations(pr, p, np, fixed_f, r0, r1, J, JtJ, g);
  final_cost = c0;
  if (at) {
    at->JtJ = JtJ;
    at->J.swap(J);
    at->r.swap(r0);
  }
  return JtJ;
}

}  // namespace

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

SelfCalibration self_calibrate(const std::vector<cv::Point2d>& floor_mm, const std::vector<cv::Point2d>& image_px, const cv::Vec2d& pp,
                               const SelfCalibrationOptions& o, std::optional<double> known_f, std::optional<cv::Matx33d> image_from_floor,
                               const std::vector<double>& corner_sigma_px, const std::vector<std::array<cv::Point2d, 3>>& corner_bias_px) {
  SelfCalibration sc;
  const std::size_t n = std::min(floor_mm.size(), image_px.size());
  if (n < 8) {
    sc.reason = "fewer than two glyphs' corners";
    return sc;
  }
  const double s = 1000;  // pixel normalisation
  auto misfit = [&](double rms_px) {
    sc.status = "uncertain";
    sc.reason = "the glyphs do not fit one pinhole view of a flat floor (reprojection RMS " + fmt(rms_px, 2) + " px, at most " +
                fmt(o.max_fit_rms_px, 2) + "): lens distortion or a floor that is not flat; give --camera with the lens' calibration";
    return sc;
  };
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
  if (!known_f) {
    // The homography is a looser model than the pinhole (8 parameters to
    // 7): where it already leaves more than max_fit_rms_px, so will the
    // pinhole fit below, and the 20 iterations it would take are saved.
    double e2 = 0;
    for (std::size_t k = 0; k < n; ++k) {
      const cv::Vec3d q = H * cv::Vec3d(fl[k].x, fl[k].y, 1);
      if (!(std::abs(q[2]) > 1e-12)) {
        e2 = std::numeric_limits<double>::infinity();
        break;
      }
      e2 += std::pow(s * (q[0] / q[2] - u[k].x), 2) + std::pow(s * (q[1] / q[2] - u[k].y), 2);
    }
    const double h_rms = std::sqrt(e2 / static_cast<double>(2 * n));
    if (!(h_rms <= o.max_fit_rms_px)) return misfit(h_rms);
  }
  // 1. The minimal solver per square (after the fit gate: a view that
  // fails it needs no start for f).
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
  const int np = known_f ? 6 : 7;
  auto uncertain = [&](double sigma_f_fraction) {
    sc.status = "uncertain";
    sc.reason = "the focal length is too uncertain in this view (predicted sigma " + fmt(100 * sigma_f_fraction, 1) + " % of f, at most " +
                fmt(100 * o.max_focal_sigma, 1) + " %; a camera looking straight down sees the floor face on)";
    return sc;
  };
  if (!known_f) {
    // Where even the least corner noise leaves f several times too
    // uncertain at the start, the fit will not bring it within the gate:
    // a downward camera's every frame would otherwise pay for 20 LM
    // iterations along a flat valley in f.
    std::vector<double> r0, r1, J;
    residuals(pr, p, np, 0, r0);
    cv::Matx<double, 7, 7> JtJ0;
    cv::Vec<double, 7> g0;
    normal_equations(pr, p, np, 0, r0, r1, J, JtJ0, g0);
    const double sigma_f0 = o.min_corner_sigma_px * std::sqrt(log_f_variance(JtJ0));
    if (!(sigma_f0 <= 4 * o.max_focal_sigma)) {
      sc.f_px = f0 * s;
      sc.sigma_f_px = std::isfinite(sigma_f0) ? sc.f_px * sigma_f0 : -1;
      return uncertain(std::isfinite(sigma_f0) ? sigma_f0 : 1);
    }
  }
  double final_cost = 0;
  FitAtOptimum at;
  const cv::Matx<double, 7, 7> JtJ = refine(pr, p, np, known_f.value_or(0), final_cost, &at);
  cv::Rodrigues(cv::Vec3d(p[0], p[1], p[2]), sc.R);
  sc.t = cv::Vec3d(p[3], p[4], p[5]);
  sc.rms_px = std::sqrt(final_cost / static_cast<double>(2 * n));
  if (known_f) {
    sc.f_px = *known_f;
    sc.status = sc.t[2] > 0 ? "known" : "unobservable";
    // The pose's covariance at f as given.
    const double sigma = std::max(o.min_corner_sigma_px, std::sqrt(final_cost / std::max(1.0, static_cast<double>(2 * n - np))));
    if (cv::Matx<double, 7, 7> inv; sc.status == "known" && scaled_inverse(JtJ, inv))
      sc.has_pose_covariance = pose_covariance(at, inv, np, corner_sigma_px, sigma, corner_bias_px, sc.pose_covariance);
    return sc;
  }
  sc.f_px = std::exp(p[6]);
  // A fit that leaves pixels of error is no pinhole view of a flat floor
  // (an uncorrected lens, a ramp): its sigma_f, from the noise model, would
  // be believed. A downward head with -0.12 of barrel distortion fits at
  // 2.7-3.0 px RMS with f anywhere from 180 to 1700 px and sigma_f under
  // 0.5 px; the forward example camera's clean and moderate views fit
  // within 1.2 px (bench/selfcal_suite).
  if (!(sc.rms_px <= o.max_fit_rms_px)) return misfit(sc.rms_px);
  // sigma of log f from the covariance sigma^2 (J^T J)^-1, sigma the fit's
  // residual (at least min_corner_sigma_px): sigma_f = f sigma_log_f.
  const double dof = std::max(1.0, static_cast<double>(2 * n - np));
  const double sigma = std::max(o.min_corner_sigma_px, std::sqrt(final_cost / dof));
  // One inverse for both f's variance and the pose's covariance.
  cv::Matx<double, 7, 7> inv;
  const bool inverted = scaled_inverse(JtJ, inv);
  const double var_log_f = inverted && std::isfinite(inv(6, 6)) && inv(6, 6) > 0 ? inv(6, 6) : std::numeric_limits<double>::infinity();
  if (!std::isfinite(var_log_f)) {
    sc.status = "unobservable";
    sc.reason = "the focal length is unobservable here";
    return sc;
  }
  sc.sigma_f_px = sc.f_px * sigma * std::sqrt(std::max(0.0, var_log_f));
  if (!(sc.sigma_f_px <= o.max_focal_sigma * sc.f_px) || !(sc.t[2] > 0)) return uncertain(sc.sigma_f_px / sc.f_px);
  sc.has_pose_covariance = pose_covariance(at, inv, np, corner_sigma_px, sigma, corner_bias_px, sc.pose_covariance);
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
