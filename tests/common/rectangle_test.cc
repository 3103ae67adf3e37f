// The rectangle solvers against CLC.md §8's test plan.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "common/rect_scene.h"
#include "common/rectangle.h"

namespace gr = guidepath::rect;

namespace {

constexpr double kDeg = std::numbers::pi / 180;

gr::SolveOptions options_for(const gr::Scene& s) {
  gr::SolveOptions o;
  o.principal_point = s.principal_point;
  return o;
}

double rel(double a, double b) { return std::abs(a - b) / std::abs(b); }

}  // namespace

TEST(LineCamera, RelationsAndLocus) {  // E0
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> U(0, 1);
  for (int t = 0; t < 1000; ++t) {
    const double f = 500 + 2000 * U(rng), theta = (10 + 160 * U(rng)) * kDeg;
    const double D = std::abs(std::cos(theta)) + 0.1 + 5 * U(rng);
    const gr::LineCamera lc = gr::project_line_camera(f, D, theta);
    EXPECT_NEAR(lc.cot_theta(f), 1 / std::tan(theta), 1e-12 * (1 + std::abs(1 / std::tan(theta))));   // (L1)
    EXPECT_NEAR(lc.distance(f), D, 1e-12 * D);                                                        // (L2)
    EXPECT_NEAR(std::cos(theta), D * lc.rho(), 1e-13);                                               // (L3)
    EXPECT_NEAR(D, f * std::sin(theta) / lc.a - std::cos(theta), 1e-12 * D);                          // (L4)
    EXPECT_NEAR(D, f * std::sin(theta) / lc.b + std::cos(theta), 1e-12 * D);
    // Every theta puts the centre on the circle x^2 + y^2 + x / rho = 0.
    const double th2 = (5 + 170 * U(rng)) * kDeg;
    const cv::Vec2d c = lc.centre_on_locus(th2);
    const double r2 = c[0] * c[0] + c[1] * c[1];
    EXPECT_NEAR(r2 + c[0] / lc.rho(), 0, 1e-12 * (1 + r2));
  }
}

TEST(Clc, ReferenceExampleE7) {
  const gr::Quad q = {cv::Vec2d(212.1239827246, 586.2898765075), cv::Vec2d(721.9417309256, 774.0543967093),
                      cv::Vec2d(840.2506000652, 435.1118694305), cv::Vec2d(371.1455475325, 319.7788624199)};
  gr::SolveOptions o;
  o.principal_point = {640, 480};
  o.width_mm = 1.6;
  const gr::Solution s = gr::solve_clc(q, o);
  ASSERT_TRUE(s.ok()) << gr::to_string(s.status);
  EXPECT_EQ(s.method, "clc");
  const double k = 1000;  // normalisation scale: back to pixels relative to the principal point
  // Intermediates (inhomogeneous, px relative to the principal point).
  EXPECT_NEAR(s.proxy.wa[0] / s.proxy.wa[2] * k, -2923.858743, 1e-5);
  EXPECT_NEAR(s.proxy.wa[1] / s.proxy.wa[2] * k, -812.973920, 1e-5);
  EXPECT_NEAR(s.proxy.wb[0] / s.proxy.wb[2] * k, 958.502898, 1e-5);
  EXPECT_NEAR(s.proxy.wb[1] / s.proxy.wb[2] * k, -2217.201601, 1e-5);
  EXPECT_NEAR(s.proxy.m[0] * k, -120.229868, 1e-5);
  EXPECT_NEAR(s.proxy.m[1] * k, 32.245360, 1e-5);
  const double u[4][2] = {{-311.890390, 75.132661}, {225.428814, 257.828872}, {324.982085, -78.286378}, {-165.408983, -189.182610}};
  for (int i = 0; i < 4; ++i) {
    EXPECT_NEAR(s.proxy.u[static_cast<std::size_t>(i)][0] * k, u[i][0], 1e-5);
    EXPECT_NEAR(s.proxy.u[static_cast<std::size_t>(i)][1] * k, u[i][1], 1e-5);
  }
  EXPECT_EQ(s.proxy.kappa, 1);
  EXPECT_FALSE(s.proxy.behind);
  EXPECT_NEAR(s.clc.H0 * k, 327.406991, 1e-5);
  EXPECT_NEAR(s.clc.H1 * k, 289.887976, 1e-5);
  EXPECT_NEAR(s.clc.rho0, 0.020556227, 1e-8);
  EXPECT_NEAR(s.clc.rho1, -0.153567110, 1e-8);
  // Outputs to 1e-6.
  EXPECT_NEAR(s.f_px, 1000, 1e-6);
  EXPECT_NEAR(s.clc.D, 3.048300318, 1e-6);
  EXPECT_NEAR(s.clc.theta0 / kDeg, 86.407404, 1e-6);
  EXPECT_NEAR(s.clc.theta1 / kDeg, 117.912245, 1e-6);
  EXPECT_NEAR(s.clc.phi / kDeg, 115.989234, 1e-6);
  EXPECT_NEAR(s.aspect, 1.6, 1e-6);
  EXPECT_NEAR(s.width, 1.6, 1e-9);
  EXPECT_NEAR(s.height, 1.0, 1e-6);
  EXPECT_NEAR(s.camera_rect[0], 1.2, 1e-6);
  EXPECT_NEAR(s.camera_rect[1], -0.9, 1e-6);
  EXPECT_NEAR(s.camera_rect[2], 2.5, 1e-6);
  // The same camera aims at (0.3, 0.2, 0): the rotation that looks that way.
  const cv::Vec3d axis = s.R.t() * cv::Vec3d(0, 0, 1);
  const cv::Vec3d want = cv::normalize(cv::Vec3d(0.3, 0.2, 0) - cv::Vec3d(1.2, -0.9, 2.5));
  EXPECT_LT(cv::norm(axis - want), 1e-8);

  // The centered variant through the core alone.
  const gr::Quad qc = {cv::Vec2d(348.9372876223, 552.5697789853), cv::Vec2d(845.0572594953, 742.4778910745),
                       cv::Vec2d(968.2196543833, 398.1659939102), cv::Vec2d(493.2940494630, 292.2130930658)};
  gr::Quad uc;
  for (int i = 0; i < 4; ++i) uc[static_cast<std::size_t>(i)] = qc[static_cast<std::size_t>(i)] - cv::Vec2d(640, 480);
  const gr::CenteredClc c = gr::solve_centered(uc);
  ASSERT_EQ(c.status, gr::Status::ok);
  EXPECT_NEAR(c.f, 1000, 1e-6);
  EXPECT_NEAR(c.D, 3.090398323, 1e-6);
  EXPECT_NEAR(c.aspect, 1.6, 1e-6);
  EXPECT_GT(c.delta, 0);
}

TEST(Clc, NoiseFreeRoundTripsAndEqualToVanishingPoints) {  // E1, E2
  std::mt19937_64 rng(12345);
  double worst_f = 0, worst_r = 0, worst_c = 0, worst_rot = 0, worst_vp = 0, worst_centered = 0;
  int behind = 0, shrunk = 0;
  for (int t = 0; t < 10000; ++t) {
    const gr::Scene sc = gr::random_view(rng, t % 10 == 0);
    const gr::SolveOptions o = options_for(sc);
    const gr::Quad q = sc.quad();
    const gr::Solution s = gr::solve_clc(q, o);
    ASSERT_TRUE(s.ok()) << "view " << t << ": " << gr::to_string(s.status);
    ASSERT_EQ(s.method, "clc");
    behind += s.proxy.behind;
    shrunk += s.proxy.kappa < 1;
    worst_f = std::max(worst_f, rel(s.f_px, sc.f_px));
    worst_r = std::max(worst_r, rel(s.aspect, sc.w / sc.h));
    worst_c = std::max(worst_c, cv::norm(s.camera_rect - sc.C) / cv::norm(sc.C));
    worst_rot = std::max(worst_rot, gr::rotation_error_deg(s.R, sc.R));
    const gr::Solution v = gr::solve_vp(q, o);
    ASSERT_TRUE(v.ok());
    worst_vp = std::max({worst_vp, rel(s.f_px, v.f_px), rel(s.aspect, v.aspect), cv::norm(s.camera_rect - v.camera_rect) / cv::norm(v.camera_rect)});
    if (t % 10 == 0) {
      gr::Quad u;
      for (int i = 0; i < 4; ++i) u[static_cast<std::size_t>(i)] = q[static_cast<std::size_t>(i)] - sc.principal_point;
      const gr::CenteredClc c = gr::solve_centered(u);
      ASSERT_EQ(c.status, gr::Status::ok);
      worst_centered = std::max({worst_centered, rel(c.f, sc.f_px), rel(c.aspect, sc.w / sc.h), rel(c.D, cv::norm(sc.C))});
    }
  }
  EXPECT_LE(worst_f, 1e-8);
  EXPECT_LE(worst_r, 1e-8);
  EXPECT_LE(worst_c, 1e-8);
  EXPECT_LE(worst_rot, 1e-7);
  EXPECT_LE(worst_vp, 1e-9);
  EXPECT_LE(worst_centered, 1e-8);
  RecordProperty("behind", behind);
  RecordProperty("shrunk", shrunk);
}

TEST(Clc, RectangleTestEqualsVanishingPointTest) {  // E4
  std::mt19937_64 rng(99);
  std::uniform_real_distribution<double> U(0, 1);
  int positive = 0;
  for (int t = 0; t < 10000; ++t) {
    // A centered convex quad that is not made from a rectangle.
    const double a0 = 2 * std::numbers::pi * U(rng), a1 = a0 + (20 + 140 * U(rng)) * kDeg;
    const cv::Vec2d d0(std::cos(a0), std::sin(a0)), d1(std::cos(a1), std::sin(a1));
    const gr::Quad u = {d0 * (100 + 300 * U(rng)), d1 * (100 + 300 * U(rng)), -d0 * (100 + 300 * U(rng)), -d1 * (100 + 300 * U(rng))};
    const gr::CenteredClc c = gr::solve_centered(u);
    gr::Quad q;
    for (int i = 0; i < 4; ++i) q[static_cast<std::size_t>(i)] = u[static_cast<std::size_t>(i)] + cv::Vec2d(640, 480);
    gr::SolveOptions o;
    o.principal_point = {640, 480};
    const gr::Solution v = gr::solve_vp(q, o);
    ASSERT_EQ(c.delta > 0, v.ok()) << t;
    if (v.ok()) {
      ++positive;
      EXPECT_LE(rel(c.f, v.f_px), 1e-8);
    } else {
      EXPECT_EQ(c.status, gr::Status::not_a_rectangle);
    }
  }
  EXPECT_GT(positive, 1000);
  EXPECT_LT(positive, 9000);
}

TEST(Clc, ProxyBehindTheCameraAndShrunkProxy) {  // E6
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> U(0, 1);
  // A camera pitched up: the principal ray meets the plane behind it.
  int behind = 0;
  for (int t = 0; t < 1000; ++t) {
    gr::Scene s;
    s.f_px = 400 + 300 * U(rng);
    s.w = 1.2 + U(rng);
    s.h = 1.0;
    s.C = cv::Vec3d((U(rng) - 0.5) * 0.5, -3 - 2 * U(rng), 0.8 + 0.5 * U(rng));  // above the plane (z > 0), in front of it
    const cv::Vec3d target = s.C + cv::Vec3d((U(rng) - 0.5) * 0.2, 1, 0.02 + 0.1 * U(rng));  // level-ish, a little upwards
    s.R = gr::look_at(s.C, target, (U(rng) - 0.5) * 0.3);
    if (!s.inside()) continue;
    const gr::Solution r = gr::solve_clc(s.quad(), options_for(s));
    ASSERT_TRUE(r.ok()) << t;
    ASSERT_EQ(r.method, "clc");
    EXPECT_TRUE(r.proxy.behind);
    behind += r.proxy.behind;
    EXPECT_LE(rel(r.f_px, s.f_px), 1e-9);
    EXPECT_LE(rel(r.aspect, s.w / s.h), 1e-9);
    EXPECT_LE(gr::rotation_error_deg(r.R, s.R), 1e-7);
  }
  EXPECT_GT(behind, 300);
  // A steep downward view of a large, far rectangle: O' much nearer than the
  // rectangle, the translated copy would straddle the camera plane.
  int shrunk = 0;
  for (int t = 0; t < 1000; ++t) {
    gr::Scene s;
    s.f_px = 600 + 600 * U(rng);
    s.w = 6 + 6 * U(rng);
    s.h = 5;
    s.C = cv::Vec3d((U(rng) - 0.5), -12 - 4 * U(rng), 1 + U(rng));
    const cv::Vec3d aim(0, s.C[1] + 1.0 + U(rng), 0);  // the principal ray hits the floor just ahead of the camera
    s.R = gr::look_at(s.C, aim, (U(rng) - 0.5) * 0.2);
    s.height_px = 4000;  // a tall sensor so the far rectangle stays in view
    s.width_px = 4000;
    s.principal_point = {2000, 2000};
    if (!s.in_front()) continue;
    gr::SolveOptions o = options_for(s);
    o.width_mm = s.w;
    const gr::Solution r = gr::solve_clc(s.quad(), o);
    ASSERT_TRUE(r.ok()) << t;
    shrunk += r.proxy.kappa < 1;
    EXPECT_LE(rel(r.f_px, s.f_px), 1e-8);
    EXPECT_LE(rel(r.aspect, s.w / s.h), 1e-8);
    EXPECT_LE(cv::norm(r.camera_rect - s.C) / cv::norm(s.C), 1e-8);
  }
  RecordProperty("shrunk", shrunk);
  EXPECT_GT(shrunk, 50);
}

TEST(Clc, DegenerateViewsAreUnobservable) {
  gr::Scene s;
  s.f_px = 900;
  s.w = 1.6;
  s.h = 1;
  gr::SolveOptions o = options_for(s);
  // Fronto-parallel: straight down onto the centre.
  s.C = cv::Vec3d(0, 0, 3);
  s.R = gr::look_at(s.C, cv::Vec3d(0, 0, 0), 0);
  EXPECT_EQ(gr::solve_clc(s.quad(), o).status, gr::Status::fronto_parallel);
  EXPECT_EQ(gr::solve_vp(s.quad(), o).status, gr::Status::fronto_parallel);
  // ... off centre too.
  s.R = gr::look_at(s.C, cv::Vec3d(0, 0, 0), 0);
  s.C = cv::Vec3d(0.4, -0.2, 3);
  {
    // Translating a camera that looks straight down keeps the image a rectangle.
    gr::Scene t = s;
    t.R = cv::Matx33d(1, 0, 0, 0, -1, 0, 0, 0, -1);
    EXPECT_EQ(gr::solve_clc(t.quad(), o).status, gr::Status::fronto_parallel);
  }
  // A side parallel to the image plane: a tilt about the rectangle's X axis.
  {
    gr::Scene t = s;
    t.C = cv::Vec3d(0, -2, 2.5);
    t.R = cv::Matx33d(1, 0, 0, 0, -1, 0, 0, 0, -1);
    const double a = 35 * kDeg;  // pitch about the camera's x axis (the rectangle's X)
    const cv::Matx33d P(1, 0, 0, 0, std::cos(a), -std::sin(a), 0, std::sin(a), std::cos(a));
    t.R = P * t.R;
    ASSERT_TRUE(t.in_front());
    EXPECT_EQ(gr::solve_clc(t.quad(), o).status, gr::Status::side_parallel);
    EXPECT_EQ(gr::solve_vp(t.quad(), o).status, gr::Status::side_parallel);
    // With f known the pose and the aspect are still there.
    gr::SolveOptions ow = o;
    ow.width_mm = t.w;
    const gr::Solution k = gr::solve_known_focal(t.quad(), t.f_px, ow);
    ASSERT_TRUE(k.ok());
    EXPECT_NEAR(k.aspect, 1.6, 1e-8);
    EXPECT_LT(cv::norm(k.camera_rect - t.C) / cv::norm(t.C), 1e-8);
  }
  // An image parallelogram that is not a rectangle: an affine view.
  const gr::Quad par = {cv::Vec2d(500, 400), cv::Vec2d(700, 400), cv::Vec2d(760, 560), cv::Vec2d(560, 560)};
  EXPECT_EQ(gr::solve_clc(par, o).status, gr::Status::parallelogram);
  EXPECT_EQ(gr::solve_vp(par, o).status, gr::Status::parallelogram);
  // The principal ray parallel to the plane: a level camera looking along the floor.
  {
    gr::Scene t = s;
    t.C = cv::Vec3d(0.3, -4, 0.7);
    // Level (z horizontal), y = -Z (down), turned 20 degrees so that no side is parallel to the image.
    const double a = 20 * kDeg;
    t.R = cv::Matx33d(std::cos(a), -std::sin(a), 0, 0, 0, -1, std::sin(a), std::cos(a), 0);
    ASSERT_TRUE(t.in_front());
    gr::SolveOptions no_fallback = o;
    no_fallback.vp_fallback = false;
    EXPECT_EQ(gr::solve_clc(t.quad(), no_fallback).status, gr::Status::principal_ray_parallel);
    const gr::Solution v = gr::solve_vp(t.quad(), o);
    ASSERT_TRUE(v.ok());
    EXPECT_LE(rel(v.f_px, t.f_px), 1e-9);
    const gr::Solution c = gr::solve_clc(t.quad(), o);  // falls back
    ASSERT_TRUE(c.ok());
    EXPECT_EQ(c.method, "vp");
    EXPECT_LE(rel(c.aspect, 1.6), 1e-9);
  }
  // A quad that no rectangle with this principal point can give.
  const gr::Quad kite = {cv::Vec2d(640, 380), cv::Vec2d(740, 480), cv::Vec2d(640, 780), cv::Vec2d(540, 480)};
  EXPECT_EQ(gr::solve_clc(kite, o).status, gr::Status::not_a_rectangle);
  EXPECT_EQ(gr::solve_vp(kite, o).status, gr::Status::not_a_rectangle);
}

TEST(Clc, InvalidQuads) {
  gr::SolveOptions o;
  o.principal_point = {640, 480};
  const gr::Quad bowtie = {cv::Vec2d(500, 400), cv::Vec2d(700, 560), cv::Vec2d(700, 400), cv::Vec2d(500, 560)};
  EXPECT_NE(gr::check_quad(bowtie).find("crosses itself"), std::string::npos) << gr::check_quad(bowtie);
  EXPECT_EQ(gr::solve_clc(bowtie, o).status, gr::Status::invalid_quad);
  const gr::Quad dart = {cv::Vec2d(500, 400), cv::Vec2d(700, 400), cv::Vec2d(560, 440), cv::Vec2d(500, 560)};
  EXPECT_NE(gr::check_quad(dart).find("not convex"), std::string::npos) << gr::check_quad(dart);
  const gr::Quad line = {cv::Vec2d(500, 400), cv::Vec2d(600, 400), cv::Vec2d(700, 400), cv::Vec2d(500, 560)};
  EXPECT_NE(gr::check_quad(line).find("collinear"), std::string::npos) << gr::check_quad(line);
  const gr::Quad same = {cv::Vec2d(500, 400), cv::Vec2d(500, 400), cv::Vec2d(700, 400), cv::Vec2d(500, 560)};
  EXPECT_NE(gr::check_quad(same).find("coincide"), std::string::npos);
  const gr::Quad nan = {cv::Vec2d(NAN, 400), cv::Vec2d(500, 400), cv::Vec2d(700, 400), cv::Vec2d(500, 560)};
  EXPECT_NE(gr::check_quad(nan).find("not a finite"), std::string::npos);
  EXPECT_EQ(gr::solve_vp(dart, o).status, gr::Status::invalid_quad);
  EXPECT_EQ(gr::solve_known_focal(line, 1000, o).status, gr::Status::invalid_quad);
  // A sliver the fuzzer found (fuzz/fuzz_rect.cc): convex, but no rectangle
  // in front of a camera gives it; the known-f fit must not call it solved.
  const gr::Quad sliver = {cv::Vec2d(7.4e-68, -8577.505889892576), cv::Vec2d(-8577.50588235294, -4.785e-63), cv::Vec2d(-8577.630882285914, -8577.50588235294),
                           cv::Vec2d(-8577.50588235294, -8577.507804960182)};
  const gr::Solution ks = gr::solve_known_focal(sliver, 1000, o);
  EXPECT_TRUE(!ks.ok() || (ks.aspect > 0 && std::isfinite(ks.aspect))) << gr::to_string(ks.status) << " aspect " << ks.aspect;
  // Any order of the same corners: cyclic_order repairs it.
  const gr::Quad fixed = gr::cyclic_order(bowtie);
  EXPECT_TRUE(gr::check_quad(fixed).empty());
}

TEST(Clc, KnownFocalAndIppe) {
  std::mt19937_64 rng(3);
  for (int t = 0; t < 300; ++t) {
    const gr::Scene sc = gr::random_view(rng);
    const gr::SolveOptions o = options_for(sc);
    const gr::Solution k = gr::solve_known_focal(sc.quad(), sc.f_px, o);
    ASSERT_TRUE(k.ok());
    EXPECT_LE(rel(k.aspect, sc.w / sc.h), 1e-7);
    EXPECT_LE(cv::norm(k.camera_rect - sc.C) / cv::norm(sc.C), 1e-7);
    const gr::Solution p = gr::solve_known_focal(sc.quad(), sc.f_px, o, sc.w / sc.h);
    ASSERT_TRUE(p.ok());
    EXPECT_EQ(p.method, "ippe");
    EXPECT_LE(cv::norm(p.camera_rect - sc.C) / cv::norm(sc.C), 1e-7);
    EXPECT_LE(gr::rotation_error_deg(p.R, sc.R), 1e-5);
  }
}

TEST(Clc, PredictedSigmaGatesTheFocalError) {
  // At 0.5 px corner noise the views whose predicted sigma_f / f is below 5 %
  // have a smaller f error than all views (CLC.md §9: 1.6 % median kept).
  std::mt19937_64 rng(12345);
  std::normal_distribution<double> N(0, 0.5);
  std::vector<double> all, kept;
  for (int t = 0; t < 2000; ++t) {
    const gr::Scene sc = gr::random_view(rng);
    const gr::SolveOptions o = options_for(sc);
    gr::Quad q = sc.quad();
    for (auto& p : q) p += cv::Vec2d(N(rng), N(rng));
    const gr::Solution s = gr::solve_clc(q, o);
    if (!s.ok()) continue;
    const double err = rel(s.f_px, sc.f_px);
    all.push_back(err);
    if (gr::predicted_sigma_f(q, o, 0.5) / s.f_px < 0.05) kept.push_back(err);
  }
  auto median = [](std::vector<double> v) {
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
    return v[v.size() / 2];
  };
  ASSERT_GT(kept.size(), all.size() / 5);
  EXPECT_LT(median(kept), 0.025);
  EXPECT_LT(median(kept), median(all) / 2);
}

TEST(Clc, RectificationMapsTheCorners) {
  std::mt19937_64 rng(11);
  const gr::Scene sc = gr::random_view(rng);
  const gr::SolveOptions o = options_for(sc);
  const gr::Solution s = gr::solve_clc(sc.quad(), o);
  ASSERT_TRUE(s.ok());
  const int W = 400;
  const cv::Matx33d H = gr::rectification(s, o, W);
  const double Hout = W / s.aspect;
  const cv::Vec3d out[4] = {{0, 0, 1}, {double(W), 0, 1}, {double(W), Hout, 1}, {0, Hout, 1}};
  for (int i = 0; i < 4; ++i) {
    const cv::Vec3d p = H * out[i];
    EXPECT_LT(cv::norm(cv::Vec2d(p[0] / p[2], p[1] / p[2]) - sc.quad()[static_cast<std::size_t>(i)]), 1e-6);
  }
}
