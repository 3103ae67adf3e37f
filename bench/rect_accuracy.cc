// The rectangle solvers on CLC.md §8's random views: noise-free round trips,
// 0.5 px corner noise over all views and the well-conditioned subset, the
// conditioning by side angle, the uncertainty gate, and solve times.
// Prints Markdown tables (bench/run.sh puts them into RESULTS.md).
// Usage: rect_accuracy [views=10000] [sigma_px=0.5] [seed=12345]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "common/rect_scene.h"
#include "common/rectangle.h"

namespace gr = guidepath::rect;

namespace {

struct Errors {
  std::vector<double> f, r, rot, pos;
  int fail = 0;
};

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size())))];
}

void add(Errors& e, const gr::Solution& s, const gr::Scene& sc, bool with_f) {
  if (!s.ok()) {
    ++e.fail;
    return;
  }
  if (with_f) e.f.push_back(std::abs(s.f_px - sc.f_px) / sc.f_px);
  e.r.push_back(std::abs(s.aspect - sc.w / sc.h) / (sc.w / sc.h));
  e.rot.push_back(gr::rotation_error_deg(s.R, sc.R));
  e.pos.push_back(cv::norm(s.camera_rect - sc.C) / cv::norm(sc.C));
}

std::string pct(double x) {
  char b[32];
  std::snprintf(b, sizeof b, x < 0.001 ? "%.2g %%" : "%.2f %%", 100 * x);
  return b;
}

}  // namespace

int main(int argc, char** argv) {
  const int views = argc > 1 ? std::atoi(argv[1]) : 10000;
  const double sigma = argc > 2 ? std::atof(argv[2]) : 0.5;
  const unsigned seed = argc > 3 ? static_cast<unsigned>(std::atoi(argv[3])) : 12345u;
  std::mt19937_64 rng(seed), noise_rng(seed + 1);
  std::normal_distribution<double> N(0, sigma);

  std::vector<gr::Scene> scenes;
  for (int i = 0; i < views; ++i) scenes.push_back(gr::random_view(rng));

  // Noise-free: worst relative errors.
  double nf[2][4] = {};
  for (const auto& sc : scenes) {
    gr::SolveOptions o;
    o.principal_point = sc.principal_point;
    const gr::Solution s[2] = {gr::solve_clc(sc.quad(), o), gr::solve_vp(sc.quad(), o)};
    for (int m = 0; m < 2; ++m) {
      if (!s[m].ok()) continue;
      nf[m][0] = std::max(nf[m][0], std::abs(s[m].f_px - sc.f_px) / sc.f_px);
      nf[m][1] = std::max(nf[m][1], std::abs(s[m].aspect - sc.w / sc.h) / (sc.w / sc.h));
      nf[m][2] = std::max(nf[m][2], gr::rotation_error_deg(s[m].R, sc.R));
      nf[m][3] = std::max(nf[m][3], cv::norm(s[m].camera_rect - sc.C) / cv::norm(sc.C));
    }
  }
  std::printf("Noise-free round trips, %d random off-centered views (seed %u), worst case:\n\n", views, seed);
  std::printf("| method | f rel. | aspect rel. | rotation (deg) | camera position rel. |\n|---|---|---|---|---|\n");
  const char* names[2] = {"CLC (proxy + core)", "vanishing points"};
  for (int m = 0; m < 2; ++m) std::printf("| %s | %.2g | %.2g | %.2g | %.2g |\n", names[m], nf[m][0], nf[m][1], nf[m][2], nf[m][3]);

  // Noisy: every method on the same noisy corners.
  Errors clc, vp, known, naive, well, well_known;
  double max_diff = 0;
  int same_fail = 0;
  struct Bin {
    double lo, hi;
    Errors e;
  };
  std::vector<Bin> bins = {{0, 2, {}}, {2, 5, {}}, {5, 10, {}}, {10, 20, {}}, {20, 91, {}}};
  std::vector<std::pair<double, double>> gate;  // (predicted sigma_f / f, actual error)
  double t_clc = 0, t_vp = 0, t_known = 0, t_sigma = 0;
  using clk = std::chrono::steady_clock;
  for (const auto& sc : scenes) {
    gr::SolveOptions o;
    o.principal_point = sc.principal_point;
    gr::Quad q = sc.quad();
    for (auto& p : q) p += cv::Vec2d(N(noise_rng), N(noise_rng));
    auto t0 = clk::now();
    const gr::Solution c = gr::solve_clc(q, o);
    auto t1 = clk::now();
    const gr::Solution v = gr::solve_vp(q, o);
    auto t2 = clk::now();
    const gr::Solution k = gr::solve_known_focal(q, sc.f_px, o);
    auto t3 = clk::now();
    t_clc += std::chrono::duration<double>(t1 - t0).count();
    t_vp += std::chrono::duration<double>(t2 - t1).count();
    t_known += std::chrono::duration<double>(t3 - t2).count();
    add(clc, c, sc, true);
    add(vp, v, sc, true);
    add(known, k, sc, false);
    same_fail += c.ok() == v.ok();
    if (c.ok() && v.ok()) max_diff = std::max({max_diff, std::abs(c.f_px - v.f_px) / v.f_px, std::abs(c.aspect - v.aspect) / v.aspect});
    // Naive CLC: the core on the quad as if its diagonals met at the principal point (§3).
    const cv::Vec3d h0(q[0][0], q[0][1], 1), h1(q[1][0], q[1][1], 1), h2(q[2][0], q[2][1], 1), h3(q[3][0], q[3][1], 1);
    const cv::Vec3d mh = h0.cross(h2).cross(h1.cross(h3));
    const cv::Vec2d m(mh[0] / mh[2], mh[1] / mh[2]);
    gr::Quad u;
    for (int i = 0; i < 4; ++i) u[static_cast<std::size_t>(i)] = q[static_cast<std::size_t>(i)] - m;
    const gr::CenteredClc nc = gr::solve_centered(u);
    if (nc.status == gr::Status::ok) {
      naive.f.push_back(std::abs(nc.f - sc.f_px) / sc.f_px);
      naive.r.push_back(std::abs(nc.aspect - sc.w / sc.h) / (sc.w / sc.h));
    } else {
      ++naive.fail;
    }
    const double side = sc.side_angle_deg();
    for (auto& b : bins)
      if (side >= b.lo && side < b.hi) add(b.e, c, sc, true);
    if (side >= 10 && sc.angular_size_deg() >= 20 && sc.tilt_deg() >= 20) {
      add(well, c, sc, true);
      add(well_known, k, sc, false);
    }
    if (c.ok()) {
      auto t4 = clk::now();
      const double sf = gr::predicted_sigma_f(q, o, sigma);
      t_sigma += std::chrono::duration<double>(clk::now() - t4).count();
      gate.emplace_back(sf / c.f_px, std::abs(c.f_px - sc.f_px) / sc.f_px);
    }
  }
  std::printf("\nCorner noise sigma = %.2f px, the same noisy corners for every method (CLC and VP agree to %.1g relative, the same failures in %d of %d views):\n\n",
              sigma, max_diff, same_fail, views);
  std::printf("| method | fail | f rel. median / p90 / p99 | aspect rel. median / p90 | rotation median / p90 (deg) | position rel. median / p90 |\n|---|---|---|---|---|---|\n");
  auto row = [&](const char* name, const Errors& e) {
    if (e.f.empty())
      std::printf("| %s | %d | - | %s / %s | %.2f / %.2f | %s / %s |\n", name, e.fail, pct(quantile(e.r, .5)).c_str(), pct(quantile(e.r, .9)).c_str(),
                  quantile(e.rot, .5), quantile(e.rot, .9), pct(quantile(e.pos, .5)).c_str(), pct(quantile(e.pos, .9)).c_str());
    else if (e.rot.empty())
      std::printf("| %s | %d | %s / %s / %s | %s / %s | - | - |\n", name, e.fail, pct(quantile(e.f, .5)).c_str(), pct(quantile(e.f, .9)).c_str(),
                  pct(quantile(e.f, .99)).c_str(), pct(quantile(e.r, .5)).c_str(), pct(quantile(e.r, .9)).c_str());
    else
      std::printf("| %s | %d | %s / %s / %s | %s / %s | %.2f / %.2f | %s / %s |\n", name, e.fail, pct(quantile(e.f, .5)).c_str(), pct(quantile(e.f, .9)).c_str(),
                  pct(quantile(e.f, .99)).c_str(), pct(quantile(e.r, .5)).c_str(), pct(quantile(e.r, .9)).c_str(), quantile(e.rot, .5), quantile(e.rot, .9),
                  pct(quantile(e.pos, .5)).c_str(), pct(quantile(e.pos, .9)).c_str());
  };
  row("CLC (proxy)", clc);
  row("vanishing points", vp);
  row("f known (back-projection + fit)", known);
  row("naive CLC (no proxy)", naive);
  std::printf("\nWell-conditioned views (side angle >= 10 deg, angular size >= 20 deg, tilt >= 20 deg; n = %zu; target: f <= 1.5 %%, aspect <= 0.6 %%, rotation <= 0.4 deg):\n\n",
              well.f.size() + static_cast<std::size_t>(well.fail));
  std::printf("| method | fail | f median / p90 / p99 | aspect median / p90 | rotation median / p90 (deg) | position median / p90 |\n|---|---|---|---|---|---|\n");
  row("CLC", well);
  row("f known", well_known);
  std::printf("\nCLC f error by the smallest angle between a side and the image plane:\n\n| angle (deg) | n | fail | f median | f p90 |\n|---|---|---|---|---|\n");
  for (const auto& b : bins)
    std::printf("| %g-%g | %zu | %d | %s | %s |\n", b.lo, b.hi, b.e.f.size() + static_cast<std::size_t>(b.e.fail), b.e.fail, pct(quantile(b.e.f, .5)).c_str(),
                pct(quantile(b.e.f, .9)).c_str());
  std::printf("\nThe uncertainty gate (predicted sigma_f by central differences, 16 solves):\n\n| predicted sigma_f / f | kept | actual f error median / p90 / p99 |\n|---|---|---|\n");
  for (double g : {0.02, 0.05, 0.10}) {
    std::vector<double> kept;
    for (const auto& [p, a] : gate)
      if (p < g) kept.push_back(a);
    std::printf("| < %g %% | %s | %s / %s / %s |\n", 100 * g, pct(static_cast<double>(kept.size()) / views).c_str(), pct(quantile(kept, .5)).c_str(),
                pct(quantile(kept, .9)).c_str(), pct(quantile(kept, .99)).c_str());
  }
  std::printf("\nMean time per solve on this machine: CLC %.2f us, VP %.2f us, f known (LM refined) %.1f us, predicted sigma_f %.1f us.\n", 1e6 * t_clc / views,
              1e6 * t_vp / views, 1e6 * t_known / views, 1e6 * t_sigma / static_cast<double>(gate.size()));
  return 0;
}
