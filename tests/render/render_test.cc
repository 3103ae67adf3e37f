#include "render/render_view.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <opencv2/imgproc.hpp>

#include "common/error.h"
#include "common/json_file.h"
#include "common/templates.h"
#include "render/plan.h"
#include "render/simulate.h"
#include "render/track_pose.h"
#include "render/truth.h"
#include "tests/gen/test_util.h"

namespace guidepath::render {
namespace {

constexpr double kPi = 3.14159265358979323846;

gen::Layout straight_layout() {
  return gen::build_layout(gen::testing::spec_from(R"({"format": "guidepath-paths/1", "routes": [
      {"id": "line", "start": {"x": 0, "y": 0, "heading": 0}, "segments": [{"line": 6000}]}]})"),
                           gen::GenOptions{});
}

Camera pinhole(double f, int w = 1280, int h = 720) {
  Camera c;
  c.width = w;
  c.height = h;
  c.fx = c.fy = f;
  c.cx = (w - 1) / 2.0;
  c.cy = (h - 1) / 2.0;
  return c;
}

// Ink coverage per pixel from the grey levels (paper and ink known).
cv::Mat ink_coverage(const cv::Mat& img, const RenderOptions& o) {
  cv::Mat f;
  img.convertTo(f, CV_64F);
  f = (o.paper_grey - f) / (o.paper_grey - o.ink_grey);
  cv::max(f, 0.0, f);
  cv::min(f, 1.0, f);
  return f;
}

struct Fronto {
  gen::Layout layout = straight_layout();
  Camera cam = pinhole(1000);
  double h = 300;
};

// Fronto-parallel: module = f m / h within 1 %; ink centroids within 0.05 px.
TEST(Render, FrontoParallelScaleAndCentroids) {
  Fronto F;
  const Scene scene(F.layout);
  RenderOptions o;
  o.floor_texture = 0;
  for (double yaw : {0.0, 17.0}) {
    const CameraPose pose = camera_pose_from_track(F.layout, o.floor, TrackPose{"line", 1500.3, 2.1, F.h, yaw, 90, 0}, "test");
    const ViewGeometry view(F.cam, pose, o.floor);
    const cv::Mat img = render_view(scene, view, o);
    const cv::Mat cov = ink_coverage(img, o);
    const GlyphTemplate& t = glyph_template("eh5");
    const double m = F.layout.tape.module_mm, expect_px = F.cam.fx * m / F.h;
    int checked = 0;
    for (int gi : visible_glyphs(scene, view).glyphs) {
      const gen::Glyph& g = scene.glyphs()[static_cast<std::size_t>(gi)];
      // Window: the glyph square plus one module (inside the code band).
      double cu, cv_;
      ASSERT_TRUE(view.pixel_of_floor(g.pose.x_mm, g.pose.y_mm, cu, cv_));
      const int r = static_cast<int>(std::ceil(3.5 * expect_px * 1.5));
      const cv::Rect box(static_cast<int>(cu) - r, static_cast<int>(cv_) - r, 2 * r + 1, 2 * r + 1);
      if ((box & cv::Rect(0, 0, img.cols, img.rows)) != box) continue;
      // Pixels within 3.5 modules (in floor terms) of the centre only.
      double sum = 0, su = 0, sv = 0;
      for (int v = box.y; v < box.y + box.height; ++v)
        for (int u = box.x; u < box.x + box.width; ++u) {
          double hit[3];
          view.floor_at_pixel(u, v, hit);
          const double du = (hit[0] - g.pose.x_mm) * std::cos(g.pose.heading_rad) + (hit[1] - g.pose.y_mm) * std::sin(g.pose.heading_rad);
          const double dv = -(hit[0] - g.pose.x_mm) * std::sin(g.pose.heading_rad) + (hit[1] - g.pose.y_mm) * std::cos(g.pose.heading_rad);
          if (std::abs(du) > 3.5 * m || std::abs(dv) > 3.5 * m) continue;
          const double w = cov.at<double>(v, u);
          sum += w;
          su += w * u;
          sv += w * v;
        }
      // Template ink: count and centroid in glyph coordinates.
      int inked = 0;
      double iu = 0, iv = 0;
      for (int rr = 0; rr < 5; ++rr)
        for (int cc = 0; cc < 5; ++cc)
          if (t.inked(g.bit, rr, cc)) {
            ++inked;
            iu += (cc - 2.0) * m;
            iv += (2.0 - rr) * m;
          }
      iu /= inked;
      iv /= inked;
      const double module_px = std::sqrt(sum / inked);
      EXPECT_NEAR(module_px / expect_px, 1.0, 0.01) << "glyph " << g.index;
      double pu, pv;
      const double ct = std::cos(g.pose.heading_rad), sn = std::sin(g.pose.heading_rad);
      ASSERT_TRUE(view.pixel_of_floor(g.pose.x_mm + iu * ct - iv * sn, g.pose.y_mm + iu * sn + iv * ct, pu, pv));
      EXPECT_NEAR(su / sum, pu, 0.05) << "glyph " << g.index << " yaw " << yaw;
      EXPECT_NEAR(sv / sum, pv, 0.05) << "glyph " << g.index << " yaw " << yaw;
      ++checked;
    }
    EXPECT_GE(checked, 3);
  }
}

// truth.jsonl against an independent computation on a straight route along
// +x: the principal ray d = (cos(yaw) cos(pitch), sin(yaw) cos(pitch), -sin(pitch))
// from C meets z = 0 at C + t d; s = x, lateral = y.
TEST(Simulate, TruthAgreesWithIndependentGeometry) {
  const gen::Layout layout = straight_layout();
  const Scene scene(layout);
  Camera cam = pinhole(900, 320, 180);
  cam.mount = CameraMount{400, 40, 0};
  DriveOptions d;
  d.from_mm = 500;
  d.to_mm = 1500;
  d.speed_mm_s = 2000;
  d.fps = 10;
  d.lateral_wander_mm = 30;
  d.yaw_wander_deg = 4;
  d.rock_pitch_deg = 1.5;
  d.rock_roll_deg = 2;
  RenderOptions o;
  o.supersample = 1;
  const auto dir = gen::testing::scratch("sim");
  const int n = run_simulation(scene, cam, o, d, dir.string(), nullptr);
  ASSERT_EQ(n, 6);
  const auto frames = plan_drive(layout, cam, o.floor, d);
  std::ifstream in(dir / "truth.jsonl");
  std::string line;
  int k = 0;
  while (std::getline(in, line)) {
    const auto j = nlohmann::json::parse(line);
    const TrackPose& t = frames[static_cast<std::size_t>(k)].track;
    const double C[3] = {t.s_mm, t.lateral_mm, t.height_mm};
    const double yaw = t.yaw_deg * kPi / 180, pitch = t.pitch_deg * kPi / 180;
    const double dir_[3] = {std::cos(yaw) * std::cos(pitch), std::sin(yaw) * std::cos(pitch), -std::sin(pitch)};
    const double tt = -C[2] / dir_[2];
    const double x = C[0] + tt * dir_[0], y = C[1] + tt * dir_[1];
    EXPECT_EQ(j["status"], "fix");
    EXPECT_EQ(j["route"], "line");
    EXPECT_NEAR(j["s_mm"].get<double>(), x, 1e-6);
    EXPECT_NEAR(j["lateral_mm"].get<double>(), y, 1e-6);
    EXPECT_NEAR(j["x_mm"].get<double>(), x, 1e-6);
    EXPECT_EQ(j["index"].get<long>(), static_cast<long>(std::floor((x - 12) / 24 + 0.5)));
    EXPECT_NEAR(j["camera"]["s_mm"].get<double>(), C[0], 1e-6);
    EXPECT_NEAR(j["camera"]["lateral_mm"].get<double>(), C[1], 1e-6);
    EXPECT_NEAR(j["camera"]["height_mm"].get<double>(), 400, 1e-9);
    EXPECT_NEAR(j["camera"]["yaw_deg"].get<double>(), t.yaw_deg, 1e-9);
    EXPECT_NEAR(j["camera"]["pitch_deg"].get<double>(), t.pitch_deg, 1e-9);
    EXPECT_NEAR(j["camera"]["roll_deg"].get<double>(), t.roll_deg, 1e-9);
    EXPECT_EQ(j["image"], "frame_00000" + std::to_string(k) + ".png");
    EXPECT_TRUE(std::filesystem::exists(dir / j["image"].get<std::string>()));
    // The track runs up the image (away from the camera): about 90 degrees.
    EXPECT_NEAR(j["track_angle_deg"].get<double>(), 90, 45);
    ++k;
  }
  EXPECT_EQ(k, n);
  std::filesystem::remove_all(dir);
}

// --- degradations: each does what it says, on a measurable property ------

struct DegradeFixture : ::testing::Test {
  gen::Layout layout = straight_layout();
  Scene scene{layout};
  Camera cam = pinhole(1000, 640, 360);
  ViewGeometry view{cam, camera_pose_from_track(layout, FloorShape{}, TrackPose{"line", 1500, 0, 250, 0, 90, 0}, "t"), FloorShape{}};
  RenderOptions base_o() const {
    RenderOptions o;
    o.supersample = 2;
    return o;
  }
  cv::Mat render(const RenderOptions& o, RenderStats* st = nullptr) const {
    cv::Mat f;
    render_view(scene, view, o, st).convertTo(f, CV_64F);
    return f;
  }
  static double max_gradient(const cv::Mat& f) {
    cv::Mat gx, gy, mag;
    cv::Sobel(f, gx, CV_64F, 1, 0);
    cv::Sobel(f, gy, CV_64F, 0, 1);
    cv::magnitude(gx, gy, mag);
    double mx;
    cv::minMaxLoc(mag, nullptr, &mx);
    return mx;
  }
  // A floor patch away from the tape (the tape runs up the middle).
  static cv::Rect floor_patch() { return {20, 20, 120, 120}; }
};

TEST_F(DegradeFixture, BlurAndMotionBlurLowerEdgeContrast) {
  const double g0 = max_gradient(render(base_o()));
  RenderOptions o = base_o();
  o.degrade.blur_sigma_px = 2;
  EXPECT_LT(max_gradient(render(o)), 0.6 * g0);
  o = base_o();
  o.degrade.motion_blur_px = 8;
  o.degrade.motion_blur_deg = 90;  // along the image's y: lowers the y gradient
  auto max_gy = [](const cv::Mat& f) {
    cv::Mat gy;
    cv::Sobel(f, gy, CV_64F, 0, 1);
    double mx;
    cv::minMaxLoc(cv::abs(gy), nullptr, &mx);
    return mx;
  };
  EXPECT_LT(max_gy(render(o)), 0.5 * max_gy(render(base_o())));
}

TEST_F(DegradeFixture, NoiseRaisesVariance) {
  const cv::Mat a = render(base_o());
  RenderOptions o = base_o();
  o.degrade.noise_sigma = 8;
  const cv::Mat b = render(o);
  cv::Scalar mean, sd;
  cv::meanStdDev(b(floor_patch()) - a(floor_patch()), mean, sd);
  EXPECT_NEAR(sd[0], 8, 1.0);
}

TEST_F(DegradeFixture, GainAndGammaChangeBrightness) {
  const double m0 = cv::mean(render(base_o())(floor_patch()))[0];
  RenderOptions o = base_o();
  o.degrade.gain = 1.5;
  EXPECT_NEAR(cv::mean(render(o)(floor_patch()))[0] / m0, 1.5, 0.03);
  o = base_o();
  o.degrade.gamma = 2;
  EXPECT_NEAR(cv::mean(render(o)(floor_patch()))[0], 255 * std::pow(m0 / 255, 2), 3);
}

TEST_F(DegradeFixture, VignettingGradientShadowsAndSpecularShapeTheLight) {
  const cv::Mat a = render(base_o());
  RenderOptions o = base_o();
  o.degrade.vignetting = 0.5;
  cv::Mat b = render(o);
  const cv::Rect corner(0, 0, 40, 40), centre(300, 160, 40, 40);
  EXPECT_LT(cv::mean(b(corner))[0] / cv::mean(a(corner))[0], 0.6);
  EXPECT_GT(cv::mean(b(centre))[0] / cv::mean(a(centre))[0], 0.95);
  o = base_o();
  o.degrade.gradient = 0.4;  // falls towards +x
  b = render(o);
  const cv::Rect left(0, 0, 60, 360), right(580, 0, 60, 360);
  EXPECT_NEAR(cv::mean(b(right))[0] / cv::mean(a(right))[0], 0.6 + 0.4 * 30 / 640.0, 0.03);
  EXPECT_NEAR(cv::mean(b(left))[0] / cv::mean(a(left))[0], 1.0 - 0.4 * 30 / 640.0, 0.03);
  o = base_o();
  o.degrade.shadow_bands = 3;
  o.degrade.shadow_depth = 0.6;
  o.degrade.shadow_width_mm = 20;
  b = render(o);
  cv::Mat ratio = b / (a + 1e-9);
  double lo;
  cv::minMaxLoc(ratio, &lo);
  EXPECT_LT(lo, 0.5);
  o = base_o();
  o.degrade.specular = 80;
  b = render(o);
  double hi;
  cv::minMaxLoc(b - a, nullptr, &hi);
  EXPECT_GT(hi, 60);
}

TEST_F(DegradeFixture, JpegChangesPixelsModestly) {
  const cv::Mat a = render(base_o());
  RenderOptions o = base_o();
  o.degrade.jpeg_quality = 30;
  const double d = cv::mean(cv::abs(render(o) - a))[0];
  EXPECT_GT(d, 0.3);
  EXPECT_LT(d, 10);
}

TEST_F(DegradeFixture, OccluderCoversTheAskedFraction) {
  for (double f : {0.1, 0.3, 0.5}) {
    RenderOptions o = base_o();
    o.degrade.occlusion = f;
    RenderStats st;
    render(o, &st);
    ASSERT_GT(st.tape_pixels, 1000);
    EXPECT_NEAR(st.occluded_tape_pixels / st.tape_pixels, f, 0.02) << f;
  }
}

TEST_F(DegradeFixture, DirtDamageAndWear) {
  const RenderOptions o0 = base_o();
  const cv::Mat a = render(o0);
  RenderOptions o = base_o();
  o.degrade.dirt = 3;
  cv::Mat diff = a - render(o);
  EXPECT_GT(cv::countNonZero(diff > 30), 50);
  // Damage erases about the asked fraction of inked modules.
  const cv::Rect tape(280, 0, 80, 360);  // inside the code band (it runs up the middle)
  const double ink0 = cv::sum(ink_coverage(render_view(scene, view, o0), o0)(tape))[0];
  o = base_o();
  o.degrade.damage = 0.25;
  const double ink1 = cv::sum(ink_coverage(render_view(scene, view, o), o)(tape))[0];
  EXPECT_NEAR(ink1 / ink0, 0.75, 0.08);
  // Wear: the ink is lighter.
  o = base_o();
  o.degrade.wear = 1;
  const cv::Mat w = render(o);
  cv::Mat ink_mask;
  cv::compare(ink_coverage(render_view(scene, view, o0), o0), 0.99, ink_mask, cv::CMP_GT);
  ink_mask(cv::Rect(0, 0, 280, 360)).setTo(0);
  ink_mask(cv::Rect(360, 0, 280, 360)).setTo(0);
  EXPECT_GT(cv::mean(w, ink_mask)[0], cv::mean(a, ink_mask)[0] + 40);
}

// plan: glyphs in view against the geometry. Straight down, image up along
// the track: the view is (H - 1) h / f long, so between floor((L - g) / p)
// and one more whole glyphs are in it.
TEST(Plan, GlyphCountMatchesGeometry) {
  const gen::Layout layout = straight_layout();
  const Scene scene(layout);
  Camera cam = pinhole(1065);
  cam.mount = CameraMount{100, 90, 0};
  const PlanReport rep = plan_camera(scene, cam, FloorShape{}, PlanOptions{});
  const double L = (cam.height - 1) * 100.0 / cam.fx, g = 15, p = 24;
  const int lo = static_cast<int>(std::floor((L - g) / p));
  EXPECT_EQ(rep.min_glyphs, lo);
  EXPECT_EQ(rep.routes[0].max_glyphs, lo + 1);
  EXPECT_NEAR(rep.min_module_px, cam.fx * 3 / 100, 0.05);
  EXPECT_NEAR(rep.min_module_any_px, cam.fx * 3 / 100, 0.05);
  EXPECT_FALSE(rep.sees_n);
  // A forward camera at 400 mm, 40 degrees below the horizontal, sees many more.
  Camera fwd = pinhole(900);
  fwd.mount = CameraMount{400, 40, 0};
  const PlanReport r2 = plan_camera(scene, fwd, FloorShape{}, PlanOptions{});
  EXPECT_GT(r2.min_glyphs, 2 * layout.order);
  EXPECT_TRUE(r2.sees_2n);
  EXPECT_GE(r2.d_k, 2);
  EXPECT_EQ(window_distance(layout, layout.order), 1);
  // The glyphs a fix needs are the decoder's (tests/decode: the decoder
  // agrees): on this 6 m line of order 9, rule (c) over its 250 glyphs
  // (22) rather than 2n (18), and rule (b) (18) and (c) alike where the
  // foreign-tape limit is looser; the module range is for that many.
  EXPECT_EQ(r2.glyphs_in_layout, 250u);
  EXPECT_EQ(r2.foreign_reads, 22);
  EXPECT_EQ(layout.order, 9);
  EXPECT_EQ(r2.wrong_fix_reads, 18);
  EXPECT_EQ(r2.fix_reads, 22);
  EXPECT_GT(r2.foreign_reads_one_error, r2.foreign_reads);
  EXPECT_TRUE(r2.sees_fix);
  EXPECT_FALSE(rep.sees_fix);
  EXPECT_NEAR(r2.module_hi_mm, 3.0 * r2.min_glyphs / 22, 1e-9);
  PlanOptions loose;
  loose.max_foreign_match = 1e-3;
  const PlanReport r3 = plan_camera(scene, fwd, FloorShape{}, loose);
  EXPECT_EQ(r3.foreign_reads, 18);
  EXPECT_EQ(r3.fix_reads, 18);
  const nlohmann::json j = r3.to_json();
  EXPECT_EQ(j.at("glyphs_for_fix").at("needed"), 18);
  EXPECT_EQ(j.at("glyphs_for_fix").at("wrong_fix_bound"), 18);
  EXPECT_EQ(j.at("glyphs_for_fix").at("foreign_tape"), 18);
  loose.max_foreign_match = 1;
  EXPECT_THROW(plan_camera(scene, fwd, FloorShape{}, loose), InputError);
  // The downward camera turned 90 degrees has the frame's long side along
  // the tape: (W - 1) h / f long; the forward camera is not turned.
  EXPECT_EQ(rep.turned_yaw_deg, 90);
  const double Lw = (cam.width - 1) * 100.0 / cam.fx;
  EXPECT_EQ(rep.turned_min_glyphs, static_cast<int>(std::floor((Lw - g) / p)));
  EXPECT_EQ(rep.turned_sees_fix, rep.turned_min_glyphs >= rep.fix_reads);
  EXPECT_TRUE(std::isnan(r2.turned_yaw_deg));
  PlanOptions unturned;
  unturned.try_turned = false;
  EXPECT_TRUE(std::isnan(plan_camera(scene, cam, FloorShape{}, unturned).turned_yaw_deg));
  EXPECT_TRUE(rep.to_json().at("turned").at("yaw_deg") == 90);
}

TEST(Render, RampAndBumpMoveTheImage) {
  const gen::Layout layout = straight_layout();
  const Scene scene(layout);
  Camera cam = pinhole(900, 640, 360);
  RenderOptions flat;
  flat.supersample = 1;
  RenderOptions shaped = flat;
  shaped.floor.bumps.push_back(Bump{1700, 0, 30, 200});
  shaped.floor.ramps.push_back(Ramp{1600, 0, 0, 0.08});
  const TrackPose t{"line", 1400, 0, 400, 0, 40, 0};
  const cv::Mat a = render_view(scene, ViewGeometry(cam, camera_pose_from_track(layout, flat.floor, t, "t"), flat.floor), flat);
  const cv::Mat b = render_view(scene, ViewGeometry(cam, camera_pose_from_track(layout, shaped.floor, t, "t"), shaped.floor), shaped);
  EXPECT_GT(cv::norm(a, b, cv::NORM_L1) / a.total(), 2.0);
  EXPECT_NEAR(shaped.floor.height_at(1700, 0), 30 + 0.08 * 100, 1e-9);
  EXPECT_NEAR(shaped.floor.height_at(1000, 0), 0, 1e-12);
}

}  // namespace
}  // namespace guidepath::render
