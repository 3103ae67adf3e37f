// The thesis' pipeline (src/decode/thesis.h), stage by stage on constructed
// inputs, and as a whole on rendered views.
#include "decode/thesis.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "common/error.h"
#include "decode/decoder.h"
#include "render/render_view.h"
#include "render/track_pose.h"
#include "render/truth.h"
#include "tests/gen/test_util.h"

namespace guidepath::decode::thesis {
namespace {

// A glyph of the eh5 template drawn dark on light, `m` pixels per module,
// its (col, row) grid mapped by the affine A (module units -> pixels).
cv::Mat draw_glyph(int bit, const cv::Matx23d& A, cv::Size size) {
  const GlyphTemplate& t = glyph_template("eh5");
  cv::Mat img(size, CV_8UC1, cv::Scalar(230));
  for (int r = 0; r < t.modules; ++r)
    for (int c = 0; c < t.modules; ++c) {
      if (!t.inked(bit, r, c)) continue;
      std::vector<cv::Point> q;
      for (const auto& [u, v] : std::vector<std::pair<int, int>>{{c, r}, {c + 1, r}, {c + 1, r + 1}, {c, r + 1}}) {
        const cv::Vec2d p = A * cv::Vec3d(u, v, 1);
        q.emplace_back(static_cast<int>(std::lround(p[0] * 16)), static_cast<int>(std::lround(p[1] * 16)));
      }
      cv::fillConvexPoly(img, q, cv::Scalar(25), cv::LINE_AA, 4);
    }
  return img;
}

std::vector<cv::Point2d> glyph_corners(const cv::Mat& img, std::vector<cv::Point2d>* polygon = nullptr) {
  cv::Mat bin;
  threshold_objects(img, valley_threshold(img), true, bin);
  const auto contours = trace_contours(bin, 20, 100000);
  if (contours.size() != 1) return {};
  const AreaDeviation ad(contours[0]);
  const auto v = split_and_merge(ad, scan_along(ad, 0.5), 0.25, 20);
  std::vector<cv::Point2d> poly;
  for (int i : v) poly.emplace_back(ad.points()[static_cast<std::size_t>(i)]);
  if (polygon) *polygon = poly;
  return parse_corners(poly, 45, 3.5, 3);
}

TEST(ThesisThreshold, ValleyBetweenTheTwoModes) {
  cv::Mat img(100, 100, CV_8UC1);
  std::mt19937 rng(1);
  std::normal_distribution<double> dark(50, 8), light(200, 10);
  for (int y = 0; y < 100; ++y)
    for (int x = 0; x < 100; ++x) img.at<std::uint8_t>(y, x) = cv::saturate_cast<std::uint8_t>(x < 30 ? dark(rng) : light(rng));
  const int T = valley_threshold(img);
  EXPECT_GT(T, 85);
  EXPECT_LT(T, 165);
  EXPECT_EQ(valley_threshold(cv::Mat(50, 50, CV_8UC1, cv::Scalar(128))), -1);  // one mode: no valley
}

TEST(ThesisContour, ChainCodesOfARectangleAndHolesLeftOut) {
  cv::Mat grey(40, 40, CV_8UC1, cv::Scalar(255));
  cv::rectangle(grey, cv::Rect(5, 7, 10, 6), cv::Scalar(0), cv::FILLED);  // 10 x 6 pixels
  cv::rectangle(grey, cv::Rect(20, 20, 15, 15), cv::Scalar(0), cv::FILLED);
  cv::rectangle(grey, cv::Rect(24, 24, 6, 6), cv::Scalar(255), cv::FILLED);  // a hole
  cv::Mat bin;
  threshold_objects(grey, 128, true, bin);
  const auto c = trace_contours(bin, 4, 1000);
  ASSERT_EQ(c.size(), 2u);  // two outer boundaries; the hole's boundary is not one
  EXPECT_EQ(c[0].start, cv::Point(5, 7));
  EXPECT_EQ(c[0].codes.size(), 2u * (10 - 1) + 2u * (6 - 1));
  EXPECT_EQ(c[0].twice_area, 2 * (10 - 1) * (6 - 1));
  // Region on the left: from the top-left pixel the boundary runs down (code 6).
  EXPECT_EQ(c[0].codes.front(), 6);
  const auto p = contour_points(c[0]);
  cv::Point end = p.back();
  end.x += kChainDx[c[0].codes.back()];
  end.y += kChainDy[c[0].codes.back()];
  EXPECT_EQ(end, p.front());  // closed
  // Traced pixels are marked 2.
  EXPECT_EQ(bin.at<std::uint8_t>(7 + 1, 5 + 1), 2);
}

TEST(ThesisPolygon, AreaDeviationMatchesTheTriangleSums) {
  cv::Mat grey(60, 60, CV_8UC1, cv::Scalar(255));
  cv::circle(grey, cv::Point(30, 30), 20, cv::Scalar(0), cv::FILLED);
  cv::Mat bin;
  threshold_objects(grey, 128, true, bin);
  const auto c = trace_contours(bin, 4, 10000);
  ASSERT_EQ(c.size(), 1u);
  const AreaDeviation ad(c[0]);
  const auto& p = ad.points();
  const int N = static_cast<int>(p.size());
  for (const auto& [m, n] : std::vector<std::pair<int, int>>{{0, 10}, {5, 40}, {N - 7, 12}, {3, N - 1}}) {
    long sum = 0;  // eq III.5 by brute force: twice the triangles (P_m, P_i, P_i+1)
    for (int i = m; i != n; i = (i + 1) % N) {
      const cv::Point a = p[static_cast<std::size_t>(i)] - p[static_cast<std::size_t>(m)], b = p[static_cast<std::size_t>((i + 1) % N)] - p[static_cast<std::size_t>(m)];
      sum += static_cast<long>(a.x) * b.y - static_cast<long>(a.y) * b.x;
    }
    EXPECT_EQ(ad.twice_area(m, n), sum) << m << " " << n;
  }
}

TEST(ThesisCorners, TwelveCornersOfUprightAndTurnedGlyphs) {
  const Models models = build_models(glyph_template("eh5"));
  ASSERT_EQ(models.polygon[0].size(), 12u);
  ASSERT_EQ(models.polygon[1].size(), 12u);
  ThesisOptions o;
  // Glyphs of 8 px modules turned through a full circle: most give the 12
  // corners, every one recognised is recognised right, and its outer
  // corners come out within a pixel and a bit of the drawn ones (the traced
  // boundary runs on pixel centres, half a pixel inside).
  int views = 0, read = 0;
  for (int bit = 0; bit < 2; ++bit)
    for (int deg = 0; deg < 360; deg += 10) {
      const double a = deg * std::numbers::pi / 180, m = 8;
      const cv::Matx23d A(m * std::cos(a), -m * std::sin(a), 60, m * std::sin(a), m * std::cos(a), 60);
      const cv::Mat img = draw_glyph(bit, A, {120, 120});
      const auto corners = glyph_corners(img);
      ++views;
      double score = 0;
      const int got = recognise(corners, models, o, score);
      if (got < 0) continue;
      EXPECT_EQ(got, bit) << deg;
      std::vector<std::pair<int, int>> pairs;
      cv::Matx33d H;
      ASSERT_TRUE(match_vertices(corners, models, bit, o, pairs, H)) << deg;
      EXPECT_GE(pairs.size(), 11u);
      ++read;
      // H is the same turned by 180 degrees: either correspondence is right.
      for (const int turn : {0, 1}) {
        double worst = 0;
        for (const auto& [u, v] : std::vector<std::pair<int, int>>{{0, 0}, {5, 0}, {5, 5}, {0, 5}}) {
          const cv::Vec3d q = H * cv::Vec3d(u, v, 1);
          const cv::Vec2d t = turn ? A * cv::Vec3d(5 - u, 5 - v, 1) : A * cv::Vec3d(u, v, 1);
          worst = std::max(worst, std::hypot(q[0] / q[2] - t[0], q[1] / q[2] - t[1]));
        }
        if (turn == 0 && worst < 1.2) break;
        if (turn == 1 || bit == 1) {
          EXPECT_LT(worst, 1.2) << "bit " << bit << " deg " << deg;
        }
        if (bit == 1) break;
      }
    }
  EXPECT_GE(read, views * 8 / 10) << read << " of " << views;
}

TEST(ThesisRecognise, OtherShapesAreNotCodes) {
  const Models models = build_models(glyph_template("eh5"));
  ThesisOptions o;
  double score = 0;
  // A square, an L and a plus sign.
  cv::Mat img(100, 100, CV_8UC1, cv::Scalar(230));
  cv::rectangle(img, cv::Rect(20, 20, 40, 40), cv::Scalar(20), cv::FILLED);
  EXPECT_EQ(recognise(glyph_corners(img), models, o, score), -1);
  img.setTo(230);
  cv::rectangle(img, cv::Rect(20, 20, 40, 10), cv::Scalar(20), cv::FILLED);
  cv::rectangle(img, cv::Rect(20, 20, 10, 50), cv::Scalar(20), cv::FILLED);
  EXPECT_EQ(recognise(glyph_corners(img), models, o, score), -1);
  img.setTo(230);
  cv::rectangle(img, cv::Rect(40, 15, 12, 60), cv::Scalar(20), cv::FILLED);
  cv::rectangle(img, cv::Rect(15, 40, 60, 12), cv::Scalar(20), cv::FILLED);
  EXPECT_EQ(recognise(glyph_corners(img), models, o, score), -1);  // 12 corners, all arms equal: neither E nor H
}

TEST(ThesisPose, ArunPlanarClosedFormIsExact) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int trial = 0; trial < 20; ++trial) {
    const cv::Vec3d rv(u(rng), u(rng), u(rng));
    cv::Matx33d R0;
    cv::Rodrigues(rv, R0);
    const cv::Vec3d T0(u(rng) * 100, u(rng) * 100, 500 + u(rng) * 100);
    std::vector<cv::Point2d> p;
    std::vector<cv::Vec3d> r;
    for (int i = 0; i < 12; ++i) {
      p.emplace_back(u(rng) * 15, u(rng) * 15);
      r.push_back(R0 * cv::Vec3d(p.back().x, p.back().y, 0) + T0);
    }
    cv::Matx33d R;
    cv::Vec3d T;
    ASSERT_TRUE(fit_rigid_planar(p, r, R, T));
    EXPECT_LT(cv::norm(R - R0), 1e-9);
    EXPECT_LT(cv::norm(T - T0), 1e-7);
    EXPECT_NEAR(cv::determinant(R), 1, 1e-12);
  }
}

TEST(ThesisPose, HaralickJooConvergesToThePose) {
  // An E outline 150 mm wide, 300 mm in front of a camera and tilted: strong
  // perspective. The residual never grows (eq IV.30) and the iteration
  // reaches the pose; a glyph seen small is nearly an affine view and the
  // same iteration crawls (the reason the thesis' per-glyph 3D is poor at
  // a distance: docs/DECISIONS.md).
  const Models models = build_models(glyph_template("eh5"));
  for (const double tilt : {0.05, 0.5, 0.8}) {
    cv::Matx33d R0;
    cv::Rodrigues(cv::Vec3d(tilt, 0.1, 0.2), R0);
    const cv::Vec3d T0(20, -10, 300);
    std::vector<cv::Point2d> model, rays;
    for (const auto& v : models.polygon[1]) {
      model.emplace_back(v.x * 30 - 75, v.y * 30 - 75);
      const cv::Vec3d q = R0 * cv::Vec3d(model.back().x, model.back().y, 0) + T0;
      rays.emplace_back(q[0] / q[2], q[1] / q[2]);
    }
    cv::Matx33d R;
    cv::Vec3d T;
    double last = 1e300;
    for (const int iterations : {2, 5, 20, 200}) {
      double residual = -1;
      ASSERT_GT(least_squares_pose(model, rays, iterations, R, T, &residual), 0);
      EXPECT_LE(residual, last * (1 + 1e-12)) << iterations;
      last = residual;
    }
    double residual = -1;
    ASSERT_GT(least_squares_pose(model, rays, 1000, R, T, &residual), 0);
    EXPECT_LT(cv::norm(T - T0), 1e-3) << tilt;
    EXPECT_LT(cv::norm(R - R0), 1e-5) << tilt;
    EXPECT_LT(residual, 1e-9);
  }
}

TEST(ThesisPose, FlatEarthUnderTheCamera) {
  CameraMount down{500, 90, 0};
  cv::Point3d p;
  ASSERT_TRUE(flat_earth_point(down, 0, 0, p));
  EXPECT_NEAR(p.x, 0, 1e-9);
  EXPECT_NEAR(p.y, 0, 1e-9);
  ASSERT_TRUE(flat_earth_point(down, 0.1, 0, p));  // image right: the vehicle's right (-y)
  EXPECT_NEAR(p.y, -50, 1e-9);
  CameraMount ahead{500, 45, 0};
  ASSERT_TRUE(flat_earth_point(ahead, 0, 0, p));
  EXPECT_NEAR(p.x, 500, 1e-9);  // the optical axis meets the floor one height ahead
  EXPECT_FALSE(flat_earth_point(ahead, 0, -1.5, p));  // above the horizon
}

TEST(ThesisOrder, NeighboursAndTheWindowAcrossAMissedCode) {
  // Codes along a line at pitch 10, the one at 5 missed, plus a stray code.
  std::vector<Code> codes;
  for (const int k : {0, 1, 2, 3, 4, 6, 7, 8, 9, 10, 11}) {
    Code c;
    c.image_centroid = {20.0 + 10 * k, 50};
    c.position = {20.0 + 10 * k, 50, 0};
    c.d0 = 10;
    codes.push_back(c);
  }
  Code stray;
  stray.image_centroid = {100, 130};  // far from the line, not nearest the border
  stray.position = {100, 130, 0};
  stray.d0 = 10;
  codes.push_back(stray);
  ThesisOptions o;
  const auto lists = sort_codes(codes, {200, 200}, o);
  ASSERT_EQ(lists.size(), 2u);
  ASSERT_EQ(lists[0].size(), 11u);
  EXPECT_EQ(lists[0].front(), 0);  // nearest the image border
  EXPECT_EQ(codes[5].order, 2);    // second-order: the code at 5 was missed
  EXPECT_EQ(codes[5].gap, 2);
  EXPECT_EQ(codes[4].order, 1);
  // Algorithm V.2: 5 consecutive first-order codes start at 0; 6 only after the gap.
  EXPECT_EQ(window_positioning(codes, lists[0], 5), (std::vector<int>{0, 1, 2, 3, 4}));
  EXPECT_EQ(window_positioning(codes, lists[0], 6), (std::vector<int>{5, 6, 7, 8, 9, 10}));
  EXPECT_TRUE(window_positioning(codes, lists[0], 7).empty());
}

// The whole pipeline on rendered downward views of the loop: fixes at the
// right place, labelled as the thesis'.
TEST(ThesisPipeline, DownwardViewsOfTheLoop) {
  const gen::Layout layout = gen::build_layout(gen::read_path_file(gen::testing::source_dir() + "/examples/loop.json"), gen::GenOptions{});
  const render::Scene scene(layout);
  Camera cam;
  cam.width = 1280;
  cam.height = 720;
  cam.fx = cam.fy = 900;
  cam.cx = 639.5;
  cam.cy = 359.5;
  DecodeOptions opt;
  opt.pipeline = "thesis";
  const Decoder decoder(layout, std::nullopt, opt);
  std::mt19937 rng(11);
  const double L = layout.routes[0].geometry.length_mm();
  std::uniform_real_distribution<double> us(0, L), ul(-4, 4), uy(80, 100);
  int fixes = 0;
  for (int k = 0; k < 10; ++k) {
    const render::TrackPose t{"loop", us(rng), ul(rng), 400, uy(rng), 90, 0};
    render::RenderOptions ro;
    const render::ViewGeometry view(cam, render::camera_pose_from_track(layout, ro.floor, t, "test"), ro.floor);
    const cv::Mat img = render::render_view(scene, view, ro);
    const auto truth = render::view_truth(scene, view, "v");
    const Fix fix = decoder.decode(img);
    if (fix.status != "fix") continue;
    ++fixes;
    EXPECT_EQ(fix.pipeline, "thesis");
    EXPECT_EQ(fix.to_json("x")["pipeline"], "thesis");
    EXPECT_EQ(fix.symbols, layout.order);
    EXPECT_NEAR(fix.s_mm, truth["s_mm"].get<double>(), 2.0);
    std::vector<std::string> stages;
    for (const auto& [name, ms] : fix.stage_ms) stages.push_back(name);
    for (const char* s : {"threshold", "contours", "polygons", "corners", "recognise", "match_vertices", "pose3d", "order", "window"})
      EXPECT_NE(std::find(stages.begin(), stages.end(), s), stages.end()) << s;
  }
  EXPECT_GE(fixes, 7);
}

TEST(ThesisPipeline, OptionsAreChecked) {
  DecodeOptions o;
  o.pipeline = "fast";
  EXPECT_THROW(o.check(), InputError);
  o.pipeline = "thesis";
  o.thesis.pose = "guess";
  EXPECT_THROW(o.check(), InputError);
  o.thesis.pose = "image";
  o.thesis.max_breaks = 0;
  EXPECT_THROW(o.check(), InputError);
}

}  // namespace
}  // namespace guidepath::decode::thesis
