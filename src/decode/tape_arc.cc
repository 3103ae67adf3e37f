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

// bend() from sh, ch: the sine and cosine of half the angle kappa x
// (sin th = 2 sh ch, cos th = 1 - 2 sh^2: one sine and cosine a point).
cv::Point2d bend_at(double kappa, double sh, double ch, double y) {
  const double s = 2 * sh * ch, c = 1 - 2 * sh * sh;
  // Centre of the arc at (0, 1 / kappa): a point y to the left of the
  // centre line lies on the circle of radius 1 / kappa - y.
  return {s / kappa - y * s, 2 * sh * sh / kappa + y * c};
}

// The floor point (module units, origin at the arc's centre point (x0, y0)
// of the tape, x along the tangent there) of tape point (x, y), x and y
// relative to (x0, y0).
cv::Point2d bend(double kappa, double x, double y) {
  if (std::abs(kappa * x) < 1e-9) return {x, y};
  return bend_at(kappa, std::sin(kappa * x / 2), std::cos(kappa * x / 2), y);
}

// The image of floor point f under the homography entries p[0..7].
cv::Point2d project(const std::array<double, 9>& p, const cv::Point2d& f) {
  const double w = p[6] * f.x + p[7] * f.y + 1;
  return {(p[0] * f.x + p[1] * f.y + p[2]) / w, (p[3] * f.x + p[4] * f.y + p[5]) / w};
}

cv::Point2d image_of(const std::array<double, 9>& p, double x, double y) { return project(p, bend(p[8], x, y)); }

}  // namespace

cv::Point2d TapeArcMap::image_of(double x_modules, double y_modules) const {
  return guidepath::decode::image_of(params, x_modules - x0, y_modules - y0);
}

bool fit_tape_arc(const cv::Point2f* tape, const cv::Point2f* image, std::size_t n, TapeArcMap& out, int iterations, const TapeArcMap* start) {
  if (n < 6) return false;
  thread_local std::vector<cv::Point2f> centred;
  centred.resize(n);
  auto centre_on = [&](double x0, double y0) {
    out.x0 = x0;
    out.y0 = y0;
    for (std::size_t i = 0; i < n; ++i) centred[i] = {static_cast<float>(tape[i].x - x0), static_cast<float>(tape[i].y - y0)};
  };
  // The floor points of the tape points under curvature kappa: the
  // homography's entries do not bend the strip, so eight of the nine
  // Jacobian columns reuse the current kappa's (the sines are most of a
  // fit's time).
  thread_local std::vector<cv::Point2d> floor_now, floor_moved;
  // A glyph's four corners come as two pairs along the tape (kUnitSquare
  // order: x a, b, b, a), each pair at one x: the last two x's sines kept.
  auto bend_all = [&](double kappa, std::vector<cv::Point2d>& f) {
    f.resize(n);
    double x_kept[2] = {NAN, NAN}, sh_kept[2] = {0, 0}, ch_kept[2] = {0, 0};
    for (std::size_t i = 0; i < n; ++i) {
      const double x = centred[i].x, y = centred[i].y;
      if (std::abs(kappa * x) < 1e-9) {
        f[i] = {x, y};
        continue;
      }
      int k = x == x_kept[0] ? 0 : x == x_kept[1] ? 1 : -1;
      if (k < 0) {
        x_kept[1] = x_kept[0], sh_kept[1] = sh_kept[0], ch_kept[1] = ch_kept[0];
        x_kept[0] = x, sh_kept[0] = std::sin(kappa * x / 2), ch_kept[0] = std::cos(kappa * x / 2);
        k = 0;
      }
      f[i] = bend_at(kappa, sh_kept[k], ch_kept[k], y);
    }
  };
  auto cost_of = [&](const std::array<double, 9>& q, const std::vector<cv::Point2d>& f, std::vector<double>* r) {
    double c = 0;
    if (r) r->resize(2 * n);
    for (std::size_t i = 0; i < n; ++i) {
      const cv::Point2d m = project(q, f[i]);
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
  std::array<double, 9> p{};
  // From a neighbouring stretch's fit where it fits these points nearly as
  // well: a shift of the centre point along the tape is a motion of the
  // floor, which the homography takes up, so the model is the same and
  // the minimum is reached in a step or two.
  thread_local std::vector<double> r, r2;
  double cost = 0;
  bool warm = false;
  if (start) {
    centre_on(start->x0, start->y0);
    bend_all(start->params[8], floor_now);
    cost = cost_of(start->params, floor_now, &r);
    warm = std::sqrt(cost / static_cast<double>(n)) <= std::max(1.0, 2 * start->rms_px);
    if (warm) p = start->params;
  }
  if (!warm) {
    // The arc's centre point at the points' mean: kappa then bends both
    // ends alike, and the homography's start (kappa = 0) is centred.
    double mx = 0, my = 0;
    for (std::size_t i = 0; i < n; ++i) {
      mx += tape[i].x;
      my += tape[i].y;
    }
    centre_on(mx / static_cast<double>(n), my / static_cast<double>(n));
    cv::Matx33d H;
    if (!fit_homography(centred.data(), image, n, H, 2)) return false;
    p = {H(0, 0), H(0, 1), H(0, 2), H(1, 0), H(1, 1), H(1, 2), H(2, 0), H(2, 1), 0.0};
    bend_all(p[8], floor_now);
    cost = cost_of(p, floor_now, &r);
  }
  // Levenberg-Marquardt from the homography (kappa = 0) or the start.
  double lambda = 1e-3;
  cv::Matx<double, 9, 9> A;
  cv::Matx<double, 9, 1> g;
  thread_local std::vector<std::array<double, 9>> J;
  J.resize(2 * n);
  for (int it = 0; it < iterations; ++it) {
    // The homography's eight columns in closed form (u = (p0 fx + p1 fy +
    // p2) / w, w = p6 fx + p7 fy + 1, v alike), kappa's by a forward
    // difference.
    for (std::size_t i = 0; i < n; ++i) {
      const cv::Point2d& f = floor_now[i];
      const double w = p[6] * f.x + p[7] * f.y + 1;
      const double u = (p[0] * f.x + p[1] * f.y + p[2]) / w, v = (p[3] * f.x + p[4] * f.y + p[5]) / w;
      const double ax = f.x / w, ay = f.y / w, a1 = 1 / w;
      J[2 * i] = {ax, ay, a1, 0, 0, 0, -u * ax, -u * ay, 0};
      J[2 * i + 1] = {0, 0, 0, ax, ay, a1, -v * ax, -v * ay, 0};
    }
    {
      std::array<double, 9> q = p;
      const double h = 1e-7;
      q[8] += h;
      bend_all(q[8], floor_moved);
      cost_of(q, floor_moved, &r2);
      for (std::size_t i = 0; i < 2 * n; ++i) J[i][8] = (r2[i] - r[i]) / h;
    }
    // J^T J is symmetric: its upper triangle, mirrored; a u row is zero in
    // columns 3-5, a v row in 0-2.
    A = cv::Matx<double, 9, 9>::zeros();
    g = cv::Matx<double, 9, 1>::zeros();
    static constexpr int kNonZero[2][6] = {{0, 1, 2, 6, 7, 8}, {3, 4, 5, 6, 7, 8}};
    for (std::size_t i = 0; i < 2 * n; ++i) {
      const std::array<double, 9>& Ji = J[i];
      const int* cols = kNonZero[i % 2];
      for (int ka = 0; ka < 6; ++ka) {
        const int a = cols[ka];
        const double ja = Ji[static_cast<std::size_t>(a)];
        g(a) += ja * r[i];
        for (int kb = ka; kb < 6; ++kb) A(a, cols[kb]) += ja * Ji[static_cast<std::size_t>(cols[kb])];
      }
    }
    for (int a = 0; a < 9; ++a)
      for (int b = 0; b < a; ++b) A(a, b) = A(b, a);
    bool stepped = false;
    double gain = 0;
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
      bend_all(q[8], floor_moved);
      const double c = cost_of(q, floor_moved, nullptr);
      if (c < cost) {
        p = q;
        std::swap(floor_now, floor_moved);
        gain = cost - c;
        cost = cost_of(p, floor_now, &r);
        lambda = std::max(1e-9, lambda / 10);
        stepped = true;
      } else {
        lambda *= 10;
      }
    }
    // At the minimum: a step that gains under a millionth of the cost
    // changes the RMS by half of that, and moves no prediction by a
    // measurable fraction of a pixel: 2.75 iterations a fit on the forward
    // example view, which took 0.96 ms at 1e-12 and 0.92 ms at this
    // (bench_decode BM_DecodeForward/0); decode_suite 300 and spec_sweep
    // 4000 --seed 4 read the same, to the RMS's last printed digit.
    if (!stepped || gain < 1e-6 * cost) break;
  }
  out.params = p;
  out.rms_px = std::sqrt(cost / static_cast<double>(n));
  return std::isfinite(out.rms_px);
}

}  // namespace guidepath::decode
