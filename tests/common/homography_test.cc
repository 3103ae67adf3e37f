// fit_homography against cv::findHomography (method 0): the same least-
// squares fit, exact on four points, refused on degenerate ones.
#include "common/homography.h"

#include <gtest/gtest.h>

#include <opencv2/calib3d.hpp>
#include <random>
#include <vector>

namespace {

using guidepath::fit_homography;

double rms(const cv::Matx33d& H, const std::vector<cv::Point2d>& src, const std::vector<cv::Point2d>& dst) {
  double e = 0;
  for (std::size_t i = 0; i < src.size(); ++i) {
    const cv::Vec3d q = H * cv::Vec3d(src[i].x, src[i].y, 1);
    e += std::pow(q[0] / q[2] - dst[i].x, 2) + std::pow(q[1] / q[2] - dst[i].y, 2);
  }
  return std::sqrt(e / static_cast<double>(src.size()));
}

// A strong perspective (a forward camera's view of a strip of glyphs).
const cv::Matx33d kTruth(2.1, 0.3, 640, -0.2, 0.9, 500, 0.0004, 0.0021, 1);

TEST(Homography, SameFitAsOpenCvOnNoisyPoints) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> ux(-400, 400), uy(-20, 20);
  std::normal_distribution<double> noise(0, 0.3);
  for (int trial = 0; trial < 20; ++trial) {
    std::vector<cv::Point2d> src, dst;
    for (int i = 0; i < 16 + 8 * trial; ++i) {
      src.emplace_back(ux(rng), uy(rng));
      const cv::Vec3d q = kTruth * cv::Vec3d(src.back().x, src.back().y, 1);
      dst.emplace_back(q[0] / q[2] + noise(rng), q[1] / q[2] + noise(rng));
    }
    cv::Matx33d H;
    ASSERT_TRUE(fit_homography(src.data(), dst.data(), src.size(), H));
    const cv::Matx33d Hcv(cv::findHomography(src, dst, 0));
    // Both minimise the reprojection error: ours no worse than OpenCV's.
    EXPECT_LE(rms(H, src, dst), rms(Hcv, src, dst) * (1 + 1e-6) + 1e-9) << "trial " << trial;
    EXPECT_LT(rms(H, src, dst), 0.5);  // 0.3 px per axis: 0.42 px per point
    // The DLT alone is close but not the least-squares fit.
    cv::Matx33d H0;
    ASSERT_TRUE(fit_homography(src.data(), dst.data(), src.size(), H0, 0));
    EXPECT_GE(rms(H0, src, dst), rms(H, src, dst) - 1e-12);
  }
}

TEST(Homography, ExactOnFourPointsAndFloatInput) {
  const std::vector<cv::Point2f> src{{0, 0}, {5, 0}, {5, 5}, {0, 5}};
  std::vector<cv::Point2f> dst;
  for (const auto& p : src) {
    const cv::Vec3d q = kTruth * cv::Vec3d(p.x, p.y, 1);
    dst.emplace_back(static_cast<float>(q[0] / q[2]), static_cast<float>(q[1] / q[2]));
  }
  cv::Matx33d H;
  ASSERT_TRUE(fit_homography(src.data(), dst.data(), src.size(), H));
  for (std::size_t i = 0; i < src.size(); ++i) {
    const cv::Vec3d q = H * cv::Vec3d(src[i].x, src[i].y, 1);
    EXPECT_NEAR(q[0] / q[2], dst[i].x, 1e-3);
    EXPECT_NEAR(q[1] / q[2], dst[i].y, 1e-3);
  }
}

TEST(Homography, RefusesDegeneratePoints) {
  cv::Matx33d H;
  const std::vector<cv::Point2d> three{{0, 0}, {1, 0}, {0, 1}};
  EXPECT_FALSE(fit_homography(three.data(), three.data(), three.size(), H));
  const std::vector<cv::Point2d> same(6, cv::Point2d(3, 4));
  EXPECT_FALSE(fit_homography(same.data(), same.data(), same.size(), H));
  // Collinear sources: no unique plane map; the fit must not return NaNs as success.
  std::vector<cv::Point2d> line, dst;
  for (int i = 0; i < 8; ++i) {
    line.emplace_back(i, 2 * i);
    dst.emplace_back(i + 0.1 * (i % 3), i);
  }
  if (fit_homography(line.data(), dst.data(), line.size(), H)) {
    for (int k = 0; k < 9; ++k) EXPECT_TRUE(std::isfinite(H(k / 3, k % 3)));
  }
}

// The DLT's eigenvector by inverse iteration (least_eigenvector) is
// cv::eigen's to rounding, on the normal matrices of noisy strips and exact
// four-point fits (always taken), and on random positive semi-definite
// matrices where it takes them (it declines where the two least
// eigenvalues are too close; fit_homography then takes cv::eigen's). Where
// they are equal, what it gives is in their eigenspace.
TEST(Homography, LeastEigenvectorIsOpenCvsEigenvector) {
  std::mt19937 rng(11);
  std::normal_distribution<double> g(0, 1);
  int random_taken = 0;
  auto check = [&](const cv::Matx<double, 9, 9>& M, const char* what, int trial, bool must_take) {
    cv::Matx<double, 9, 1> values;
    cv::Matx<double, 9, 9> vectors;
    ASSERT_TRUE(cv::eigen(M, values, vectors));
    double v[9];
    const bool taken = guidepath::least_eigenvector(M, v);
    if (must_take) ASSERT_TRUE(taken) << what << " " << trial;
    if (!taken) return;
    random_taken += !must_take;
    double dot = 0;
    for (int k = 0; k < 9; ++k) dot += v[k] * vectors(8, k);
    const double sign = dot < 0 ? -1 : 1;
    for (int k = 0; k < 9; ++k) EXPECT_NEAR(sign * v[k], vectors(8, k), 1e-12) << what << " " << trial << " entry " << k;
  };
  for (int trial = 0; trial < 200; ++trial) {
    // Four glyphs' corners along a strip (the chain fill's fits), noisy, or
    // four corners exactly (rank 8).
    const cv::Matx33d H(1 + 0.2 * g(rng), 0.2 * g(rng), 0.3 * g(rng), 0.2 * g(rng), 1 + 0.2 * g(rng), 0.3 * g(rng), 0.05 * g(rng), 0.05 * g(rng), 1);
    for (const bool exact : {false, true}) {
      cv::Matx<double, 9, 9> A = cv::Matx<double, 9, 9>::zeros();
      const int n = exact ? 4 : 16;
      for (int i = 0; i < n; ++i) {
        const double x = exact ? (i == 1 || i == 2 ? 1.0 : -1.0) : 0.8 * (i / 4) - 1.2, y = exact ? (i >= 2 ? 1.0 : -1.0) : (i % 4 < 2 ? -0.5 : 0.5);
        const cv::Vec3d p = H * cv::Vec3d(x, y, 1);
        const double e = exact ? 0 : 1e-3;
        const double u = p[0] / p[2] + e * g(rng), w = p[1] / p[2] + e * g(rng);
        const double r1[9] = {x, y, 1, 0, 0, 0, -u * x, -u * y, -u};
        const double r2[9] = {0, 0, 0, x, y, 1, -w * x, -w * y, -w};
        for (int r = 0; r < 9; ++r)
          for (int c = 0; c < 9; ++c) A(r, c) += r1[r] * r1[c] + r2[r] * r2[c];
      }
      check(A, exact ? "four exact points" : "noisy strip", trial, true);
    }
    // B^T B of a random 9 x 9 B.
    cv::Matx<double, 9, 9> B;
    for (int k = 0; k < 81; ++k) B.val[k] = g(rng);
    check(B.t() * B, "random", trial, false);
  }
  EXPECT_GT(random_taken, 150);
  // Two equal least eigenvalues (axes 0 and 7): a vector of their plane,
  // or none.
  const cv::Matx<double, 9, 9> D = cv::Matx<double, 9, 9>::diag(cv::Vec<double, 9>(0.5, 1, 2, 3, 4, 5, 6, 0.5, 8));
  double v[9];
  if (guidepath::least_eigenvector(D, v))
    for (int k = 1; k < 7; ++k) EXPECT_NEAR(v[k], 0, 1e-12) << k;
  // The least axis of a diagonal matrix, found from the start it picks.
  const cv::Matx<double, 9, 9> D7 = cv::Matx<double, 9, 9>::diag(cv::Vec<double, 9>(0.5, 1, 2, 3, 4, 5, 6, 0.3, 8));
  ASSERT_TRUE(guidepath::least_eigenvector(D7, v));
  EXPECT_NEAR(std::abs(v[7]), 1, 1e-12);
  EXPECT_FALSE(guidepath::least_eigenvector(cv::Matx<double, 9, 9>::zeros(), v));
}

}  // namespace

// invert_spd (the error figures' normal matrices) is cv::invert's SVD
// inverse to rounding on a homography fit's J^T J of strips of glyph
// corners, badly scaled (floor millimetres against pixels) as the decoder's
// are, and on random well-conditioned matrices; it declines a singular or
// nearly singular one (a strip of one glyph's row of corners: collinear
// points), and a matrix with a non-positive diagonal.
TEST(Homography, InvertSpdIsTheSvdInverseWhereItTakesOne) {
  std::mt19937 rng(5);
  std::normal_distribution<double> g(0, 1);
  auto relative_difference = [](const cv::Matx<double, 8, 8>& a, const cv::Matx<double, 8, 8>& b) {
    double worst = 0;
    for (int r = 0; r < 8; ++r)
      for (int c = 0; c < 8; ++c)
        worst = std::max(worst, std::abs(a(r, c) - b(r, c)) / std::sqrt(std::abs(b(r, r) * b(c, c))));
    return worst;
  };
  for (int trial = 0; trial < 200; ++trial) {
    const cv::Matx33d G(300 + 30 * g(rng), 20 * g(rng), 640 + 50 * g(rng), 20 * g(rng), 300 + 30 * g(rng), 360 + 50 * g(rng), 0.02 * g(rng),
                        0.02 * g(rng), 1);
    cv::Matx<double, 8, 8> JtJ = cv::Matx<double, 8, 8>::zeros();
    const int glyphs = 3 + trial % 10;
    for (int k = 0; k < glyphs; ++k)
      for (int c = 0; c < 4; ++c) {
        const double x = 0.3 * k + (c == 1 || c == 2 ? 0.15 : 0), y = c >= 2 ? 0.075 : -0.075;
        double pu, pv, ju[8], jv[8];
        guidepath::homography_point_jacobian(G, x, y, pu, pv, ju, jv);
        for (int r = 0; r < 8; ++r)
          for (int q = 0; q < 8; ++q) JtJ(r, q) += ju[r] * ju[q] + jv[r] * jv[q];
      }
    cv::Matx<double, 8, 8> svd, spd;
    ASSERT_GT(cv::invert(JtJ, svd, cv::DECOMP_SVD), 0);
    ASSERT_TRUE(guidepath::invert_spd(JtJ, spd)) << trial;
    EXPECT_LT(relative_difference(spd, svd), 1e-9) << trial;
    cv::Matx<double, 8, 8> B;
    for (double& v : B.val) v = g(rng);
    const cv::Matx<double, 8, 8> R = B.t() * B + cv::Matx<double, 8, 8>::eye();
    ASSERT_GT(cv::invert(R, svd, cv::DECOMP_SVD), 0);
    ASSERT_TRUE(guidepath::invert_spd(R, spd));
    EXPECT_LT(relative_difference(spd, svd), 1e-12) << trial;
  }
  // Collinear points: the homography is not fixed across the line.
  cv::Matx<double, 8, 8> line = cv::Matx<double, 8, 8>::zeros(), inv = cv::Matx<double, 8, 8>::eye();
  for (int k = 0; k < 12; ++k) {
    double pu, pv, ju[8], jv[8];
    guidepath::homography_point_jacobian(cv::Matx33d::eye(), 0.1 * k, 0, pu, pv, ju, jv);
    for (int r = 0; r < 8; ++r)
      for (int q = 0; q < 8; ++q) line(r, q) += ju[r] * ju[q] + jv[r] * jv[q];
  }
  EXPECT_FALSE(guidepath::invert_spd(line, inv));
  EXPECT_EQ(inv, (cv::Matx<double, 8, 8>::eye()));  // untouched
  cv::Matx<double, 8, 8> indefinite = cv::Matx<double, 8, 8>::eye();
  indefinite(3, 3) = -1;
  EXPECT_FALSE(guidepath::invert_spd(indefinite, inv));
  EXPECT_FALSE(guidepath::invert_spd(cv::Matx<double, 8, 8>::zeros(), inv));
}
