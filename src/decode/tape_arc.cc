// The tape's image as one bent strip: tape coordinates (modules along,
// across) -> a circular arc of curvature kappa on the floor -> the floor's
// homography into the image. The route network is lines and arcs (SPEC §2)
// and the floor is a plane, so over a stretch of one line or one arc this
// map is exact with 9 parameters, where a homography of the tape's own
// coordinates holds only for a line. The chain fill predicts far cells with
// it across an occluder on a curve, where the homography of the glyphs
// before the gap runs off the bend (chain_fill.cc).
#include <array>
#include <cmath>
#include <vector>

#include "common/homography.h"
#include "decode/stages.h"

namespace guidepath::decode {

namespace {

// The floor point (module units, origin at the arc's centre point (x0, y0)
// of the tape, x along the tangent there) of tape point (x, y), x and y
// relative to (x0, y0).
cv::Point2d bend(double kappa, double x, double y) {
  if (std::abs(kappa * x) < 1e-9) return {x, y};
  const double th = kappa * x, s = std::sin(th), c = std::cos(th);
  // Centre of the arc at (0, 1 / kappa): a point y to the left of the
  // centre line lies on the circle of radius 1 / kappa - y.
  return {s / kappa - y * s, 2 * std::sin(th / 2) * std::sin(th / 2) / kappa + y * c};
}

cv::Point2d image_of(const std::array<double, 9>& p, double x, double y) {
  const cv::Point2d f = bend(p[8], x, y);
  const double w = p[6] * f.x + p[7] * f.y + 1;
  return {(p[0] * f.x + p[1] * f.y + p[2]) / w, (p[3] * f.x + p[4] * f.y + p[5]) / w};
}

}  // namespace

cv::Point2d TapeArcMap::image_of(double x_modules, double y_modules) const {
  return guidepath::decode::image_of(params, x_modules - x0, y_modules - y0);
}

bool fit_tape_arc(const cv::Point2f* tape, const cv::Point2f* image, std::size_t n, TapeArcMap& out, int iterations) {
  if (n < 6) return false;
  // The arc's centre point at the points' mean: kappa then bends both ends
  // alike, and the homography's start (kappa = 0) is centred.
  double mx = 0, my = 0;
  for (std::size_t i = 0; i < n; ++i) {
    mx += tape[i].x;
    my += tape[i].y;
  }
  out.x0 = mx / static_cast<double>(n);
  out.y0 = my / static_cast<double>(n);
  thread_local std::vector<cv::Point2f> centred;
  centred.resize(n);
  for (std::size_t i = 0; i < n; ++i) centred[i] = {static_cast<float>(tape[i].x - out.x0), static_cast<float>(tape[i].y - out.y0)};
  cv::Matx33d H;
  if (!fit_homography(centred.data(), image, n, H, 2)) return false;
  std::array<double, 9> p = {H(0, 0), H(0, 1), H(0, 2), H(1, 0), H(1, 1), H(1, 2), H(2, 0), H(2, 1), 0.0};
  auto cost_of = [&](const std::array<double, 9>& q, std::vector<double>* r) {
    double c = 0;
    if (r) r->resize(2 * n);
    for (std::size_t i = 0; i < n; ++i) {
      const cv::Point2d m = guidepath::decode::image_of(q, centred[i].x, centred[i].y);
      const double dx = m.x - image[i].x, dy = m.y - image[i].y;
      if (!std::isfinite(dx) || !std::isfinite(dy)) return 1e300;
      if (r) {
        (*r)[2 * i] = dx;
        (*r)[2 * i + 1] = dy;
      }
      c += dx * dx + dy * dy;
    }
    return c;
  };
  // Levenberg-Marquardt, forward differences (9 parameters, a few dozen
  // points: the Jacobian costs less than the bookkeeping of an analytic one).
  std::vector<double> r, r2;
  double cost = cost_of(p, &r);
  double lambda = 1e-3;
  cv::Matx<double, 9, 9> A;
  cv::Matx<double, 9, 1> g;
  std::vector<std::array<double, 9>> J(2 * n);
  for (int it = 0; it < iterations; ++it) {
    for (int j = 0; j < 9; ++j) {
      std::array<double, 9> q = p;
      const double h = j == 8 ? 1e-7 : 1e-7 * std::max(1.0, std::abs(p[static_cast<std::size_t>(j)]));
      q[static_cast<std::size_t>(j)] += h;
      cost_of(q, &r2);
      for (std::size_t i = 0; i < 2 * n; ++i) J[i][static_cast<std::size_t>(j)] = (r2[i] - r[i]) / h;
    }
    A = cv::Matx<double, 9, 9>::zeros();
    g = cv::Matx<double, 9, 1>::zeros();
    for (std::size_t i = 0; i < 2 * n; ++i)
      for (int a = 0; a < 9; ++a) {
        g(a) += J[i][static_cast<std::size_t>(a)] * r[i];
        for (int b = 0; b < 9; ++b) A(a, b) += J[i][static_cast<std::size_t>(a)] * J[i][static_cast<std::size_t>(b)];
      }
    bool stepped = false;
    for (int tries = 0; tries < 6 && !stepped; ++tries) {
      cv::Matx<double, 9, 9> D = A;
      for (int a = 0; a < 9; ++a) D(a, a) += lambda * std::max(A(a, a), 1e-12);
      cv::Matx<double, 9, 1> step;
      if (!cv::solve(D, -g, step, cv::DECOMP_CHOLESKY)) {
        lambda *= 10;
        continue;
      }
      std::array<double, 9> q = p;
      for (int a = 0; a < 9; ++a) q[static_cast<std::size_t>(a)] += step(a);
      const double c = cost_of(q, nullptr);
      if (c < cost) {
        p = q;
        cost = cost_of(p, &r);
        lambda = std::max(1e-9, lambda / 10);
        stepped = true;
      } else {
        lambda *= 10;
      }
    }
    if (!stepped) break;
  }
  out.params = p;
  out.rms_px = std::sqrt(cost / static_cast<double>(n));
  return std::isfinite(out.rms_px);
}

}  // namespace guidepath::decode
