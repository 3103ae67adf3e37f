// The default decoder on rendered views: fixes where the acceptance rule
// allows, sub-millimetre positions, and never a wrong fix.
#include "decode/decoder.h"

#include "common/camera.h"
#include "common/error.h"

#include <fstream>
#include <functional>
#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <map>
#include <numbers>
#include <random>

#include "render/plan.h"
#include "render/render_view.h"
#include "render/track_pose.h"
#include "render/truth.h"
#include "tests/blackbox/suite.h"
#include "tests/gen/test_util.h"
#include "common/homography.h"
#include "decode/stages.h"

namespace guidepath::decode {
namespace {

const gen::Layout& loop_layout() {
  static const gen::Layout l = gen::build_layout(gen::read_path_file(gen::testing::source_dir() + "/examples/loop.json"), gen::GenOptions{});
  return l;
}

const gen::Layout& warehouse_layout() {
  static const gen::Layout l = gen::build_layout(gen::read_path_file(gen::testing::source_dir() + "/examples/warehouse.json"), gen::GenOptions{});
  return l;
}

Camera forward_camera() { return read_camera(gen::testing::source_dir() + "/examples/cameras/forward.json"); }

// A condition of tests/blackbox/conditions.json as the suites render it,
// with one frame's degradation seed.
render::RenderOptions suite_condition(const std::string& name, unsigned seed) {
  std::ifstream in(gen::testing::source_dir() + "/tests/blackbox/conditions.json");
  render::RenderOptions o = blackbox::condition(nlohmann::json::parse(in).at("conditions").at(name));
  o.degrade.seed = seed;
  return o;
}

// A black-box suite's frame rendered again from its pose and seed (the
// suite's no_fix dump prints both), with its truth.
struct SuiteFrame {
  cv::Mat image;
  nlohmann::json truth;
};
SuiteFrame rendered_frame(const gen::Layout& layout, const Camera& cam, const render::RenderOptions& ro, const render::TrackPose& pose) {
  const render::Scene scene(layout);
  const render::ViewGeometry view(cam, render::camera_pose_from_track(layout, ro.floor, pose, "t"), ro.floor);
  return {render::render_view(scene, view, ro), render::view_truth(scene, view, "v")};
}
SuiteFrame suite_frame(const gen::Layout& layout, const Camera& cam, const std::string& condition, unsigned seed, const render::TrackPose& pose) {
  return rendered_frame(layout, cam, suite_condition(condition, seed), pose);
}

// A downward camera 400 mm above the loop, its long image side along the tape.
Camera down_camera() {
  Camera c;
  c.width = 1280;
  c.height = 720;
  c.fx = c.fy = 900;
  c.cx = 639.5;
  c.cy = 359.5;
  return c;
}

struct Stats {
  std::map<std::string, int> reasons;
  int frames = 0, fixes = 0, wrong = 0;
  double sum_s2 = 0, sum_l2 = 0;
};

void run_views(const render::RenderOptions& ro, int count, unsigned seed, Stats& st) {
  const gen::Layout& layout = loop_layout();
  const render::Scene scene(layout);
  const Camera cam = down_camera();
  const Decoder decoder(layout, std::nullopt);
  std::mt19937 rng(seed);
  const double L = layout.routes[0].geometry.length_mm();
  std::uniform_real_distribution<double> us(0, L), ul(-4, 4), uy(80, 100);
  for (int k = 0; k < count; ++k) {
    const render::TrackPose t{"loop", us(rng), ul(rng), 400, uy(rng), 90, 0};
    const render::ViewGeometry view(cam, render::camera_pose_from_track(layout, ro.floor, t, "test"), ro.floor);
    render::RenderOptions o = ro;
    o.degrade.seed = seed * 1000 + static_cast<unsigned>(k);
    const cv::Mat img = render::render_view(scene, view, o);
    const auto truth = render::view_truth(scene, view, "v");
    const Fix fix = decoder.decode(img);
    ++st.frames;
    if (fix.status != "fix") {
      ++st.reasons[fix.reason.substr(0, 40)];
      continue;
    }
    ++st.fixes;
    const double ds = fix.s_mm - truth["s_mm"].get<double>();
    const double dl = fix.lateral_mm - truth["lateral_mm"].get<double>();
    // Wrong: another route, a position off by more than half a pitch, or an
    // index that is not the cell of the reported s.
    const auto& r = layout.routes[0];
    const auto cell = r.first_index + static_cast<std::uint64_t>(std::floor((fix.s_mm - r.offset_mm) / layout.tape.pitch_mm() + 0.5));
    if (fix.route != truth["route"] || std::abs(std::fmod(std::abs(ds) + L / 2, L) - L / 2) > layout.tape.pitch_mm() / 2 || fix.index != cell) {
      ++st.wrong;
      ADD_FAILURE() << "wrong fix: index " << fix.index << " s " << fix.s_mm << " truth " << truth.dump();
      continue;
    }
    st.sum_s2 += ds * ds;
    st.sum_l2 += dl * dl;
  }
}

TEST(Decode, CleanDownwardViewsFixAndAreAccurate) {
  render::RenderOptions ro;
  ro.supersample = 2;
  Stats st;
  run_views(ro, 60, 1, st);
  EXPECT_EQ(st.wrong, 0);
  std::string why;
  for (const auto& [r, c] : st.reasons) why += r + " x" + std::to_string(c) + "; ";
  EXPECT_GE(st.fixes, 54) << "read rate " << st.fixes << "/" << st.frames << ": " << why;
  ASSERT_GT(st.fixes, 0);
  EXPECT_LT(std::sqrt(st.sum_s2 / st.fixes), 0.2);
  EXPECT_LT(std::sqrt(st.sum_l2 / st.fixes), 0.2);
}

// DecodeOptions::debug: a picture of each stage, in order, at the frame's
// size, and the same answer as without it. The threshold is dark at the
// detected glyphs' ink and light on the paper beside them; a frame with no
// glyphs still pictures its stages and its reason; the thesis' pipeline
// pictures its own steps.
TEST(Decode, DebugPicturesOfEveryStage) {
  const gen::Layout& layout = loop_layout();
  const render::Scene scene(layout);
  const Camera cam = down_camera();
  const render::ViewGeometry view(cam, render::camera_pose_from_track(layout, {}, render::TrackPose{"loop", 1500, 2, 400, 90, 90, 0}, "t"), {});
  render::RenderOptions ro;
  ro.supersample = 2;
  const cv::Mat img = render::render_view(scene, view, ro);
  DecodeOptions with;
  with.debug = true;
  const Fix plain = Decoder(layout, std::nullopt).decode(img);
  const Fix f = Decoder(layout, std::nullopt, with).decode(img);
  ASSERT_EQ(plain.status, "fix") << plain.reason;
  EXPECT_TRUE(plain.debug_images.empty());
  EXPECT_EQ(f.status, "fix");
  EXPECT_EQ(f.index, plain.index);
  EXPECT_EQ(f.s_mm, plain.s_mm);
  EXPECT_EQ(f.window, plain.window);
  std::vector<std::string> names;
  for (const auto& [name, pic] : f.debug_images) {
    names.push_back(name);
    EXPECT_EQ(pic.size(), img.size()) << name;
    EXPECT_EQ(pic.type(), CV_8UC3) << name;
  }
  EXPECT_EQ(names, (std::vector<std::string>{"threshold", "components", "glyphs", "chains", "fix"}));
  // The threshold: dark at each detected E's spine (its first module
  // column, all ink), light half a module outside the glyph.
  const cv::Mat& thr = f.debug_images.front().second;
  int dark = 0, light = 0, es = 0;
  for (const GlyphRead& g : f.glyphs) {
    if (g.sampled || g.bit != 1 || g.confidence < 0.75) continue;
    ++es;
    const cv::Matx33d H = square_to_quad(g.corners, 5);
    auto at = [&](double u, double v) {
      const cv::Vec3d p = H * cv::Vec3d(u, v, 1);
      return thr.at<cv::Vec3b>(cv::Point(static_cast<int>(std::lround(p[0] / p[2])), static_cast<int>(std::lround(p[1] / p[2]))))[0];
    };
    dark += at(0.5, 2.5) == 0;
    light += at(-0.7, 2.5) == 255;
  }
  ASSERT_GT(es, 5);
  EXPECT_EQ(dark, es);
  EXPECT_EQ(light, es);
  // The floor away from the tape, left out of the threshold as flat, is
  // tinted; with every block thresholded nothing is.
  const auto tinted = [](const cv::Mat& pic) {
    cv::Mat m;
    cv::inRange(pic, cv::Scalar(255, 225, 200), cv::Scalar(255, 225, 200), m);
    return cv::countNonZero(m);
  };
  EXPECT_GT(tinted(thr), static_cast<int>(thr.total() / 4));
  DecodeOptions every_block = with;
  every_block.flat_block_contrast = 0;
  const Fix all_blocks = Decoder(layout, std::nullopt, every_block).decode(img);
  ASSERT_FALSE(all_blocks.debug_images.empty());
  EXPECT_EQ(tinted(all_blocks.debug_images.front().second), 0);
  EXPECT_EQ(all_blocks.s_mm, plain.s_mm);
  // The pictures differ from stage to stage (each draws its own).
  for (std::size_t i = 1; i < f.debug_images.size(); ++i) EXPECT_GT(cv::norm(f.debug_images[i].second, f.debug_images[i - 1].second, cv::NORM_L1), 0) << i;
  // No glyphs: the stages so far and the overlay with the reason.
  const Fix empty = Decoder(layout, std::nullopt, with).decode(cv::Mat(720, 1280, CV_8UC1, cv::Scalar(128)));
  EXPECT_EQ(empty.status, "no_fix");
  ASSERT_FALSE(empty.debug_images.empty());
  EXPECT_EQ(empty.debug_images.back().first, "fix");
  EXPECT_EQ(empty.debug_images.front().first, "threshold");
  // Too small to read: refused before any stage, so no picture.
  const Fix tiny = Decoder(layout, std::nullopt, with).decode(cv::Mat(8, 8, CV_8UC1, cv::Scalar(0)));
  EXPECT_EQ(tiny.status, "no_fix");
  EXPECT_TRUE(tiny.debug_images.empty());
  // The thesis' pipeline: its own first steps, then the same glyphs and
  // chains (its windows) and the overlay; its answer as without them.
  DecodeOptions thesis = with;
  thesis.pipeline = "thesis";
  DecodeOptions thesis_plain;
  thesis_plain.pipeline = "thesis";
  const Fix t = Decoder(layout, std::nullopt, thesis).decode(img);
  const Fix tp = Decoder(layout, std::nullopt, thesis_plain).decode(img);
  EXPECT_EQ(t.status, tp.status);
  EXPECT_EQ(t.s_mm, tp.s_mm);
  names.clear();
  for (const auto& [name, pic] : t.debug_images) {
    names.push_back(name);
    EXPECT_EQ(pic.size(), img.size()) << name;
  }
  EXPECT_EQ(names, (std::vector<std::string>{"threshold", "contours", "polygons", "glyphs", "chains", "fix"}));
  // Its threshold is the valley's: dark on the E spines too.
  const cv::Mat& tthr = t.debug_images.front().second;
  int tdark = 0;
  for (const GlyphRead& g : f.glyphs) {
    if (g.sampled || g.bit != 1 || g.confidence < 0.75) continue;
    const cv::Vec3d p = square_to_quad(g.corners, 5) * cv::Vec3d(0.5, 2.5, 1);
    tdark += tthr.at<cv::Vec3b>(cv::Point(static_cast<int>(std::lround(p[0] / p[2])), static_cast<int>(std::lround(p[1] / p[2]))))[0] == 0;
  }
  EXPECT_EQ(tdark, es);
}

TEST(Decode, ModerateDegradationsNeverGiveAWrongFix) {
  render::RenderOptions ro;
  ro.supersample = 2;
  ro.clutter = true;
  ro.degrade.blur_sigma_px = 1.0;
  ro.degrade.noise_sigma = 5;
  ro.degrade.gradient = 0.3;
  ro.degrade.shadow_bands = 1;
  ro.degrade.jpeg_quality = 70;
  Stats st;
  run_views(ro, 60, 2, st);
  EXPECT_EQ(st.wrong, 0);
  std::string why;
  for (const auto& [r, c] : st.reasons) why += r + " x" + std::to_string(c) + "; ";
  EXPECT_GE(st.fixes, 48) << "read rate " << st.fixes << "/" << st.frames << ": " << why;
}

TEST(Decode, NoFixWithReasons) {
  const Decoder decoder(loop_layout(), std::nullopt);
  EXPECT_EQ(decoder.decode(cv::Mat()).reason.substr(0, 14), "empty or tiny ");
  const Fix big = decoder.decode(cv::Mat(9000, 20, CV_8UC1, cv::Scalar(128)));
  EXPECT_NE(big.reason.find("exceeds the limit"), std::string::npos) << big.reason;
  cv::Mat noise(720, 1280, CV_8UC1);
  cv::randu(noise, 0, 255);
  const Fix n = decoder.decode(noise);
  EXPECT_EQ(n.status, "no_fix");
  EXPECT_FALSE(n.reason.empty());
  // A tape of another sequence: a layout of order 10 read with the loop's (order 9).
  const gen::Layout other = gen::build_layout(gen::read_path_file(gen::testing::source_dir() + "/examples/loop.json"), [] {
    gen::GenOptions o;
    o.order = 10;
    return o;
  }());
  const render::Scene scene(other);
  // 500 mm up: 29 glyphs in view, enough for order 10 under the bound.
  const render::ViewGeometry view(down_camera(), render::camera_pose_from_track(other, {}, render::TrackPose{"loop", 1000, 0, 500, 90, 90, 0}, "t"), {});
  render::RenderOptions ro;
  ro.supersample = 2;
  const Fix f = decoder.decode(render::render_view(scene, view, ro));
  EXPECT_EQ(f.status, "no_fix") << f.to_json("x").dump();
  // The same view read with its own layout fixes.
  const Decoder own(other, std::nullopt);
  EXPECT_EQ(own.decode(render::render_view(scene, view, ro)).status, "fix");
}

// Frames as other programs write them: 16-bit, floating point in 0..1,
// grey with alpha, colour with alpha: the same fix as the 8-bit grey frame;
// five channels: no_fix with the reason.
TEST(Decode, FramesOfOtherDepthsAndChannelsReadAsTheirGrey) {
  const Decoder decoder(loop_layout(), std::nullopt);
  const render::Scene scene(loop_layout());
  const render::ViewGeometry view(down_camera(), render::camera_pose_from_track(loop_layout(), {}, render::TrackPose{"loop", 700, 2, 400, 90, 90, 0}, "t"), {});
  render::RenderOptions ro;
  ro.supersample = 2;
  const cv::Mat grey = render::render_view(scene, view, ro);
  const Fix ref = decoder.decode(grey);
  ASSERT_EQ(ref.status, "fix") << ref.reason;
  cv::Mat u16, f32, grey_alpha, bgra, five;
  grey.convertTo(u16, CV_16U, 257.0);
  grey.convertTo(f32, CV_32F, 1 / 255.0);
  const cv::Mat alpha(grey.size(), CV_8UC1, cv::Scalar(255));
  cv::merge(std::vector<cv::Mat>{grey, alpha}, grey_alpha);
  cv::merge(std::vector<cv::Mat>{grey, grey, grey, alpha}, bgra);
  for (const auto& [what, img] : {std::pair{"16-bit", u16}, {"float", f32}, {"grey and alpha", grey_alpha}, {"BGRA", bgra}}) {
    const Fix f = decoder.decode(img);
    ASSERT_EQ(f.status, "fix") << what << ": " << f.reason;
    EXPECT_EQ(f.index, ref.index) << what;
    EXPECT_NEAR(f.s_mm, ref.s_mm, 0.02) << what;
    EXPECT_NEAR(f.lateral_mm, ref.lateral_mm, 0.02) << what;
  }
  cv::merge(std::vector<cv::Mat>{grey, grey, grey, grey, grey}, five);
  const Fix f5 = decoder.decode(five);
  EXPECT_EQ(f5.status, "no_fix");
  EXPECT_NE(f5.reason.find("5 channels"), std::string::npos) << f5.reason;
}

// Tapes of order 23..32 (SPEC §1), where the period is not scanned: the
// bound comes from the low-weight shifts (low_weight_histogram). With a
// dense polynomial the forward view fixes right, under 1e-9; with the
// SPEC's default for order 24 (x^24+x^4+x^3+x+1, least weight) the
// sequence reads 0^23 1 0^19 around its zero run, so some 40-glyph windows
// of it differ in one glyph and no view is trustworthy: no_fix, distance 1.
TEST(Decode, TapeOfOrder24ReadWithTheLowWeightBound) {
  auto view_of = [](gf2::Poly poly) {
    const gen::Layout o24 = gen::build_layout(gen::read_path_file(gen::testing::source_dir() + "/examples/loop.json"), [&] {
      gen::GenOptions o;
      o.order = 24;
      o.polynomial = poly;
      return o;
    }());
    const render::Scene scene(o24);
    const render::ViewGeometry view(forward_camera(), render::camera_pose_from_track(o24, {}, render::TrackPose{"loop", 1500, 0, 400, 0, 40, 0}, "t"), {});
    render::RenderOptions ro;
    ro.supersample = 2;
    return std::pair{Decoder(o24, std::nullopt).decode(render::render_view(scene, view, ro)), render::view_truth(scene, view, "v")};
  };
  const auto [f, truth] = view_of(0x1027fff);
  ASSERT_EQ(f.status, "fix") << f.reason;
  EXPECT_NEAR(f.s_mm, truth["s_mm"].get<double>(), 1.0);
  EXPECT_LE(f.wrong_fix_bound, 1e-9);
  const auto [g, t2] = view_of(0x100001b);
  EXPECT_EQ(g.status, "no_fix");
  EXPECT_NE(g.reason.find("(distance 1)"), std::string::npos) << g.reason;
}

TEST(Decode, AcceptanceBoundIsComputedOverThePattern) {
  const DecodeOptions o;
  const Decoder decoder(loop_layout(), std::nullopt);
  render::RenderOptions ro;
  ro.supersample = 2;
  const render::Scene scene(loop_layout());
  const render::ViewGeometry view(down_camera(), render::camera_pose_from_track(loop_layout(), {}, render::TrackPose{"loop", 1500, 0, 400, 90, 90, 0}, "t"), {});
  const Fix f = decoder.decode(render::render_view(scene, view, ro));
  ASSERT_EQ(f.status, "fix") << f.reason;
  EXPECT_LE(f.wrong_fix_bound, o.max_wrong_fix);
  EXPECT_GT(f.wrong_fix_bound, 0);
  EXPECT_GE(f.symbols, 20);
}

}  // namespace
}  // namespace guidepath::decode

namespace guidepath::decode {
namespace {

// A 100 x 100 image of one glyph (ink 30 on paper 220) drawn through H
// (module coordinates -> image), area antialiased: each of 8 x 8 samples
// of a pixel inked where it maps into an inked module.
cv::Mat draw_glyph(const GlyphTemplate& t, int bit, const cv::Matx33d& H) {
  const int S = 8, M = t.modules;
  cv::Mat big(100 * S, 100 * S, CV_8U, cv::Scalar(220));
  const cv::Matx33d Hi = H.inv();
  for (int y = 0; y < big.rows; ++y)
    for (int x = 0; x < big.cols; ++x) {
      const cv::Point2d uv = apply_homography(Hi, (x + 0.5) / S - 0.5, (y + 0.5) / S - 0.5);
      const int c = static_cast<int>(std::floor(uv.x)), r = static_cast<int>(std::floor(uv.y));
      if (c >= 0 && r >= 0 && c < M && r < M && t.inked(bit, r, c)) big.at<unsigned char>(y, x) = 30;
    }
  cv::Mat img;
  cv::resize(big, img, cv::Size(100, 100), 0, 0, cv::INTER_AREA);
  return img;
}

// corner_refine.cc: a glyph drawn through a known perspective map (area
// antialiased at 8x8 samples a pixel, then blurred), its corners given 0.5 px
// off as the outline leaves them; refined, they are within 0.2 px of the
// truth and 0.1 px on average, for E and H, sharp and blurred; where the
// sides cannot be found again (paper and ink the wrong way round) the corners
// are left as given.
TEST(CornerRefine, CornersWithinATenthOfAPixelSharpAndBlurred) {
  const GlyphTemplate& t = glyph_template("eh5");
  const int M = t.modules;
  // Module coordinates -> image: about 4 px a module, tilted and foreshortened.
  const std::array<cv::Point2d, 4> truth = {cv::Point2d(40.3, 30.7), cv::Point2d(61.9, 33.2), cv::Point2d(60.1, 47.6), cv::Point2d(37.6, 45.9)};
  const cv::Matx33d H = square_to_quad(truth, M);
  for (int bit = 0; bit < 2; ++bit)
    for (const double blur : {0.0, 0.8}) {
      cv::Mat img = draw_glyph(t, bit, H);
      if (blur > 0) cv::GaussianBlur(img, img, cv::Size(0, 0), blur);
      std::array<cv::Point2d, 4> corners;
      const cv::Point2d off[4] = {{0.4, -0.3}, {-0.4, 0.3}, {0.3, 0.4}, {-0.3, -0.4}};
      for (int k = 0; k < 4; ++k) corners[k] = truth[k] + off[k];
      std::array<cv::Point2d, 4> refined = corners;
      ASSERT_TRUE(refine_corners(img, square_to_quad(corners, M), t, bit, 30, 220, refined)) << "bit " << bit << " blur " << blur;
      double sum = 0;
      for (int k = 0; k < 4; ++k) {
        EXPECT_LT(cv::norm(refined[k] - truth[k]), 0.2) << "bit " << bit << " blur " << blur << " corner " << k;
        sum += cv::norm(refined[k] - truth[k]) / 4;
      }
      EXPECT_LT(sum, 0.1) << "bit " << bit << " blur " << blur;
      // Light glyph on dark paper: no edge rises outwards; corners untouched.
      cv::Mat inverted;
      cv::bitwise_not(img, inverted);
      std::array<cv::Point2d, 4> same = corners;
      EXPECT_FALSE(refine_corners(inverted, square_to_quad(corners, M), t, bit, 30, 220, same));
      for (int k = 0; k < 4; ++k) EXPECT_EQ(same[k], corners[k]);
    }
}

// corner_refine.cc under a motion blur along the tape: the same glyph drawn
// with a linear blur of two modules along its columns. Told the blur, the
// refinement finds the sides across the tape through the modules whose
// ink runs on inwards and the 1-module bars' sides from their middles, and
// every corner comes back within 0.3 px of the truth, for E and H; not
// told, an E's sides are not found again, or its back (its 1-module spine's
// side) half a pixel or more behind.
TEST(CornerRefine, MotionBlurAlongTheTapeLeavesTheCornersInPlace) {
  const GlyphTemplate& t = glyph_template("eh5");
  const int M = t.modules;
  // About 4 px a module, the sides across the tape about square to it.
  const std::array<cv::Point2d, 4> truth = {cv::Point2d(40.3, 30.7), cv::Point2d(61.9, 32.2), cv::Point2d(60.8, 48.6), cv::Point2d(39.2, 47.1)};
  const cv::Matx33d H = square_to_quad(truth, M);
  const double module_px = cv::norm(truth[1] - truth[0]) / M, L = 2 * module_px;
  // The blur: a line of length L along the columns.
  const cv::Point2d dir = (truth[1] - truth[0]) * (1 / cv::norm(truth[1] - truth[0]));
  const cv::Mat kernel = render::motion_blur_kernel(L, std::atan2(dir.y, dir.x) * 180 / std::numbers::pi);
  for (int bit = 0; bit < 2; ++bit) {
    cv::Mat img = draw_glyph(t, bit, H);
    cv::filter2D(img, img, -1, kernel, cv::Point(-1, -1), 0, cv::BORDER_REPLICATE);
    std::array<cv::Point2d, 4> corners;
    const cv::Point2d off[4] = {{0.4, -0.3}, {-0.4, 0.3}, {0.3, 0.4}, {-0.3, -0.4}};
    for (int k = 0; k < 4; ++k) corners[k] = truth[k] + off[k];
    std::array<cv::Point2d, 4> told = corners, untold = corners;
    ASSERT_TRUE(refine_corners(img, square_to_quad(corners, M), t, bit, 30, 220, told, L)) << "bit " << bit;
    for (int k = 0; k < 4; ++k) EXPECT_LT(cv::norm(told[k] - truth[k]), 0.3) << "bit " << bit << " corner " << k;
    if (bit == 1) {
      // Corners 0 and 3 are on the E's back (column 0): moved against the
      // columns, or not found at all.
      const bool found = refine_corners(img, square_to_quad(corners, M), t, bit, 30, 220, untold);
      for (const int k : {0, 3}) EXPECT_TRUE(!found || (untold[k] - truth[k]).dot(dir) < -0.5) << "corner " << k << " without the blur";
    }
  }
}

// pose_refine.cc: points of a narrow strip seen obliquely, exact but for two
// corners 6 px off (a glyph cut by the image border); with their expected
// errors the pose comes back within 0.01 degrees and 0.05 mm, where the
// unweighted least squares is pulled off by them.
TEST(PoseRefine, WeightedPoseIgnoresCornersFarOffTheirExpectedError) {
  const cv::Matx33d K(900, 0, 640, 0, 900, 360, 0, 0, 1);
  const cv::Mat dist = cv::Mat::zeros(1, 5, CV_64F);
  const cv::Vec3d rvec_true(-2.1, 0.05, 0.02), tvec_true(5, 60, 600);
  std::vector<cv::Point3f> floor_pts;
  for (int g = 0; g < 30; ++g)
    for (const auto& [u, v] : {std::pair{-7.5, -7.5}, std::pair{7.5, -7.5}, std::pair{7.5, 7.5}, std::pair{-7.5, 7.5}})
      floor_pts.emplace_back(static_cast<float>(g * 24 + u), static_cast<float>(v), 0.f);
  std::vector<cv::Point2f> image_px;
  cv::projectPoints(floor_pts, rvec_true, tvec_true, K, dist, image_px);
  image_px[0] += cv::Point2f(6, -6);
  image_px[3] += cv::Point2f(6, 6);
  std::vector<double> sigma(floor_pts.size(), 0.15);
  sigma[0] = sigma[1] = sigma[2] = sigma[3] = 4.5;  // as corner_sigma_px gives a clipped glyph
  cv::Vec3d rvec, tvec;
  ASSERT_TRUE(camera_pose_weighted(floor_pts, image_px, sigma, K, dist, rvec, tvec));
  EXPECT_LT(cv::norm(rvec - rvec_true) * 180 / std::numbers::pi, 0.01);
  EXPECT_LT(cv::norm(tvec - tvec_true), 0.05);
  cv::Vec3d r0, t0;
  ASSERT_TRUE(cv::solvePnP(floor_pts, image_px, K, dist, r0, t0, false, cv::SOLVEPNP_IPPE));
  cv::solvePnPRefineLM(floor_pts, image_px, K, dist, r0, t0);
  EXPECT_GT(cv::norm(r0 - rvec_true) * 180 / std::numbers::pi, 0.05);
  // Mismatched inputs: no pose.
  EXPECT_FALSE(camera_pose_weighted(floor_pts, image_px, std::vector<double>(3, 0.15), K, dist, rvec, tvec));
}

// With a calibrated, distorted, tilted camera: the camera's pose relative to
// the track from all glyph corners (planar PnP).
TEST(Decode, CalibratedCameraPose) {
  const gen::Layout& layout = loop_layout();
  const render::Scene scene(layout);
  Camera cam = down_camera();
  cam.fy = 905;
  cam.cx = 645.5;
  cam.cy = 355.5;
  cam.dist = {-0.08, 0.01, 0.0005, -0.0003, 0};
  const Decoder decoder(layout, cam);
  render::RenderOptions ro;
  ro.supersample = 2;
  int fixes = 0;
  for (const auto& t : {render::TrackPose{"loop", 1500.3, -120, 450, 88, 72, 2}, render::TrackPose{"loop", 2200.7, -150, 500, 93, 72, -1.5},
                        render::TrackPose{"loop", 700.2, -100, 420, 90, 75, 0.5}}) {
    const render::ViewGeometry view(cam, render::camera_pose_from_track(layout, {}, t, "t"), {});
    const Fix f = decoder.decode(render::render_view(scene, view, ro));
    const auto truth = render::view_truth(scene, view, "v");
    if (f.status != "fix") continue;
    ++fixes;
    ASSERT_TRUE(f.camera.has_value());
    EXPECT_NEAR(f.s_mm, truth["s_mm"].get<double>(), 0.5);
    EXPECT_NEAR(f.lateral_mm, truth["lateral_mm"].get<double>(), 0.5);
    EXPECT_NEAR(f.camera->s_mm, t.s_mm, 1.0);
    // One straight tape is a narrow strip of points: lateral offset and pitch
    // trade off against each other (measured up to 9 mm and 1.1 degrees).
    EXPECT_NEAR(f.camera->lateral_mm, t.lateral_mm, 15.0);
    EXPECT_NEAR(f.camera->height_mm, t.height_mm, 5.0);
    EXPECT_NEAR(f.camera->yaw_deg, t.yaw_deg, 0.3);
    EXPECT_NEAR(f.camera->pitch_deg, t.pitch_deg, 2.0);
    EXPECT_NEAR(f.camera->roll_deg, t.roll_deg, 0.3);
  }
  EXPECT_GE(fixes, 2);
}

}  // namespace
}  // namespace guidepath::decode

namespace guidepath::decode {
namespace {

// Far off the tape, one strip of glyph corners extrapolates the position:
// the bench measured a 79 mm error at 409 mm lateral before the guard. 110
// mm to the side of a straight tape, the outlines' corners (0.5 px assumed)
// would move the position by 3.4 mm, past a tenth of the 24 mm pitch, and
// the glyphs' corners are refined for a second chance: at 0.25 px 1.6 mm,
// a fix (0.8 mm off). Without that second chance, or where the refined
// corners are assumed as poor as the outline's, no_fix with the reason.
TEST(Decode, PrincipalPointFarOffTheTapeIsGuarded) {
  const gen::Layout& layout = loop_layout();
  const render::Scene scene(layout);
  render::RenderOptions ro;
  ro.supersample = 2;
  // Straight down, yaw 90 (tape along the long side): 20 mm to the side is a
  // fix; 110 mm to the side the tape is still read near the image edge. The
  // homography's path (the nominal pose would hold this point too:
  // Decode.NominalPoseHoldsThePrincipalPointWithoutACameraFile).
  DecodeOptions homography;
  homography.position_from_nominal_pose = false;
  const Decoder decoder(layout, std::nullopt, homography);
  const render::ViewGeometry near(down_camera(), render::camera_pose_from_track(layout, {}, render::TrackPose{"loop", 1500.3, 20, 400, 90, 90, 0}, "t"), {});
  EXPECT_EQ(decoder.decode(render::render_view(scene, near, ro)).status, "fix");
  const render::ViewGeometry far(down_camera(), render::camera_pose_from_track(layout, {}, render::TrackPose{"loop", 1500.3, 110, 400, 90, 90, 0}, "t"), {});
  const cv::Mat img = render::render_view(scene, far, ro);
  const Fix f = decoder.decode(img);
  ASSERT_EQ(f.status, "fix") << f.reason;
  EXPECT_NEAR(f.s_mm, 1500.3, 0.5);
  EXPECT_NEAR(f.lateral_mm, 110, 1.5);
  EXPECT_LE(f.position_bias_mm, DecodeOptions{}.max_position_bias * layout.tape.pitch_mm());
  DecodeOptions outline_only = homography;
  outline_only.refine_when_extrapolated = false;
  DecodeOptions poor_refinement = homography;
  poor_refinement.corner_bias_refined_px = poor_refinement.corner_bias_px;
  for (const DecodeOptions& o : {outline_only, poor_refinement}) {
    const Fix g = Decoder(layout, std::nullopt, o).decode(img);
    EXPECT_EQ(g.status, "no_fix");
    EXPECT_NE(g.reason.find("off the tape read"), std::string::npos) << g.reason;
  }
}

// A downward camera 900 mm up (3 px a module) beside the warehouse's main
// straight: 100 and 140 mm off the tape the free homography's scale across
// the strip rests on the glyphs' width, and the guard refuses it (0.25 px
// on the refined corners would move the point 3.3 mm, more than 0.1 pitch).
// With the camera file the pose holds it (position_from_pose): the scale
// across from the pitch along, right within half a millimetre and
// insensitive to that error. Without the file, or without the pose, no_fix
// as before. 20 mm off, where the homography passes, the position is the
// pose's (pose_position_first) and as accurate; with the pose only as the
// last chance it is the homography's, as without the pose. A camera file
// whose f is 11 % off fits the corners three times worse than the
// homography on a forward view: the homography's position there, as
// without the pose. (Without the file the nominal pose holds these views
// too: Decode.NominalPoseHoldsThePrincipalPointWithoutACameraFile; here
// "without the file" is the homography alone.)
TEST(Decode, PoseHoldsThePrincipalPointBesideAStraightTape) {
  const gen::Layout& layout = warehouse_layout();
  const render::Scene scene(layout);
  Camera cam = down_camera();
  render::RenderOptions ro;
  ro.supersample = 2;
  DecodeOptions no_pose, last_chance, homography;
  no_pose.position_from_pose = false;
  last_chance.pose_position_first = false;
  homography.position_from_nominal_pose = false;
  const Decoder with_pose(layout, cam), without_pose(layout, cam, no_pose), pose_last(layout, cam, last_chance), no_file(layout, std::nullopt, homography);
  for (const double lateral : {100.0, 140.0}) {
    const render::ViewGeometry view(cam, render::camera_pose_from_track(layout, {}, render::TrackPose{"main", 3000, lateral, 900, 90, 90, 0}, "t"), {});
    const auto truth = render::view_truth(scene, view, "v");
    const cv::Mat img = render::render_view(scene, view, ro);
    for (const Decoder* d : {&with_pose, &pose_last}) {
      const Fix f = d->decode(img);
      ASSERT_EQ(f.status, "fix") << lateral << ": " << f.reason;
      EXPECT_EQ(f.route, "main");
      EXPECT_NEAR(f.s_mm, truth["s_mm"].get<double>(), 0.5) << lateral;
      EXPECT_NEAR(f.lateral_mm, truth["lateral_mm"].get<double>(), 0.5) << lateral;
      EXPECT_LT(f.position_bias_mm, 0.1) << lateral;
      ASSERT_TRUE(f.camera.has_value());
    }
    for (const Decoder* d : {&without_pose, &no_file}) {
      const Fix g = d->decode(img);
      EXPECT_EQ(g.status, "no_fix") << lateral;
      EXPECT_NE(g.reason.find("off the tape read"), std::string::npos) << g.reason;
    }
  }
  const render::ViewGeometry near(cam, render::camera_pose_from_track(layout, {}, render::TrackPose{"main", 3000, 20, 900, 90, 90, 0}, "t"), {});
  const auto truth = render::view_truth(scene, near, "v");
  const cv::Mat img = render::render_view(scene, near, ro);
  const Fix a = with_pose.decode(img), b = without_pose.decode(img), c = pose_last.decode(img);
  ASSERT_EQ(a.status, "fix") << a.reason;
  EXPECT_NEAR(a.s_mm, truth["s_mm"].get<double>(), 0.3);
  EXPECT_NEAR(a.lateral_mm, truth["lateral_mm"].get<double>(), 0.3);
  EXPECT_LT(a.position_bias_mm, 0.1);  // the pose's figure
  ASSERT_EQ(b.status, "fix") << b.reason;
  EXPECT_GT(b.position_bias_mm, 0.1);  // the homography's
  EXPECT_EQ(c.s_mm, b.s_mm);
  EXPECT_EQ(c.lateral_mm, b.lateral_mm);
  // Straight down f does not matter to the pose's point; on the forward
  // camera's view it does, and there a wrong f fits the corners worse.
  const Camera fwd = forward_camera();
  const render::ViewGeometry ahead(fwd, render::camera_pose_from_track(layout, {}, render::TrackPose{"main", 3000, 5, fwd.mount->height_mm, 1, fwd.mount->pitch_deg, 0}, "t"), {});
  const cv::Mat fimg = render::render_view(scene, ahead, ro);
  Camera off = fwd;
  off.fx = off.fy = 800;
  const Fix w = Decoder(layout, off).decode(fimg), w0 = Decoder(layout, off, no_pose).decode(fimg);
  ASSERT_EQ(w.status, "fix") << w.reason;
  EXPECT_EQ(w.s_mm, w0.s_mm);
  EXPECT_EQ(w.lateral_mm, w0.lateral_mm);
  const Fix r = Decoder(layout, fwd).decode(fimg), r0 = Decoder(layout, fwd, no_pose).decode(fimg);
  ASSERT_EQ(r.status, "fix") << r.reason;
  EXPECT_NE(r.lateral_mm, r0.lateral_mm);  // the right f: the pose's
  DecodeOptions bad;
  bad.pose_position_max_rms_ratio = 0.5;
  EXPECT_THROW(bad.check(), InputError);
}

// Off a straight strip the position's sensitivity to a systematic corner
// error grows with the distance across it (the fit holds the direction
// across the tape only by the glyphs' width), and is what the guard limits.
TEST(Decode, PositionBiasGrowsOffAStraightStrip) {
  const gen::Layout& layout = loop_layout();
  const render::Scene scene(layout);
  DecodeOptions homography;  // the homography's figure (the nominal pose's is flat: it takes the scale across from the pitch)
  homography.position_from_nominal_pose = false;
  const Decoder decoder(layout, std::nullopt, homography);
  render::RenderOptions ro;
  ro.supersample = 2;
  double last = -1;
  for (const double lateral : {0.0, 30.0, 60.0}) {
    const render::ViewGeometry view(down_camera(), render::camera_pose_from_track(layout, {}, render::TrackPose{"loop", 1500.3, lateral, 400, 90, 90, 0}, "t"), {});
    const Fix f = decoder.decode(render::render_view(scene, view, ro));
    ASSERT_EQ(f.status, "fix") << lateral << ": " << f.reason;
    EXPECT_GT(f.position_bias_mm, last) << lateral;
    EXPECT_GT(f.position_bias_mm, 0.01 * lateral);  // 0.5 px on glyphs 15 mm wide: about 3 % of the distance
    last = f.position_bias_mm;
  }
  EXPECT_LT(last, DecodeOptions{}.max_position_bias * layout.tape.pitch_mm());
}

// A forward camera on a bend looks past the tape's outside: on the
// warehouse's 1 m radius the principal point lies 108 mm off the tape, where
// the curved strip of glyphs in view holds it (position_bias_mm within
// max_position_bias), so it is a fix, and an accurate one.
TEST(Decode, ForwardCameraOnABendLooksOffTheTape) {
  const gen::Layout& layout = warehouse_layout();
  const render::Scene scene(layout);
  const Camera cam = forward_camera();
  const Decoder decoder(layout, std::nullopt);
  render::RenderOptions ro;
  for (const double s : {10200.0, 10800.0}) {
    const render::ViewGeometry view(cam, render::camera_pose_from_track(layout, {}, render::TrackPose{"main", s, 0, 400, 0, 40, 0}, "t"), {});
    const auto truth = render::view_truth(scene, view, "v");
    ASSERT_LT(truth["lateral_mm"].get<double>(), -100);
    const Fix f = decoder.decode(render::render_view(scene, view, ro));
    ASSERT_EQ(f.status, "fix") << s << ": " << f.reason;
    EXPECT_NEAR(f.s_mm, truth["s_mm"].get<double>(), 1.0) << s;
    EXPECT_NEAR(f.lateral_mm, truth["lateral_mm"].get<double>(), 1.0) << s;
  }
}

// Where a branch leaves a route (or at a crossing) one route's glyphs are
// left out: a view whose principal point is nearest that route reads the
// other's glyphs. The fix is given on the nearest route (SPEC
// §4, as the truth), the tape read listed in other_routes; with
// nearest_route off, on the tape read.
TEST(Decode, FixOnTheRouteNearestThePrincipalPointAtABranch) {
  const gen::Layout& layout = warehouse_layout();
  const render::Scene scene(layout);
  const Camera cam = forward_camera();
  render::RenderOptions ro;
  ro.supersample = 2;
  DecodeOptions as_read;
  as_read.nearest_route = false;
  const Decoder nearest(layout, std::nullopt), read(layout, std::nullopt, as_read);
  int moved = 0, fixes = 0;
  // The forward camera along main, its principal point 480 mm ahead near
  // where `branch` leaves main (main's s = 4000 mm) and main's glyphs are
  // left out.
  for (double s = 3480; s <= 3620; s += 20.3) {
    const render::ViewGeometry view(cam, render::camera_pose_from_track(layout, {}, render::TrackPose{"main", s, 10, 400, 3, 40, 0}, "t"), {});
    const auto truth = render::view_truth(scene, view, "v");
    const cv::Mat img = render::render_view(scene, view, ro);
    const Fix a = nearest.decode(img), b = read.decode(img);
    if (a.status != "fix") continue;
    ++fixes;
    ASSERT_EQ(b.status, "fix") << s;
    EXPECT_EQ(a.route, truth["route"].get<std::string>()) << s;
    EXPECT_NEAR(a.s_mm, truth["s_mm"].get<double>(), 1.0) << s;
    EXPECT_NEAR(a.lateral_mm, truth["lateral_mm"].get<double>(), 1.0) << s;
    EXPECT_NEAR(a.x_mm, b.x_mm, 1e-6) << s;  // the same floor point
    if (a.route != b.route) {
      ++moved;
      ASSERT_FALSE(a.other_routes.empty()) << s;
      EXPECT_EQ(a.other_routes.front(), b.route) << s;
    }
  }
  EXPECT_GE(fixes, 5);
  EXPECT_GE(moved, 3);
}

// A forward camera whose view of the tape is cut by a bar across it (a
// cable, a shadow; at a crossing, the glyphs left out under the other tape
// do the same): ten cells hidden, too many for the chain fill, the pieces
// each too short for the acceptance rule. chain_join.cc joins them at the
// predicted cell; without it, no fix.
TEST(Decode, JoinsTheTapeAcrossAGap) {
  const gen::Layout& layout = warehouse_layout();
  const render::Scene scene(layout);
  const Camera cam = forward_camera();
  render::RenderOptions ro;
  ro.supersample = 2;
  // The matching fill reads on across 12 small empty cells
  // (fill_match_max_misses): here it may cross no more than the plain fill.
  DecodeOptions join;
  join.fill_match_max_misses = join.fill_max_misses;
  DecodeOptions no_join = join;
  no_join.join_chains = false;
  const Decoder with(layout, std::nullopt, join), without(layout, std::nullopt, no_join);
  int joined = 0;
  for (const double s : {6400.0, 7300.5, 8100.2}) {
    const render::ViewGeometry view(cam, render::camera_pose_from_track(layout, {}, render::TrackPose{"main", s, -4, 400, 0.5, 40, 0}, "t"), {});
    const auto truth = render::view_truth(scene, view, "v");
    cv::Mat img = render::render_view(scene, view, ro);
    // The visible glyphs from the nearest (lowest in the image) on.
    std::vector<double> rows;
    for (int gi : render::visible_glyphs(scene, view).glyphs) {
      const auto& g = scene.glyphs()[static_cast<std::size_t>(gi)];
      double u, v;
      if (view.pixel_of_floor(g.pose.x_mm, g.pose.y_mm, u, v)) rows.push_back(v);
    }
    std::sort(rows.rbegin(), rows.rend());
    ASSERT_GT(rows.size(), 40u) << s;
    // Glyphs 14 to 23 from the nearest hidden by a dark bar across the image.
    const int y0 = static_cast<int>(std::lround(0.5 * (rows[13] + rows[14]))), y1 = static_cast<int>(std::lround(0.5 * (rows[23] + rows[24])));
    cv::rectangle(img, cv::Point(0, y1), cv::Point(img.cols - 1, y0), cv::Scalar::all(40), cv::FILLED);
    const Fix a = without.decode(img);
    const Fix b = with.decode(img);
    EXPECT_NE(a.status, "fix") << s << ": the pieces alone should be too short";
    if (b.status != "fix") continue;
    ++joined;
    EXPECT_NEAR(b.s_mm, truth["s_mm"].get<double>(), 1.0) << s;
    EXPECT_NEAR(b.lateral_mm, truth["lateral_mm"].get<double>(), 1.0) << s;
    EXPECT_GT(b.symbols, a.symbols) << s;
    EXPECT_LE(b.wrong_fix_bound, 1e-9) << s;
  }
  EXPECT_GE(joined, 2);
}

// The detector's local-mean threshold is OpenCV's adaptive threshold pixel
// for pixel (it replaced it for speed): random frames, a rendered one with
// shadows and noise, odd windows small and large, whole and fractional
// offsets, and frames narrower than the window (the replicated border).
// Its half-resolution image (half_by_area) is OpenCV's area average.
TEST(Detect, MeanThresholdIsOpenCvsAdaptiveThreshold) {
  cv::RNG rng(3);
  std::vector<cv::Mat> frames;
  for (const cv::Size size : {cv::Size(640, 360), cv::Size(33, 17), cv::Size(5, 200)}) {
    cv::Mat m(size, CV_8UC1);
    rng.fill(m, cv::RNG::UNIFORM, 0, 256);
    frames.push_back(m);
  }
  {
    const gen::Layout& layout = loop_layout();
    render::RenderOptions ro;
    ro.supersample = 1;
    ro.clutter = true;
    ro.degrade.noise_sigma = 6;
    ro.degrade.shadow_bands = 2;
    ro.degrade.gradient = 0.4;
    const render::ViewGeometry view(down_camera(), render::camera_pose_from_track(layout, {}, render::TrackPose{"loop", 900.1, 3, 400, 90, 90, 0}, "t"), {});
    frames.push_back(render::render_view(render::Scene(layout), view, ro));
  }
  for (const cv::Mat& f : frames)
    for (int win : {3, 15, 37, 73})
      for (double offset : {0.0, 8.0, 7.5, -3.0}) {
        cv::Mat ours, ref;
        mean_threshold_inv(f, ours, win, offset);
        cv::adaptiveThreshold(f, ref, 255, cv::ADAPTIVE_THRESH_MEAN_C, cv::THRESH_BINARY_INV, win, offset);
        EXPECT_EQ(cv::countNonZero(ours != ref), 0) << f.cols << "x" << f.rows << " win " << win << " offset " << offset;
      }
  // The detector's half-resolution image, the same as OpenCV's area
  // average: on the frames above of even size, and on a view into one (its
  // rows not contiguous).
  for (const cv::Mat& f : frames) {
    const cv::Mat even = f(cv::Rect(0, 0, f.cols / 2 * 2, f.rows / 2 * 2));
    std::vector<cv::Mat> srcs{even};
    if (even.cols >= 8 && even.rows >= 12) srcs.emplace_back(even, cv::Rect(2, 4, even.cols - 6, even.rows - 8));
    for (const cv::Mat& src : srcs) {
      cv::Mat ours, ref;
      half_by_area(src, ours);
      cv::resize(src, ref, cv::Size(src.cols / 2, src.rows / 2), 0, 0, cv::INTER_AREA);
      ASSERT_EQ(ours.size(), ref.size());
      EXPECT_EQ(cv::countNonZero(ours != ref), 0) << src.cols << "x" << src.rows;
      // Written into a replicate-padded frame (the detector's half
      // resolution), and thresholded from it, at its padding and at a
      // smaller window from the inner part of it: the same pixels.
      for (const int pad : {1, 7, 18}) {
        cv::Mat padded, middle, ref_padded;
        half_by_area_padded(src, padded, pad, middle);
        EXPECT_EQ(cv::countNonZero(middle != ref), 0) << src.cols << "x" << src.rows << " pad " << pad;
        cv::copyMakeBorder(ref, ref_padded, pad, pad, pad, pad, cv::BORDER_REPLICATE);
        EXPECT_EQ(cv::countNonZero(padded != ref_padded), 0) << src.cols << "x" << src.rows << " pad " << pad;
        for (const int win : {2 * pad + 1, pad | 1}) {
          const int r = win / 2;
          cv::Mat from_padded, whole;
          mean_threshold_inv_padded(padded(cv::Rect(pad - r, pad - r, middle.cols + 2 * r, middle.rows + 2 * r)), middle, from_padded, win, 8);
          mean_threshold_inv(ref, whole, win, 8);
          EXPECT_EQ(cv::countNonZero(from_padded != whole), 0) << src.cols << "x" << src.rows << " pad " << pad << " win " << win;
        }
      }
    }
  }
}

// contrast_blocks marks the blocks whose grey levels span the limit and
// their eight neighbours, at every place in the grid (the vector path's
// four blocks a step and the rest one at a time, the frame's cut last
// blocks, other block sizes); the masked threshold is the whole threshold
// on each block row's span from its first marked block to its last, and 0
// elsewhere; and the detector reads the same glyphs, corner for corner,
// with the flat blocks left out as without (DecodeOptions::flat_block_contrast),
// on a rendered view and on single glyphs of up to 32 px a module at the
// detection scale.
TEST(Detect, FlatBlocksAreLeftOutOfTheThresholdOnly) {
  for (const cv::Size size : {cv::Size(640, 360), cv::Size(75, 41), cv::Size(5, 9)})
    for (const int block : {8, 5}) {
      const int bw = (size.width + block - 1) / block, bh = (size.height + block - 1) / block;
      for (int trial = 0; trial < 40; ++trial) {
        const int bx = trial * 7 % bw, by = trial * 5 % bh;  // the one block with contrast
        const int x = std::min(size.width - 1, bx * block + trial % block), y = std::min(size.height - 1, by * block + trial * 3 % block);
        for (const int step : {11, 12}) {
          cv::Mat img(size, CV_8UC1, cv::Scalar(128)), active;
          img.at<unsigned char>(y, x) = static_cast<unsigned char>(128 - step);
          contrast_blocks(img, block, 12, active);
          ASSERT_EQ(active.size(), cv::Size(bw, bh));
          for (int j = 0; j < bh; ++j)
            for (int i = 0; i < bw; ++i) {
              const bool expected = step >= 12 && std::abs(j - y / block) <= 1 && std::abs(i - x / block) <= 1;
              ASSERT_EQ(active.at<unsigned char>(j, i) != 0, expected) << size << " block " << block << " at " << x << "," << y << " step " << step << " cell " << i << "," << j;
            }
        }
      }
    }
  // A rendered view with clutter: the masked threshold against the whole one.
  const gen::Layout& layout = loop_layout();
  render::RenderOptions ro;
  ro.clutter = true;
  const render::ViewGeometry view(down_camera(), render::camera_pose_from_track(layout, {}, render::TrackPose{"loop", 900.1, 3, 400, 90, 90, 0}, "t"), {});
  cv::Mat grey = render::render_view(render::Scene(layout), view, ro);
  if (grey.channels() == 3) cv::cvtColor(grey, grey, cv::COLOR_BGR2GRAY);
  cv::Mat active, whole, masked;
  contrast_blocks(grey, 8, 12, active);
  const double share = cv::countNonZero(active) / static_cast<double>(active.total());
  EXPECT_GT(share, 0.02);
  EXPECT_LT(share, 0.9) << "the view should have flat blocks to leave out";
  mean_threshold_inv(grey, whole, 37, 8);
  mean_threshold_inv(grey, masked, 37, 8, &active, 8);
  for (int y = 0; y < grey.rows; ++y) {
    const unsigned char* a = active.ptr<unsigned char>(y / 8);
    int x0 = active.cols, x1 = -1;
    for (int k = 0; k < active.cols; ++k)
      if (a[k]) x0 = std::min(x0, k), x1 = k;
    for (int x = 0; x < grey.cols; ++x) {
      const bool inside = x / 8 >= x0 && x / 8 <= x1;
      ASSERT_EQ(masked.at<unsigned char>(y, x), inside ? whole.at<unsigned char>(y, x) : 0) << x << "," << y;
    }
  }
  const GlyphTemplate& t = glyph_template(layout.tape.template_name);
  DecodeOptions all;
  all.flat_block_contrast = 0;
  auto same_glyphs = [&](const cv::Mat& img, std::size_t at_least, const std::string& what) {
    const auto a = detect_glyphs(img, t, all), b = detect_glyphs(img, t, DecodeOptions{});
    ASSERT_GE(a.size(), at_least) << what;
    ASSERT_EQ(a.size(), b.size()) << what;
    for (std::size_t i = 0; i < a.size(); ++i) {
      EXPECT_EQ(a[i].bit, b[i].bit) << what;
      for (int k = 0; k < 4; ++k) EXPECT_EQ(a[i].corners[k], b[i].corners[k]) << what << ": glyph " << i;
    }
  };
  same_glyphs(grey, 21, "the loop's view");
  // Glyphs of up to 32 px a module at the detection scale (as large as its
  // window reads them) on flat paper, no noise: their strokes' middles lie
  // in blocks with no edge in them or beside them, which each block row's
  // span from the glyph's left outline to its right still covers.
  for (const auto& [size, module_px] : {std::pair{cv::Size(640, 480), 20.0}, {cv::Size(1280, 720), 32.0}, {cv::Size(2560, 1440), 48.0}, {cv::Size(2560, 1440), 64.0}})
      for (int bit = 0; bit < 2; ++bit)
        for (const double angle_deg : {0.0, 30.0}) {
          cv::Mat img(size, CV_8UC1, cv::Scalar(200));
          const cv::Point2d c(size.width / 2 + 0.3, size.height / 2 + 0.6);
          const double an = angle_deg * CV_PI / 180, ca = std::cos(an), sa = std::sin(an);
          for (int r = 0; r < 5; ++r)
            for (int k = 0; k < 5; ++k) {
              if (!t.inked(bit, r, k)) continue;
              std::vector<cv::Point> q;
              for (const auto& [u, v] : {std::pair{k, r}, {k + 1, r}, {k + 1, r + 1}, {k, r + 1}}) {
                const double x = (u - 2.5) * module_px, y = (v - 2.5) * module_px;
                q.emplace_back(cvRound((c.x + ca * x - sa * y) * 16), cvRound((c.y + sa * x + ca * y) * 16));
              }
              cv::fillConvexPoly(img, q, cv::Scalar(40), cv::LINE_AA, 4);
            }
          cv::GaussianBlur(img, img, cv::Size(0, 0), 0.8);
          same_glyphs(img, 1, std::to_string(module_px) + " px a module, bit " + std::to_string(bit) + " at " + std::to_string(angle_deg) + " deg in " +
                                  std::to_string(size.width));
        }
}

// The detector's cheap test (coarse_mismatch, DecodeOptions::coarse_reject)
// passes glyphs of either bit at any rotation and 4-8 px a module (below
// coarse_min_module_px it is not used), blurred and noisy, and refuses dark
// shapes that are no glyph: a filled square, a disk, a checkerboard, a
// thick bar.
TEST(Detect, CoarseTestPassesGlyphsAndRefusesOtherShapes) {
  const GlyphTemplate& t = glyph_template("eh5");
  const DecodeOptions o;
  const int S = 2;
  // One dark shape on light paper, given per module (5 x 5) or as a drawing.
  auto scene = [&](double module_px, double angle_deg, const std::function<bool(int, int)>& inked, bool disk) {
    cv::Mat img(360, 640, CV_8UC1, cv::Scalar(200));
    const cv::Point2d c(320.3, 180.6);
    const double a = angle_deg * CV_PI / 180, ca = std::cos(a), sa = std::sin(a);
    auto at = [&](double u, double v) {  // module coordinates, glyph centre at (2.5, 2.5)
      const double x = (u - 2.5) * module_px, y = (v - 2.5) * module_px;
      return cv::Point2d(c.x + ca * x - sa * y, c.y + sa * x + ca * y);
    };
    if (disk) cv::circle(img, cv::Point(c), static_cast<int>(2.5 * module_px), cv::Scalar(40), cv::FILLED, cv::LINE_AA);
    else
      for (int r = 0; r < 5; ++r)
        for (int k = 0; k < 5; ++k)
          if (inked(r, k)) {
            const std::vector<cv::Point2d> q = {at(k, r), at(k + 1, r), at(k + 1, r + 1), at(k, r + 1)};
            std::vector<cv::Point> qi;
            for (const auto& p : q) qi.emplace_back(cvRound(p.x * 16), cvRound(p.y * 16));
            cv::fillConvexPoly(img, qi, cv::Scalar(40), cv::LINE_AA, 4);
          }
    cv::GaussianBlur(img, img, cv::Size(0, 0), 0.8);
    cv::Mat noise(img.size(), CV_16SC1);
    cv::randn(noise, 0, 4);
    cv::Mat out;
    img.convertTo(out, CV_16SC1);
    out += noise;
    out.convertTo(img, CV_8UC1);
    return img;
  };
  // The component's coarse mismatch, as detect_glyphs finds it.
  auto mismatch = [&](const cv::Mat& grey) {
    cv::Mat small, bin, labels;
    cv::resize(grey, small, cv::Size(grey.cols / S, grey.rows / S), 0, 0, cv::INTER_AREA);
    mean_threshold_inv(small, bin, std::max(15, (std::min(grey.cols, grey.rows) / 10) | 1) / S | 1, o.threshold_offset);
    std::vector<ComponentBox> boxes;
    const int n = label_components(bin, labels, boxes);
    int biggest = 0;
    for (int k = 1; k < n; ++k)
      if (!biggest || boxes[static_cast<std::size_t>(k)].area > boxes[static_cast<std::size_t>(biggest)].area) biggest = k;
    EXPECT_GT(biggest, 0);
    return biggest ? coarse_mismatch(bin, labels, biggest, boxes[static_cast<std::size_t>(biggest)], S, grey, RotatedTemplates(t)) : 1.0;
  };
  for (int bit = 0; bit < 2; ++bit)
    for (double module_px : {o.coarse_min_module_px, 5.0, 8.0})
      for (double angle : {0.0, 17.0, 45.0, 90.0, 163.0, 270.0}) {
        const double m = mismatch(scene(module_px, angle, [&](int r, int k) { return t.inked(bit, r, k); }, false));
        EXPECT_LT(m, 0.5 * o.coarse_reject) << "bit " << bit << " at " << module_px << " px a module, " << angle << " deg";
      }
  for (double angle : {0.0, 30.0}) {
    EXPECT_GT(mismatch(scene(6, angle, [](int, int) { return true; }, false)), o.coarse_reject) << "filled square at " << angle;
    EXPECT_GT(mismatch(scene(6, angle, [](int, int) { return true; }, true)), o.coarse_reject) << "disk";
    EXPECT_GT(mismatch(scene(6, angle, [](int r, int k) { return (r + k) % 2 == 0; }, false)), o.coarse_reject) << "checkerboard at " << angle;
    EXPECT_GT(mismatch(scene(6, angle, [](int r, int) { return r >= 1 && r <= 3; }, false)), o.coarse_reject) << "bar at " << angle;
  }
}

TEST(Decode, ComponentsAreConnectedComponentsLabels) {
  // Random binary images, sparse to dense and odd-sized, and a rendered
  // frame's threshold: the same label on every set pixel as
  // cv::connectedComponents, and each component's box, area, first pixel
  // and holes.
  std::mt19937 rng(11);
  std::vector<cv::Mat> bins;
  for (int density : {3, 20, 45, 60, 85})
    for (int it = 0; it < 40; ++it) {
      const int W = 1 + static_cast<int>(rng() % 90), H = 1 + static_cast<int>(rng() % 60);
      cv::Mat b(H, W, CV_8UC1);
      for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x)
          // Set is any non-zero value: every other image not only 255.
          b.at<unsigned char>(y, x) = static_cast<int>(rng() % 100) < density ? (it % 2 ? static_cast<unsigned char>(1 + rng() % 255) : 255) : 0;
      bins.push_back(b);
    }
  {
    const gen::Layout& layout = loop_layout();
    render::RenderOptions ro;
    ro.clutter = true;
    ro.degrade.noise_sigma = 6;
    const render::ViewGeometry view(down_camera(), render::camera_pose_from_track(layout, {}, render::TrackPose{"loop", 700.3, 2, 400, 90, 90, 0}, "t"), {});
    cv::Mat b;
    mean_threshold_inv(render::render_view(render::Scene(layout), view, ro), b, 37, 8);
    bins.push_back(b);
  }
  for (const cv::Mat& b : bins) {
    cv::Mat ours, ref, stats, centroids;
    std::vector<ComponentBox> boxes;
    const int n = label_components(b, ours, boxes);
    const int n_ref = cv::connectedComponentsWithStats(b, ref, stats, centroids, 8, CV_32S);
    ASSERT_EQ(n, n_ref) << b.cols << "x" << b.rows;
    int differ = 0;
    for (int y = 0; y < b.rows; ++y)
      for (int x = 0; x < b.cols; ++x) differ += b.at<unsigned char>(y, x) && ours.at<int>(y, x) != ref.at<int>(y, x);
    ASSERT_EQ(differ, 0) << b.cols << "x" << b.rows;
    for (int c = 1; c < n; ++c) {
      const ComponentBox& bx = boxes[static_cast<std::size_t>(c)];
      EXPECT_EQ(bx.left, stats.at<int>(c, cv::CC_STAT_LEFT));
      EXPECT_EQ(bx.top, stats.at<int>(c, cv::CC_STAT_TOP));
      EXPECT_EQ(bx.right - bx.left + 1, stats.at<int>(c, cv::CC_STAT_WIDTH));
      EXPECT_EQ(bx.bottom - bx.top + 1, stats.at<int>(c, cv::CC_STAT_HEIGHT));
      EXPECT_EQ(bx.area, stats.at<int>(c, cv::CC_STAT_AREA));
      EXPECT_EQ(ref.at<int>(bx.top, bx.first_x), c);
      for (int x = 0; x < bx.first_x; ++x) EXPECT_NE(ref.at<int>(bx.top, x), c);
    }
    // Holes: the hole borders cv::findContours (RETR_CCOMP) puts under each
    // component's outer border.
    std::vector<std::vector<cv::Point>> contours;
    std::vector<cv::Vec4i> hierarchy;
    cv::findContours(b.clone(), contours, hierarchy, cv::RETR_CCOMP, cv::CHAIN_APPROX_NONE);
    std::vector<int> holes(static_cast<std::size_t>(n), 0);
    for (std::size_t k = 0; k < contours.size(); ++k)
      if (hierarchy[k][3] >= 0) ++holes[static_cast<std::size_t>(ref.at<int>(contours[static_cast<std::size_t>(hierarchy[k][3])].front()))];
    for (int c = 1; c < n; ++c) EXPECT_EQ(boxes[static_cast<std::size_t>(c)].holes, holes[static_cast<std::size_t>(c)]) << "component " << c << " of " << b.cols << "x" << b.rows;
  }
}

TEST(Decode, OuterBorderIsFindContoursBorder) {
  // Random masks, sparse to dense: each blob's border, followed from its
  // first pixel, equals the contour cv::findContours starts there.
  std::mt19937 rng(5);
  int compared = 0;
  for (int density : {20, 40, 55, 70, 90})
    for (int it = 0; it < 400; ++it) {
      const int W = 3 + static_cast<int>(rng() % 24), H = 3 + static_cast<int>(rng() % 24);
      cv::Mat mask(H, W, CV_8UC1);
      for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) mask.at<unsigned char>(y, x) = static_cast<int>(rng() % 100) < density ? 255 : 0;
      std::vector<std::vector<cv::Point>> contours;
      cv::findContours(mask.clone(), contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE, cv::Point(7, -3));
      // The mask alone, as a view framed by clear pixels (read in place),
      // and as a view framed by set ones (copied into a clear frame).
      cv::Mat clear_frame(H + 2, W + 2, CV_8UC1, cv::Scalar(0)), set_frame(H + 2, W + 2, CV_8UC1, cv::Scalar(255));
      mask.copyTo(clear_frame(cv::Rect(1, 1, W, H)));
      mask.copyTo(set_frame(cv::Rect(1, 1, W, H)));
      for (const cv::Mat& m : {mask, clear_frame(cv::Rect(1, 1, W, H)), set_frame(cv::Rect(1, 1, W, H))})
        for (const auto& c : contours) {
          std::vector<cv::Point> ours;
          outer_border(m, c.front() - cv::Point(7, -3), cv::Point(7, -3), ours);
          ASSERT_EQ(ours, c) << W << "x" << H << " density " << density << " blob at " << c.front();
          ++compared;
        }
    }
  EXPECT_GT(compared, 6000);
}

TEST(Decode, HullOfIsConvexHullOfTheContour) {
  // Random blobs (turned rectangles, as glyphs' outlines are, and random
  // masks) and every outer border cv::findContours gives: where the border
  // passes no pixel twice, the hull from the row extremes is cv::convexHull's,
  // vertex for vertex in the same order; where it does, the same vertices.
  std::mt19937 rng(11);
  const auto less = [](const cv::Point& a, const cv::Point& b) { return a.x < b.x || (a.x == b.x && a.y < b.y); };
  int compared = 0, revisiting = 0;
  for (int it = 0; it < 3000; ++it) {
    const int W = 8 + static_cast<int>(rng() % 60), H = 8 + static_cast<int>(rng() % 60);
    cv::Mat mask(H, W, CV_8UC1, cv::Scalar(0));
    if (it % 2 == 0) {
      const cv::RotatedRect rr(cv::Point2f(W / 2.f, H / 2.f), cv::Size2f(2.f + static_cast<float>(rng() % W), 2.f + static_cast<float>(rng() % H)),
                               static_cast<float>(rng() % 360));
      cv::Point2f v[4];
      rr.points(v);
      std::vector<cv::Point> poly;
      for (const auto& q : v) poly.emplace_back(cvRound(q.x), cvRound(q.y));
      cv::fillConvexPoly(mask, poly, 255);
    } else {
      for (int k = 0; k < W * H / 3; ++k) mask.at<unsigned char>(static_cast<int>(rng() % H), static_cast<int>(rng() % W)) = 255;
    }
    std::vector<std::vector<cv::Point>> contours;
    cv::findContours(mask, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);
    for (const auto& c : contours) {
      std::vector<cv::Point> ours, ref;
      hull_of(c, ours);
      cv::convexHull(c, ref);
      auto sorted = c;
      std::sort(sorted.begin(), sorted.end(), less);
      if (std::adjacent_find(sorted.begin(), sorted.end()) == sorted.end()) {
        ASSERT_EQ(ours, ref) << "contour of " << c.size() << " at " << c.front();
        ++compared;
      } else {
        std::sort(ours.begin(), ours.end(), less);
        std::sort(ref.begin(), ref.end(), less);
        ASSERT_EQ(ours, ref) << "contour of " << c.size() << " at " << c.front();
        ++revisiting;
      }
    }
  }
  EXPECT_GT(compared, 20000);
  EXPECT_GT(revisiting, 1000);
}

// Glyphs broken into pieces (a paper-coloured scratch through each of eight
// consecutive glyphs) are no components the detector accepts; the chain fill
// reads them where the chain predicts them, so the window is whole and the
// fix is right. Without the fill, the same frame has no 9-glyph run.
TEST(Decode, ChainFillReadsGlyphsTheDetectorMissed) {
  const gen::Layout& layout = loop_layout();
  const render::Scene scene(layout);
  render::RenderOptions ro;
  ro.supersample = 2;
  const render::ViewGeometry view(down_camera(), render::camera_pose_from_track(layout, {}, render::TrackPose{"loop", 1500.3, 0, 400, 90, 90, 0}, "t"), {});
  cv::Mat img = render::render_view(scene, view, ro);
  const auto truth = render::view_truth(scene, view, "v");
  // Scratches every other glyph: 54 px = one pitch at 2.25 px/mm.
  const double pitch_px = layout.tape.pitch_mm() * 900 / 400;
  for (int k = -6; k <= 6; k += 2) {
    const int x = static_cast<int>(std::lround(639.5 + k * pitch_px));
    cv::line(img, cv::Point(x - 14, 330), cv::Point(x + 14, 390), cv::Scalar(235), 3);
    cv::line(img, cv::Point(x - 14, 390), cv::Point(x + 14, 330), cv::Scalar(235), 3);
  }
  DecodeOptions no_fill;
  no_fill.fill_chains = false;
  const Fix without = Decoder(layout, std::nullopt, no_fill).decode(img);
  EXPECT_EQ(without.status, "no_fix") << "the scratches should defeat the detector alone";
  const Fix with = Decoder(layout, std::nullopt).decode(img);
  ASSERT_EQ(with.status, "fix") << with.reason;
  EXPECT_NEAR(with.s_mm, truth["s_mm"].get<double>(), 0.5);
  int sampled = 0;
  for (const auto& g : with.glyphs) sampled += g.sampled && g.confidence >= DecodeOptions{}.min_confidence;
  EXPECT_GE(sampled, 4);
}

// k glyphs read as printed from `first` on, each with `confidence`, in a
// chain with offsets 0 .. k - 1 (direction unknown).
struct ReadChain {
  std::vector<GlyphRead> glyphs;
  Chain chain;
};
ReadChain read_chain(const gen::Layout& layout, std::uint64_t first, int k, double confidence) {
  ReadChain r;
  const auto bits = layout.sequence().generate_packed(first, static_cast<std::uint64_t>(k));
  r.glyphs.resize(static_cast<std::size_t>(k));
  for (int i = 0; i < k; ++i) {
    r.glyphs[static_cast<std::size_t>(i)].bit = MSequence::packed_bit(bits, static_cast<std::uint64_t>(i));
    r.glyphs[static_cast<std::size_t>(i)].confidence = confidence;
    r.chain.glyph.push_back(i);
    r.chain.offset.push_back(i);
  }
  return r;
}

// can_accept is a necessary condition of match() decided by the chain's
// shape alone (the per-frame budget of chain_join.cc relies on it), and a
// smaller share of the limits needs more glyphs: k glyphs read cleanly at the
// loop's index 100, k from n to past the foreign-tape limit.
TEST(WindowMatcher, CanAcceptAndSharesOfTheLimits) {
  const gen::Layout& layout = loop_layout();
  const WindowMatcher m(layout, DecodeOptions{});
  const auto& route = layout.routes.front();
  double G = 0;
  for (const auto& r : layout.routes) G += static_cast<double>(r.count);
  const int n = layout.order;
  int first_accepted = -1;
  for (int k = n; k <= n + 30; ++k) {
    auto [glyphs, chain] = read_chain(layout, route.first_index + 100, k, 1);
    chain.oriented = true;
    const bool can = m.can_accept(glyphs, chain);
    EXPECT_EQ(can, G * std::pow(0.5, k) <= DecodeOptions{}.max_foreign_match) << k;
    const WindowMatch full = m.match(glyphs, chain, 1.0);
    if (!can) {
      EXPECT_FALSE(full.accepted) << k;
    }
    if (!full.accepted) continue;
    EXPECT_EQ(full.first_index, route.first_index + 100) << k;
    if (first_accepted < 0) {
      first_accepted = k;
      // Half the foreign-tape ratio this k leaves: no longer enough.
      const double ratio = G * std::pow(0.5, k) / DecodeOptions{}.max_foreign_match;
      EXPECT_FALSE(m.match(glyphs, chain, 0.5 * ratio).accepted) << k;
    }
    EXPECT_LE(m.match(glyphs, chain, 1e-3).max_errors, full.max_errors) << k;
  }
  EXPECT_GT(first_accepted, n);
}

// `plan` says how many glyphs a fix needs (render/plan.cc, from
// common/window_profile.h); the decoder must agree: a chain read surely and
// as printed is refused with one glyph fewer and fixed with that many, at
// three places. The loop at order 9 and the warehouse (rule (c), the
// layout's length, decides) and the loop at order 16 (rule (b), the
// sequence's weights, decides).
TEST(WindowMatcher, FewestReadsForAFixAreWhatPlanReports) {
  const render::PlanOptions po;
  const DecodeOptions d;
  EXPECT_EQ(po.max_foreign_match, d.max_foreign_match);
  EXPECT_EQ(po.max_wrong_fix, d.max_wrong_fix);
  EXPECT_EQ(po.sure_glyph_error, d.assumed_sure_glyph_error);
  EXPECT_GE(1.0, d.sure_confidence);
  const gen::Layout o16 = gen::build_layout(gen::read_path_file(gen::testing::source_dir() + "/examples/loop.json"), [] {
    gen::GenOptions o;
    o.order = 16;
    return o;
  }());
  struct Case {
    const gen::Layout* layout;
    bool wrong_fix_decides;
  };
  for (const Case& c : {Case{&loop_layout(), false}, Case{&warehouse_layout(), false}, Case{&o16, true}}) {
    const gen::Layout& layout = *c.layout;
    double G = 0;
    for (const auto& r : layout.routes) G += static_cast<double>(r.count);
    const int b = wrong_fix_min_reads(layout.sequence(), po.sure_glyph_error, po.max_wrong_fix);
    const int f = foreign_min_reads(G, po.max_foreign_match);
    ASSERT_GT(b, layout.order);
    EXPECT_EQ(b > f, c.wrong_fix_decides) << layout.order << ": " << b << " against " << f;
    const int needed = std::max(b, f);
    const WindowMatcher m(layout, d);
    const auto& route = layout.routes.front();
    for (std::uint64_t at : {std::uint64_t{3}, route.count / 2, route.count - static_cast<std::uint64_t>(needed) - 2}) {
      for (int k : {needed - 1, needed}) {
        auto [glyphs, chain] = read_chain(layout, route.first_index + at, k, 1);
        chain.oriented = true;
        const WindowMatch wm = m.match(glyphs, chain, 1.0);
        EXPECT_EQ(wm.accepted, k == needed) << "order " << layout.order << " at " << at << ", " << k << " glyphs";
        if (wm.accepted) {
          EXPECT_EQ(wm.first_index, route.first_index + at);
        }
      }
    }
  }
  // With one misread allowed for, rule (c) asks for more.
  EXPECT_GT(foreign_min_reads(9748, 1e-4, 1), foreign_min_reads(9748, 1e-4));
  EXPECT_EQ(foreign_min_reads(9748, 1e-4), 27);
  EXPECT_EQ(foreign_min_reads(9748, 1e-3), 24);
}

// The exact bound for every E in one pass (bounds_over) is bound_over's
// for each E: a pattern with erasures and glyphs of all three classes.
TEST(WindowMatcher, BoundsForEveryErrorCountInOnePass) {
  const gen::Layout& layout = loop_layout();
  const WindowMatcher m(layout, DecodeOptions{});
  const auto& route = layout.routes.front();
  const int k = 36;
  const auto bits = layout.sequence().generate_packed(route.first_index + 50, k);
  std::vector<GlyphRead> glyphs(k);
  Chain chain;
  for (int i = 0; i < k; ++i) {
    GlyphRead& g = glyphs[static_cast<std::size_t>(i)];
    g.bit = MSequence::packed_bit(bits, static_cast<std::uint64_t>(i));
    g.confidence = i % 7 == 3 ? 0.0 : i % 3 == 0 ? 0.9 : 0.6;  // erasures, sure and ordinary
    g.sampled = i % 5 == 1;                                       // sampled at 0.6: ordinary, at 0.9: sure
    if (i % 11 == 4) g.confidence = 0.3;                           // a weak sampled cell
    if (i % 11 == 4) g.sampled = true;
    chain.glyph.push_back(i);
    chain.offset.push_back(i);
  }
  std::vector<int> sym, cls;
  m.read_pattern(glyphs, chain, sym, cls);
  ASSERT_TRUE(m.scans_period(sym.size()));
  const auto hist = m.weight_histogram(sym, cls);
  ASSERT_FALSE(hist.empty());
  const std::vector<double> all = m.bounds_over(hist, 8);
  ASSERT_EQ(all.size(), 9u);
  for (int e = 0; e <= 8; ++e) {
    const double one = m.bound_over(hist, e);
    EXPECT_NEAR(all[static_cast<std::size_t>(e)], one, 1e-12 * one) << e;
  }
  EXPECT_LT(all[0], all[8]);
}

// weight_histogram counts, over every shift of the period, how many of the
// read glyphs of each of the four classes the sequence has a 1 at there
// (by shift-and-add, the distance between two positions): the same as the
// count taken shift by shift, masked reads included (a 3-class histogram
// once left them out of every distance).
TEST(WindowMatcher, WeightHistogramCountsEveryClass) {
  const gen::Layout& layout = loop_layout();
  const WindowMatcher m(layout, DecodeOptions{});
  const int k = 30;
  std::vector<GlyphRead> glyphs(k);
  Chain chain;
  for (int i = 0; i < k; ++i) {
    GlyphRead& g = glyphs[static_cast<std::size_t>(i)];
    g.bit = i % 2;
    g.confidence = i % 7 == 3 ? 0.0 : i % 3 == 0 ? 0.9 : 0.6;
    if (i % 11 == 4) g.confidence = 0.3;
    g.sampled = i % 11 == 4;
    g.masked = i % 8 == 6 && g.confidence > 0.5;
    chain.glyph.push_back(i);
    chain.offset.push_back(i);
  }
  std::vector<int> sym, cls;
  m.read_pattern(glyphs, chain, sym, cls);
  std::array<int, WindowMatcher::kClasses> per_class{};
  for (int p = 0; p < k; ++p)
    if (sym[static_cast<std::size_t>(p)] >= 0) ++per_class[static_cast<std::size_t>(cls[static_cast<std::size_t>(p)])];
  for (int c = 0; c < WindowMatcher::kClasses; ++c) ASSERT_GT(per_class[static_cast<std::size_t>(c)], 0) << "class " << c;
  const auto hist = m.weight_histogram(sym, cls);
  std::map<std::array<int, WindowMatcher::kClasses>, std::uint64_t> ours(hist.begin(), hist.end()), direct;
  const MSequence seq = layout.sequence();
  const std::uint64_t N = seq.period();
  const auto bits = seq.generate_packed(0, N + static_cast<std::uint64_t>(k));
  for (std::uint64_t i = 0; i < N; ++i) {
    std::array<int, WindowMatcher::kClasses> w{};
    for (int p = 0; p < k; ++p)
      if (sym[static_cast<std::size_t>(p)] >= 0) w[static_cast<std::size_t>(cls[static_cast<std::size_t>(p)])] += MSequence::packed_bit(bits, i + static_cast<std::uint64_t>(p));
    if (WindowMatcher::weight(w) > 0) ++direct[w];
  }
  EXPECT_EQ(ours, direct);
}

// The low-weight shifts found from an information set (orders above 22,
// where the period is not scanned) are exactly the scan's shifts of weight
// W or less, on an order 16 layout (scanned, so both can be computed): for
// read patterns with erasures and all four classes; and the bound from
// them is at least the scan's.
TEST(WindowMatcher, LowWeightShiftsAreTheScansOfThatWeight) {
  for (const int order : {12, 16}) {
    const gen::Layout layout = gen::build_layout(gen::read_path_file(gen::testing::source_dir() + "/examples/loop.json"), [&] {
      gen::GenOptions o;
      o.order = order;
      return o;
    }());
    const WindowMatcher m(layout, DecodeOptions{});
    std::mt19937 rng(static_cast<unsigned>(order));
    for (int trial = 0; trial < 6; ++trial) {
      const int k = 24 + 6 * trial;
      std::vector<GlyphRead> glyphs(static_cast<std::size_t>(k));
      Chain chain;
      std::uniform_real_distribution<double> u(0, 1);
      for (int i = 0; i < k; ++i) {
        GlyphRead& g = glyphs[static_cast<std::size_t>(i)];
        g.bit = static_cast<int>(rng() % 2);
        const double r = u(rng);
        g.confidence = r < 0.1 ? 0.0 : r < 0.2 ? 0.3 : r < 0.4 ? 0.6 : 0.95;
        g.masked = r > 0.97;
        chain.glyph.push_back(i);
        chain.offset.push_back(i);
      }
      std::vector<int> sym, cls;
      m.read_pattern(glyphs, chain, sym, cls);
      const auto lw = m.low_weight_histogram(sym, cls, 1, 1e-9, 2e5);
      ASSERT_GE(lw.W, 2) << order << " " << k;
      std::map<std::array<int, WindowMatcher::kClasses>, std::uint64_t> low(lw.hist.begin(), lw.hist.end()), scanned;
      std::uint64_t above = 0;
      for (const auto& [w, n] : m.weight_histogram(sym, cls)) {
        if (WindowMatcher::weight(w) <= lw.W) scanned[w] = n;
        else above += n;
      }
      EXPECT_EQ(low, scanned) << "order " << order << ", " << k << " cells, W " << lw.W;
      double glyph_count = 0;
      for (const auto& r : layout.routes) glyph_count += static_cast<double>(r.count);
      EXPECT_DOUBLE_EQ(lw.rest, std::min(static_cast<double>(above), glyph_count));
      const auto exact = m.weight_histogram(sym, cls);
      for (int e = 0; e <= 2; ++e) EXPECT_GE(m.low_weight_bound(lw, e), m.bound_over(exact, e) * (1 - 1e-12)) << e;
    }
  }
}

// A chain whose direction is unknown: its wrong-fix bound adds the
// positions read the other way (opposite_direction_bound), which the
// shifts of one direction leave out; a chain of one known direction does
// not need them.
TEST(WindowMatcher, UnknownDirectionCountsPositionsReadTheOtherWay) {
  const gen::Layout& layout = loop_layout();
  const WindowMatcher m(layout, DecodeOptions{});
  const auto& route = layout.routes.front();
  const int k = 40;
  auto [glyphs, chain] = read_chain(layout, route.first_index + 300, k, 0.6);
  chain.oriented = true;
  const WindowMatch known = m.match(glyphs, chain);
  ASSERT_TRUE(known.accepted) << known.reason;
  chain.oriented = false;
  const WindowMatch unknown = m.match(glyphs, chain);
  ASSERT_TRUE(unknown.accepted) << unknown.reason;
  EXPECT_EQ(unknown.first_index, known.first_index);
  EXPECT_FALSE(unknown.reversed);
  std::vector<int> sym, cls;
  m.read_pattern(glyphs, chain, sym, cls);
  const double other = m.opposite_direction_bound(sym, cls, known.first_index, false, unknown.max_errors);
  EXPECT_GT(other, 0);
  EXPECT_NEAR(unknown.bound, std::min(1.0, known.bound + other), 1e-9 * unknown.bound);
  // Brute force over the route, read the other way: the same sum.
  double brute = 0;
  const auto all = layout.sequence().generate_packed(route.first_index, route.count);
  for (std::uint64_t f = 0; f + k <= route.count; ++f) {
    std::array<int, WindowMatcher::kClasses> d{};
    for (int q = 0; q < k; ++q) d[static_cast<std::size_t>(cls[static_cast<std::size_t>(q)])] += MSequence::packed_bit(all, f + static_cast<std::uint64_t>(k - 1 - q)) != sym[static_cast<std::size_t>(q)];
    brute += m.misread_bound(d, unknown.max_errors);
  }
  EXPECT_NEAR(other, brute, 1e-12 * brute);
}

// Erasures scattered so that no n consecutive glyphs are read (every sixth
// glyph doubtful on the order-9 loop): with candidate windows allowed two
// erasures, each filled both ways, the position is found and accepted; with
// none, there is no window at all.
TEST(WindowMatcher, CandidateWindowsWithErasures) {
  const gen::Layout& layout = loop_layout();
  ASSERT_LT(layout.order, 12);
  const auto& route = layout.routes.front();
  const int k = 40;
  auto [glyphs, chain] = read_chain(layout, route.first_index + 200, k, 1);
  chain.oriented = true;
  for (int i = 5; i < k; i += 6) glyphs[static_cast<std::size_t>(i)].confidence = 0;
  DecodeOptions none;
  none.max_window_erasures = 0;
  const WindowMatch without = WindowMatcher(layout, none).match(glyphs, chain);
  EXPECT_FALSE(without.accepted);
  EXPECT_NE(without.reason.find("consecutive glyphs read"), std::string::npos) << without.reason;
  const WindowMatcher m(layout, DecodeOptions{});
  EXPECT_GE(m.disjoint_windows(std::vector<int>(12, 1)), 1);
  const WindowMatch with = m.match(glyphs, chain);
  ASSERT_TRUE(with.accepted) << with.reason;
  EXPECT_EQ(with.first_index, route.first_index + 200);
  EXPECT_EQ(with.errors, 0);
}

// The acceptance rule's misread bound: with one error probability it is
// C(w, w - E) eps^(w - E); with sure glyphs apart, the elementary symmetric
// sum over both classes (checked against a hand count).
TEST(WindowMatcher, MisreadBoundOverTwoClasses) {
  DecodeOptions same;
  same.assumed_weak_glyph_error = same.assumed_sure_glyph_error = same.assumed_glyph_error = 1e-3;
  const WindowMatcher m1(loop_layout(), same);
  using W = std::array<int, WindowMatcher::kClasses>;
  EXPECT_NEAR(m1.misread_bound(W{3, 2, 0}, 1), 5 * 1e-12, 1e-24);  // C(5, 4) eps^4
  EXPECT_NEAR(m1.misread_bound(W{1, 2, 2}, 1), 5 * 1e-12, 1e-24);  // the same, however split
  EXPECT_EQ(m1.misread_bound(W{2, 1, 0}, 3), 1.0);                 // w <= E: no protection
  DecodeOptions two;
  two.assumed_glyph_error = 1e-3;
  two.assumed_sure_glyph_error = 1e-4;
  two.assumed_weak_glyph_error = 3e-3;
  const WindowMatcher m2(loop_layout(), two);
  EXPECT_NEAR(m2.misread_bound(W{0, 4, 0}, 0), 1e-16, 1e-30);
  // m = 3 of (2 ordinary, 2 sure): 2 e0 e1^2 + 2 e0^2 e1.
  EXPECT_NEAR(m2.misread_bound(W{2, 2, 0}, 1), 2e-3 * 1e-8 + 2 * 1e-6 * 1e-4, 1e-22);
  // m = 2 of (1 ordinary, 1 weak): e0 e2.
  EXPECT_NEAR(m2.misread_bound(W{1, 0, 1, 0}, 0), 1e-3 * 3e-3, 1e-18);
  // m = 2 of (1 ordinary, 1 read past a scratch): e0 e3.
  EXPECT_NEAR(m2.misread_bound(W{1, 0, 0, 1}, 0), 1e-3 * DecodeOptions{}.assumed_masked_glyph_error, 1e-18);
}

}  // namespace
}  // namespace guidepath::decode

namespace guidepath::decode {
namespace {

// Without a camera file (issue 6): f and the camera's pose from the glyphs
// where the view has perspective; a camera looking straight down gets its
// fix but no focal length, with the reason.
TEST(SelfCalibration, ObliqueViewsGiveFocalAndPoseStraightDownDoesNot) {
  const gen::Layout& layout = loop_layout();
  const render::Scene scene(layout);
  Camera cam = down_camera();
  const Decoder decoder(layout, std::nullopt);
  render::RenderOptions ro;
  ro.supersample = 2;
  int with = 0;
  for (const auto& t : {render::TrackPose{"loop", 1500.3, -40, 400, 5, 40, 1}, render::TrackPose{"loop", 2200.7, 30, 420, -4, 42, -1.5},
                        render::TrackPose{"loop", 700.2, 5, 380, 0, 45, 0.5}}) {
    const render::ViewGeometry view(cam, render::camera_pose_from_track(layout, {}, t, "t"), {});
    const Fix f = decoder.decode(render::render_view(scene, view, ro));
    if (f.status != "fix" || !f.camera) continue;
    ++with;
    EXPECT_TRUE(f.camera->self_calibrated);
    EXPECT_EQ(f.camera->focal_source, "frame");
    EXPECT_NEAR(f.camera->focal_px, 900, 0.04 * 900);
    EXPECT_GT(f.camera->focal_sigma_px, 0);
    EXPECT_NEAR(f.camera->height_mm, t.height_mm, 0.04 * t.height_mm);
    EXPECT_NEAR(f.camera->pitch_deg, t.pitch_deg, 2.0);
    EXPECT_NEAR(f.camera->yaw_deg, t.yaw_deg, 1.0);
    const auto j = f.to_json("v");
    EXPECT_TRUE(j["camera"]["self_calibrated"].get<bool>());
    // A known f (a running estimate) poses the same frame without estimating it.
    Fix g = f;
    ASSERT_TRUE(decoder.repose(g, 900, 1));
    EXPECT_EQ(g.camera->focal_source, "running");
    EXPECT_NEAR(g.camera->height_mm, t.height_mm, 0.02 * t.height_mm);
  }
  EXPECT_GE(with, 2);
  // Straight down: the floor face on, f unobservable. These five poses were
  // self-calibrated at f = 25,000 to 5,800,000 px "within 2 %" while the
  // covariance's SVD cut off the flat valley in f (log_f_variance).
  for (const double yaw : {80.0, 85.0, 90.0, 95.0, 100.0}) {
    const render::ViewGeometry v(cam, render::camera_pose_from_track(layout, {}, render::TrackPose{"loop", 1500, 3, 400, yaw, 90, 0}, "t"), {});
    const Fix g = decoder.decode(render::render_view(scene, v, ro));
    ASSERT_EQ(g.status, "fix") << g.reason;
    EXPECT_FALSE(g.camera.has_value()) << "yaw " << yaw << ": f " << g.camera->focal_px << " px";
    EXPECT_FALSE(g.self_calibration.empty());
  }
  const render::TrackPose down{"loop", 1200.5, 2, 400, 90, 90, 0};
  const render::ViewGeometry view(cam, render::camera_pose_from_track(layout, {}, down, "t"), {});
  const Fix f = decoder.decode(render::render_view(scene, view, ro));
  ASSERT_EQ(f.status, "fix") << f.reason;
  EXPECT_FALSE(f.camera.has_value());
  EXPECT_FALSE(f.self_calibration.empty());
  const auto j = f.to_json("v");
  EXPECT_FALSE(j.contains("camera"));
  EXPECT_TRUE(j.contains("self_calibration"));
  EXPECT_TRUE(j.contains("s_mm"));
}

// A downward camera with barrel distortion and no camera file: the
// glyphs fit no undistorted pinhole view (2.7-3 px RMS). Before the fit
// gate, self-calibration on the example head camera's views (f 1065 px)
// reported f anywhere from 180 to 1700 px with a sigma under half a pixel. The fix stays; the focal length is refused
// with the reason (with the lens fitted from the tape, DecodeOptions::
// estimate_lens, because the view is face on).
TEST(SelfCalibration, DistortedDownwardViewGivesNoFocal) {
  const gen::Layout& layout = loop_layout();
  const render::Scene scene(layout);
  Camera cam = down_camera();
  cam.dist = {-0.12, 0.03, 0, 0, 0};
  DecodeOptions no_lens;
  no_lens.estimate_lens = false;
  const Decoder decoder(layout, std::nullopt), as_seen(layout, std::nullopt, no_lens);
  render::RenderOptions ro;
  ro.supersample = 2;
  int fixes = 0, misfits = 0, face_on = 0;
  for (double s : {900.4, 1200.5, 1500.3, 1800.9, 2100.1}) {
    for (double yaw : {88.0, 91.5}) {
      const render::ViewGeometry view(cam, render::camera_pose_from_track(layout, {}, render::TrackPose{"loop", s, 1, 400, yaw, 90, 0}, "t"), {});
      const cv::Mat img = render::render_view(scene, view, ro);
      const Fix f = as_seen.decode(img), g = decoder.decode(img);
      if (f.status != "fix" || g.status != "fix") {
        ADD_FAILURE() << f.reason << " / " << g.reason;
        continue;
      }
      ++fixes;
      EXPECT_FALSE(f.camera.has_value()) << "s " << s << ": f " << f.camera->focal_px << " px";
      EXPECT_FALSE(g.camera.has_value()) << "s " << s << ": f " << g.camera->focal_px << " px";
      misfits += f.self_calibration.find("do not fit one pinhole view") != std::string::npos;
      // With the lens fitted from the tape and taken off, the glyphs fit
      // a pinhole, which then sees the floor face on.
      face_on += g.lens_shift > 0 && g.self_calibration.find("face on") != std::string::npos;
    }
  }
  EXPECT_GE(fixes, 8);
  EXPECT_GE(misfits, fixes / 2);  // the others are refused as face on
  EXPECT_GE(face_on, fixes / 2);
}

TEST(SelfCalibration, RunningEstimateCombinesAndRejects) {
  FocalTracker tr;
  EXPECT_TRUE(tr.add(900, 10));
  EXPECT_TRUE(tr.add(910, 10));
  EXPECT_NEAR(tr.f_px(), 905, 1e-9);
  EXPECT_NEAR(tr.sigma_px(), 10 / std::sqrt(2.0), 1e-9);
  EXPECT_FALSE(tr.add(1200, 10));  // 4 sigma away
  EXPECT_EQ(tr.rejected(), 1);
  for (int k = 0; k < 1000; ++k) tr.add(905, 10);
  EXPECT_NEAR(tr.sigma_px(), 0.002 * 905, 1e-9);  // the floor: frames' errors are correlated
  EXPECT_FALSE(tr.add(-1, 1));
}

}  // namespace
}  // namespace guidepath::decode

namespace guidepath::decode {
namespace {

// The closed-form square-to-quad homography equals OpenCV's linear solve.
TEST(Decode, SquareToQuadMatchesGetPerspectiveTransform) {
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> u(-20, 20);
  for (int t = 0; t < 200; ++t) {
    std::array<cv::Point2d, 4> q = {cv::Point2d(100 + u(rng), 100 + u(rng)), cv::Point2d(200 + u(rng), 90 + u(rng)),
                                    cv::Point2d(210 + u(rng), 220 + u(rng)), cv::Point2d(95 + u(rng), 200 + u(rng))};
    if (t == 0) q = {cv::Point2d(0, 0), cv::Point2d(10, 0), cv::Point2d(12, 7), cv::Point2d(2, 7)};  // a parallelogram: affine
    const std::vector<cv::Point2f> canon = {{0, 0}, {5, 0}, {5, 5}, {0, 5}};
    std::vector<cv::Point2f> img;
    for (const auto& p : q) img.emplace_back(p);
    const cv::Matx33d ref = cv::getPerspectiveTransform(canon, img);
    const cv::Matx33d H = square_to_quad(q, 5);
    for (std::size_t k = 0; k < 4; ++k) {  // the corners exactly
      const cv::Vec3d b = H * cv::Vec3d(canon[k].x, canon[k].y, 1);
      EXPECT_NEAR(b[0] / b[2], q[k].x, 1e-9);
      EXPECT_NEAR(b[1] / b[2], q[k].y, 1e-9);
    }
    // Inside, as OpenCV's (whose corners went through floats).
    const cv::Vec3d a = ref * cv::Vec3d(1.3, 3.7, 1), b = H * cv::Vec3d(1.3, 3.7, 1);
    EXPECT_NEAR(a[0] / a[2], b[0] / b[2], 1e-3);
    EXPECT_NEAR(a[1] / a[2], b[1] / b[2], 1e-3);
  }
}

}  // namespace
}  // namespace guidepath::decode
namespace guidepath::decode {
namespace {

// Refined corners err less systematically than the outline's: farther past
// the outside of the warehouse's 1 m bend (the vehicle 30 mm off the tape,
// the principal point 135 mm off it) a fix within 0.5 mm from refined
// corners, whose corner_bias_refined_px moves the position less than
// max_position_bias, where the outline's corner_bias_px would move it
// farther: no_fix with refine_corners off.
// A downward view's glyphs are all one size but those cut by the image
// border: they do not start the corner refinement (it serves a camera pose,
// and f is unobservable there); a forward view's perspective does.
TEST(Decode, ClippedGlyphsDoNotStartTheRefinement) {
  const gen::Layout& layout = loop_layout();
  const Decoder decoder(layout, std::nullopt);
  render::RenderOptions ro;
  const render::ViewGeometry view(down_camera(), render::camera_pose_from_track(layout, {}, render::TrackPose{"loop", 1229.4, 1, 400, 90, 90, 0}, "t"), {});
  const Fix f = decoder.decode(render::render_view(render::Scene(layout), view, ro));
  ASSERT_EQ(f.status, "fix") << f.reason;
  double clipped_px = 1e9, whole_px = 0;
  for (const auto& g : f.glyphs) {
    if (g.sampled) continue;
    if (g.clipped) clipped_px = std::min(clipped_px, g.module_px);
    else whole_px = std::max(whole_px, g.module_px);
  }
  ASSERT_GT(whole_px, 1.25 * clipped_px) << "the view needs a clipped glyph small enough to have started it";
  for (const auto& [stage, ms] : f.stage_ms) EXPECT_NE(stage, "refine_corners");
  const gen::Layout& wh = warehouse_layout();
  const Decoder forward(wh, std::nullopt);
  const render::ViewGeometry fview(forward_camera(), render::camera_pose_from_track(wh, {}, render::TrackPose{"main", 3000, 0, 400, 0, 40, 0}, "t"), {});
  const Fix g = forward.decode(render::render_view(render::Scene(wh), fview, ro));
  ASSERT_EQ(g.status, "fix") << g.reason;
  bool refined = false;
  for (const auto& [stage, ms] : g.stage_ms) refined |= stage == "refine_corners";
  EXPECT_TRUE(refined);
}

TEST(Decode, RefinedCornersHoldAPointFartherOffTheTape) {
  const gen::Layout& layout = warehouse_layout();
  const render::Scene scene(layout);
  const Camera cam = forward_camera();
  DecodeOptions outline;
  outline.refine_corners = false;
  const Decoder refined_decoder(layout, std::nullopt), outline_decoder(layout, std::nullopt, outline);
  render::RenderOptions ro;
  for (const double s : {10900.0, 11100.0}) {
    const render::ViewGeometry view(cam, render::camera_pose_from_track(layout, {}, render::TrackPose{"main", s, -30, 400, 0, 40, 0}, "t"), {});
    const auto truth = render::view_truth(scene, view, "v");
    ASSERT_LT(truth["lateral_mm"].get<double>(), -130);
    const cv::Mat img = render::render_view(scene, view, ro);
    const Fix a = refined_decoder.decode(img);
    ASSERT_EQ(a.status, "fix") << s << ": " << a.reason;
    EXPECT_NEAR(a.s_mm, truth["s_mm"].get<double>(), 0.5) << s;
    EXPECT_NEAR(a.lateral_mm, truth["lateral_mm"].get<double>(), 0.5) << s;
    EXPECT_LE(a.position_bias_mm, DecodeOptions{}.max_position_bias * layout.tape.pitch_mm());
    if (s == 11100.0) {
      const Fix b = outline_decoder.decode(img);
      EXPECT_EQ(b.status, "no_fix") << s;
      EXPECT_NE(b.reason.find("off the tape read: a corner error of 0.50 px"), std::string::npos) << b.reason;
    }
  }
  for (double DecodeOptions::*field : {&DecodeOptions::corner_bias_px, &DecodeOptions::corner_bias_refined_px, &DecodeOptions::max_position_bias}) {
    DecodeOptions bad;
    bad.*field = 0;
    EXPECT_THROW(bad.check(), InputError);
  }
}

}  // namespace
}  // namespace guidepath::decode
namespace guidepath::decode {
namespace {

// recount_gaps (chain_fill.cc): a forward camera's tape in strong
// perspective (modules 5.8 px near, 1.3 px far), two glyphs missed far
// ahead, the gap linked as one missed glyph: everything past it a cell off.
// The near glyphs' homography counts it again, with the near end at either
// end of the chain; a gap counted right is left alone, and so is a chain
// whose far glyph lies 0.4 pitch from the nearest cell.
TEST(ChainFill, RecountGapsFromTheNearSide) {
  const GlyphTemplate& t = glyph_template("eh5");
  const int M = t.modules, P = t.pitch_modules;
  const cv::Matx33d image_from_tape(0, 5.8, 600, -3, 0, 700, 0.004, 0, 1);  // (along, across) modules -> px
  const int last = 32;
  for (const bool near_low : {true, false}) {
    // Glyph at chain offset q: tape cell q (near_low) or last - q, its
    // corners in the chain's frame (column axis towards higher offsets).
    std::vector<GlyphRead> glyphs;
    Chain truth;
    for (int q = 0; q <= last; ++q) {
      const int cell = near_low ? q : last - q;
      if (cell == 25 || cell == 26) continue;  // missed
      GlyphRead g;
      static const double cc[4][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
      for (int c = 0; c < 4; ++c) {
        const double u = near_low ? cell * P + cc[c][0] * M : cell * P + M - cc[c][0] * M;
        const double v = near_low ? cc[c][1] * M : M - cc[c][1] * M;
        g.corners[static_cast<std::size_t>(c)] = apply_homography(image_from_tape, u, v);
      }
      g.centre = apply_homography(image_from_tape, cell * P + M / 2.0, M / 2.0);
      g.module_px = 0.25 * (cv::norm(g.corners[1] - g.corners[0]) + cv::norm(g.corners[2] - g.corners[1]) + cv::norm(g.corners[3] - g.corners[2]) +
                            cv::norm(g.corners[0] - g.corners[3])) / M;
      truth.glyph.push_back(static_cast<int>(glyphs.size()));
      truth.offset.push_back(q);
      glyphs.push_back(g);
    }
    Chain right = truth;
    recount_gaps(glyphs, right, t);
    EXPECT_EQ(right.offset, truth.offset) << near_low;
    // The gap linked one cell short: the far side's offsets one less.
    Chain slipped = truth;
    const int gap_at = near_low ? 24 : last - 27;  // the offset before the gap
    for (std::size_t k = 0; k < slipped.offset.size(); ++k)
      if (near_low ? slipped.offset[k] > gap_at : slipped.offset[k] <= gap_at) slipped.offset[k] += near_low ? -1 : 1;
    const int first = slipped.offset.front();
    for (int& o : slipped.offset) o -= first;
    ASSERT_NE(slipped.offset, truth.offset);
    Chain gone_end = slipped;  // its end glyphs adopted by another chain (-1): the rest recounted alike
    gone_end.glyph.front() = gone_end.glyph.back() = -1;
    recount_gaps(glyphs, slipped, t);
    EXPECT_EQ(slipped.offset, truth.offset) << near_low;
    recount_gaps(glyphs, gone_end, t);
    EXPECT_EQ(gone_end.offset, truth.offset) << near_low;
    // The glyph past the gap half a pitch off any cell: no count is sure.
    std::vector<GlyphRead> moved = glyphs;
    const std::size_t far_k = near_low ? 25 : truth.glyph.size() - 26;  // the first glyph past the gap (chain position)
    ASSERT_EQ(truth.offset[far_k], near_low ? 27 : last - 27) << near_low;
    GlyphRead& g = moved[static_cast<std::size_t>(truth.glyph[far_k])];
    // 0.4 pitch short of tape cell 27, where the gap's far glyph is: nearer
    // cell 27 than 26, but not a third of a pitch from it.
    const cv::Point2d shift = apply_homography(image_from_tape, 26.6 * P + M / 2.0, M / 2.0) - g.centre;
    g.centre += shift;
    for (auto& c : g.corners) c += shift;
    Chain unsure = truth;
    for (std::size_t k = 0; k < unsure.offset.size(); ++k)
      if (near_low ? unsure.offset[k] > gap_at : unsure.offset[k] <= gap_at) unsure.offset[k] += near_low ? -1 : 1;
    const int f2 = unsure.offset.front();
    for (int& o : unsure.offset) o -= f2;
    const Chain before = unsure;
    recount_gaps(moved, unsure, t);
    EXPECT_EQ(unsure.offset, before.offset) << near_low;
  }
}

// The same tape with the two cells right after the nearest glyph missed and
// the gap linked as one: on its near side one glyph, whose four corners fit
// no homography, so only the glyphs past it count the gap (from_far_side);
// without them the slip stays.
TEST(ChainFill, RecountGapsFromTheFarSideWhereTheNearSideHoldsOneGlyph) {
  const GlyphTemplate& t = glyph_template("eh5");
  const int M = t.modules, P = t.pitch_modules;
  const cv::Matx33d image_from_tape(0, 5.8, 600, -3, 0, 700, 0.004, 0, 1);
  std::vector<GlyphRead> glyphs;
  Chain truth;
  for (int cell = 0; cell <= 20; ++cell) {
    if (cell == 1 || cell == 2) continue;  // missed
    GlyphRead g;
    static const double cc[4][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
    for (int c = 0; c < 4; ++c) g.corners[static_cast<std::size_t>(c)] = apply_homography(image_from_tape, cell * P + cc[c][0] * M, cc[c][1] * M);
    g.centre = apply_homography(image_from_tape, cell * P + M / 2.0, M / 2.0);
    g.module_px = cv::norm(g.corners[1] - g.corners[0]) / M;
    truth.glyph.push_back(static_cast<int>(glyphs.size()));
    truth.offset.push_back(cell);
    glyphs.push_back(g);
  }
  Chain slipped = truth;
  for (std::size_t k = 1; k < slipped.offset.size(); ++k) --slipped.offset[k];
  Chain near_only = slipped;
  recount_gaps(glyphs, near_only, t, 10, false);
  EXPECT_EQ(near_only.offset, slipped.offset);
  recount_gaps(glyphs, slipped, t);
  EXPECT_EQ(slipped.offset, truth.offset);
}

}  // namespace
}  // namespace guidepath::decode
namespace guidepath::decode {
namespace {

// fill_chains: a short chain whose frame runs against a longer chain of the
// same tape (a forward view's far piece, its direction unknown) stops where
// it meets the longer chain's glyphs instead of taking them: re-read in its
// frame, the longer chain's E glyphs would be erasures. Here the far piece
// is filled first, the case the longest-first order leaves when the longer
// chain's extension misses it.
TEST(ChainFill, ShortChainRunningAgainstALongerOneStopsAtIt) {
  const gen::Layout& layout = warehouse_layout();
  const render::Scene scene(layout);
  const Camera cam = forward_camera();
  const render::ViewGeometry view(cam, render::camera_pose_from_track(layout, {}, render::TrackPose{"main", 3000, 0, 400, 0, 40, 0}, "t"), {});
  cv::Mat grey = render::render_view(scene, view, render::RenderOptions{});
  if (grey.channels() == 3) cv::cvtColor(grey, grey, cv::COLOR_BGR2GRAY);
  const DecodeOptions o;
  const GlyphTemplate& t = glyph_template(layout.tape.template_name);
  std::vector<GlyphRead> glyphs = detect_glyphs(grey, t, o);
  std::vector<Chain> chains = chain_glyphs(glyphs, t);
  ASSERT_FALSE(chains.empty());
  const Chain whole = chains.front();
  ASSERT_GE(whole.glyph.size(), 15u);
  // Near piece: the larger glyphs, two thirds of the chain; far piece: the
  // rest, turned round (its corners and offsets reversed, as chain_glyphs
  // leaves a chain whose direction it could not tell).
  const bool near_low = glyphs[static_cast<std::size_t>(whole.glyph.front())].module_px > glyphs[static_cast<std::size_t>(whole.glyph.back())].module_px;
  const std::size_t n = whole.glyph.size(), cut = near_low ? 2 * n / 3 : n / 3;
  Chain near_piece, far_piece;
  for (std::size_t k = 0; k < n; ++k) {
    const bool near = near_low ? k < cut : k >= cut;
    Chain& c = near ? near_piece : far_piece;
    c.glyph.push_back(whole.glyph[k]);
    c.offset.push_back(whole.offset[k]);
  }
  near_piece.oriented = true;
  for (int g : far_piece.glyph) {
    auto& c = glyphs[static_cast<std::size_t>(g)].corners;
    std::rotate(c.begin(), c.begin() + 2, c.end());
    glyphs[static_cast<std::size_t>(g)].directed = false;
  }
  std::reverse(far_piece.glyph.begin(), far_piece.glyph.end());
  const int far_last = far_piece.offset.back();
  std::reverse(far_piece.offset.begin(), far_piece.offset.end());
  for (int& off : far_piece.offset) off = far_last - off;
  const int near_first = near_piece.offset.front();
  for (int& off : near_piece.offset) off -= near_first;
  int near_e = 0;
  for (int g : near_piece.glyph) near_e += glyphs[static_cast<std::size_t>(g)].bit == 1 && glyphs[static_cast<std::size_t>(g)].confidence >= o.min_confidence;
  ASSERT_GE(near_e, 3);
  const std::vector<int> near_glyphs = near_piece.glyph;
  std::vector<Chain> pieces = {far_piece, near_piece};  // the far piece filled first
  fill_chains(grey, glyphs, pieces, t, o);
  ASSERT_GE(pieces.size(), 2u);
  // The near piece, now first (longest), holds all its glyphs, E glyphs read.
  const Chain& kept = pieces.front();
  for (int g : near_glyphs) EXPECT_NE(std::find(kept.glyph.begin(), kept.glyph.end(), g), kept.glyph.end()) << "glyph " << g;
  int kept_e = 0;
  for (int g : kept.glyph) kept_e += glyphs[static_cast<std::size_t>(g)].bit == 1 && glyphs[static_cast<std::size_t>(g)].confidence >= o.min_confidence;
  EXPECT_GE(kept_e, near_e);
}

}  // namespace
}  // namespace guidepath::decode
namespace guidepath::decode {
namespace {

// fill_chains past a chain's far end: a forward view under the black-box
// suite's moderate conditions (forward/warehouse/moderate, frame 33), where
// the chain's four far glyphs, one outlined a fifth too small (1.9 px
// modules among 2.4), fit a horizon just past the end: the next cell maps
// behind the camera. The longer baseline (fill_extrapolate_glyphs) predicts
// it instead and the chain reads on, 23 glyphs to 31: enough to tell the
// tape from a foreign one, and a fix.
TEST(ChainFill, ReadsOnWhereTheFarGlyphsFitAHorizonPastTheEnd) {
  const gen::Layout& layout = warehouse_layout();
  const auto [img, truth] =
      suite_frame(layout, forward_camera(), "moderate", 3046796746u, {"main", 2494.9231015054993, 0.83046496884302456, 400, 2.7565076248813076, 40, 0});
  const Fix f = Decoder(layout, std::nullopt).decode(img);
  ASSERT_EQ(f.status, "fix") << f.reason;
  EXPECT_NEAR(f.s_mm, truth["s_mm"].get<double>(), 1.0);
  EXPECT_GE(f.symbols, 30);
}

}  // namespace
}  // namespace guidepath::decode
namespace guidepath::decode {
namespace {

// One glyph cell drawn at px modules (4x supersampled, then blurred 0.8 px
// like the suites' moderate condition): paper 200, ink 50, the cell's
// top-left corner at pixel edge (16, 16). Scratches lift the ink: each a
// segment (c0, r0) -> (c1, r1) in module coordinates, w modules wide,
// painted paper. turned: the glyph drawn turned by 180 degrees. An
// occluder of grey occluder[2] covers module columns occluder[0] to
// occluder[1] and beyond the cell there.
cv::Mat draw_cell(const GlyphTemplate& t, int bit, bool turned, double px, const std::vector<std::array<double, 5>>& scratches,
                  std::array<cv::Point2d, 4>& q, const std::array<double, 3>& occluder = {0, 0, 0}) {
  const int S = 4, M = t.modules;
  const int side = static_cast<int>(std::ceil(M * px)) + 32;
  cv::Mat big(side * S, side * S, CV_8UC1, cv::Scalar(200));
  for (int r = 0; r < M; ++r)
    for (int c = 0; c < M; ++c)
      if (turned ? t.inked(bit, M - 1 - r, M - 1 - c) : t.inked(bit, r, c))
        cv::rectangle(big, cv::Rect2d((16 + c * px) * S, (16 + r * px) * S, px * S, px * S), cv::Scalar(50), cv::FILLED);
  for (const auto& s : scratches)
    cv::line(big, cv::Point2d((16 + s[0] * px) * S, (16 + s[1] * px) * S), cv::Point2d((16 + s[2] * px) * S, (16 + s[3] * px) * S), cv::Scalar(200),
             static_cast<int>(std::lround(s[4] * px * S)));
  if (occluder[1] > occluder[0])
    cv::rectangle(big, cv::Rect2d((16 + occluder[0] * px) * S, 0, (occluder[1] - occluder[0]) * px * S, side * S), cv::Scalar(occluder[2]), cv::FILLED);
  cv::Mat img;
  cv::resize(big, img, cv::Size(side, side), 0, 0, cv::INTER_AREA);
  cv::GaussianBlur(img, img, cv::Size(), 0.8);
  // Pixel centres are integer coordinates: the edge at 16 is 15.5.
  const double a = 15.5, b = 15.5 + M * px;
  q = {cv::Point2d(a, a), cv::Point2d(b, a), cv::Point2d(b, b), cv::Point2d(a, b)};
  return img;
}

// A straight code band of 40 glyphs, 3 px a module, across a 1920x1080
// frame of the floor's grey: the band (glyph plus two modules each side) in
// the paper's, the glyphs' modules in the ink's, blurred a little.
struct NarrowBand {
  static constexpr int px = 3, pitch = 8 * px, x0 = 300, y0 = 520, count = 40;
  cv::Mat img;
  std::vector<int> bits;
  NarrowBand(const GlyphTemplate& t, int floor, int paper, int ink) : img(1080, 1920, CV_8UC1, cv::Scalar(floor)) {
    img(cv::Rect(x0 - px, y0 - 2 * px, count * pitch + px, 9 * px)).setTo(paper);
    for (int k = 0; k < count; ++k) {
      const int bit = (k * 7 / 3) % 2;
      bits.push_back(bit);
      for (int r = 0; r < t.modules; ++r)
        for (int c = 0; c < t.modules; ++c)
          if (t.inked(bit, r, c)) img(cv::Rect(x0 + k * pitch + c * px, y0 + r * px, px, px)).setTo(ink);
    }
  }
  void blur() { cv::GaussianBlur(img, img, {0, 0}, 0.6); }
  // All but two of the glyphs found, each where it is printed, with its bit.
  void expect_read(const std::vector<GlyphRead>& g) const {
    ASSERT_GE(g.size(), static_cast<std::size_t>(count - 2));
    for (const GlyphRead& r : g) {
      const int k = static_cast<int>(std::lround((r.centre.x - x0 - 2.5 * px) / pitch));
      ASSERT_TRUE(k >= 0 && k < count) << r.centre;
      EXPECT_EQ(r.bit, bits[static_cast<std::size_t>(k)]) << "glyph " << k;
      EXPECT_NEAR(r.centre.y, y0 + 2.5 * px - 0.5, 1.0);  // pixel centres at integers: rows y0 .. y0 + 5 px - 1
      EXPECT_NEAR(r.module_px, px, 0.3);
    }
  }
  // Read with the default options where a window of 12 is wanted, and
  // neither without that nor with both remedies for a frame short of
  // glyphs off (split_dark_regions, retry_window_scale).
  void expect_read_only_by(const GlyphTemplate& t, const char* remedy) const {
    SCOPED_TRACE(remedy);
    EXPECT_LT(detect_glyphs(img, t, DecodeOptions{}).size(), 3u) << "the wide window reads this band: the test no longer tests the " << remedy;
    expect_read(detect_glyphs(img, t, DecodeOptions{}, 12));
    DecodeOptions off;
    off.split_dark_regions = false;
    off.retry_window_scale = 0;
    EXPECT_LT(detect_glyphs(img, t, off, 12).size(), 3u);
  }
};

// A grey tape on a white floor: the local mean is mostly the floor's, the
// band's paper falls below it with the glyphs, and the band is one dark
// region. Split at its own grey level (split_region) it gives the glyphs,
// read right; detect_glyphs splits only where fewer glyphs than min_glyphs
// were found, and a region of one grey level (an occluder) is left whole.
TEST(Decode, ADarkCodeBandIsSplitAtItsOwnGreyLevel) {
  const GlyphTemplate& t = glyph_template("eh5");
  NarrowBand band(t, 250, 190, 40);
  band.img(cv::Rect(200, 100, 300, 200)).setTo(120);  // an occluder: one grey level
  band.blur();
  band.expect_read_only_by(t, "split");
  DecodeOptions split_only;  // the smaller window alone reads 26 of the 40: the quiet zone's paper by the white floor goes dark with the glyphs
  split_only.retry_window_scale = 0;
  band.expect_read(detect_glyphs(band.img, t, split_only, 12));
  DecodeOptions bad;
  bad.split_min_contrast = 0;
  EXPECT_THROW(bad.check(), InputError);
}

// A white tape printed in grey ink on a black floor: the wide window's mean
// is mostly the floor's and falls below the ink, so no glyph thresholds at
// all (nothing to split). detect_glyphs tries again with a window a third
// as wide where fewer glyphs than min_glyphs were found, and reads them
// right; not where retry_window_scale is 0.
TEST(Decode, GreyInkOnABlackFloorIsReadWithASmallerWindow) {
  const GlyphTemplate& t = glyph_template("eh5");
  struct Greys {
    int floor, paper, ink;
  };
  for (const Greys& grey : {Greys{8, 225, 80}, Greys{30, 200, 90}}) {
    SCOPED_TRACE("floor " + std::to_string(grey.floor));
    NarrowBand band(t, grey.floor, grey.paper, grey.ink);
    band.blur();
    band.expect_read_only_by(t, "smaller window");
  }
  DecodeOptions bad;
  bad.retry_window_scale = 1;
  EXPECT_THROW(bad.check(), InputError);
}

// detect_glyphs drops a component with more holes than max_component_holes
// (a sponge of noisy dark floor, not a glyph): the same glyph with light
// specks in its ink, each a hole away from the module centres, is read with
// a few and dropped with many.
TEST(Decode, AComponentWithManyHolesIsNoGlyph) {
  const GlyphTemplate& t = glyph_template("eh5");
  const int M = t.modules;
  const double px = 12;
  for (const int bit : {0, 1}) {
    std::array<cv::Point2d, 4> q;
    const cv::Mat clean = draw_cell(t, bit, false, px, {}, q);
    auto with_holes = [&](int holes) {
      // On a larger sheet: a component over half the image is no glyph either.
      cv::Mat img;
      cv::copyMakeBorder(clean, img, 0, 100, 0, 100, cv::BORDER_CONSTANT, cv::Scalar(200));
      int made = 0;
      for (int r = 0; r < M && made < holes; ++r)
        for (int c = 0; c < M && made < holes; ++c)
          if (t.inked(bit, r, c)) {
            const int x = static_cast<int>(16 + c * px + 3), y = static_cast<int>(16 + r * px + 3);
            img(cv::Rect(x, y, 2, 2)).setTo(200);
            ++made;
          }
      EXPECT_EQ(made, holes);
      return img;
    };
    DecodeOptions o;
    for (const int holes : {0, 3, o.max_component_holes}) {
      const auto g = detect_glyphs(with_holes(holes), t, o);
      ASSERT_EQ(g.size(), 1u) << "bit " << bit << ", " << holes << " holes";
      EXPECT_EQ(g[0].bit, bit);
    }
    const cv::Mat sponge = with_holes(o.max_component_holes + 1);
    EXPECT_TRUE(detect_glyphs(sponge, t, o).empty()) << "bit " << bit;
    o.max_component_holes = 100;
    const auto g = detect_glyphs(sponge, t, o);
    ASSERT_EQ(g.size(), 1u) << "bit " << bit;
    EXPECT_EQ(g[0].bit, bit);
  }
  DecodeOptions bad;
  bad.max_component_holes = -1;
  EXPECT_THROW(bad.check(), InputError);
  // The flat-block options (DecodeOptions::flat_block_contrast, flat_block_px).
  for (const int c : {-1, 256}) {
    DecodeOptions o2;
    o2.flat_block_contrast = c;
    EXPECT_THROW(o2.check(), InputError) << c;
  }
  for (const int px : {1, 65}) {
    DecodeOptions o2;
    o2.flat_block_px = px;
    EXPECT_THROW(o2.check(), InputError) << px;
  }
  DecodeOptions off;
  off.flat_block_contrast = 0;
  EXPECT_NO_THROW(off.check());
}

// read_cell_at past a scratch (chain_fill.cc): wear lifts the ink along a
// line across the tape; a module wide through column 0, which both glyphs
// share, it leaves 5 shared ink modules light and the plain read refuses
// the cell (the suites' scratches are half a module wide, but blurred at
// 1.3 px and under noise they defeat it as often).
// With the scratch line masked the cell reads right, marked `masked`; a
// clean cell never is; below 3 px a module no line is masked.
TEST(ChainFill, ReadsACellPastAScratchAcrossTheTape) {
  const GlyphTemplate& t = glyph_template("eh5");
  const CellReadOptions plain{20, 3, true, -1}, rescue{20, 3, true, 0.25};
  std::array<cv::Point2d, 4> q;
  for (int bit = 0; bit < 2; ++bit) {
    for (const auto& scratch : std::vector<std::array<double, 5>>{{0.5, -0.5, 0.5, 5.5, 1}, {0.25, -0.5, 0.85, 5.5, 1}}) {
      const cv::Mat img = draw_cell(t, bit, false, 6, {scratch}, q);
      const CellRead before = read_cell_at(img, q, t, plain);
      EXPECT_TRUE(!before.present || before.glyph.confidence < 0.25) << "bit " << bit << ": the scratch should defeat the plain read";
      const CellRead after = read_cell_at(img, q, t, rescue);
      ASSERT_TRUE(after.present) << "bit " << bit << " scratch from column " << scratch[0];
      EXPECT_TRUE(after.glyph.masked);
      EXPECT_EQ(after.glyph.bit, bit);
      EXPECT_GE(after.glyph.confidence, 0.5);
      // The same scratch at 2.5 px a module: not read past.
      const cv::Mat small = draw_cell(t, bit, false, 2.5, {scratch}, q);
      const CellRead s = read_cell_at(small, q, t, rescue);
      EXPECT_FALSE(s.present && s.glyph.masked);
    }
    const cv::Mat clean = draw_cell(t, bit, false, 6, {}, q);
    const CellRead c = read_cell_at(clean, q, t, rescue);
    ASSERT_TRUE(c.present);
    EXPECT_FALSE(c.glyph.masked);
    EXPECT_EQ(c.glyph.bit, bit);
    EXPECT_GT(c.glyph.confidence, 0.9);
  }
}

// CellReadOptions::straddle_check (DecodeOptions::fill_straddle_check): a
// cell predicted about half a pitch off lies over the end of one glyph, the
// gap and the start of the next. After an H that reads as an H without its
// bar: three shared modules wrong, which the read allows, and every
// differing module H's, so without the check it is a sure H. With the check
// such cells hold no glyph, for either pair of bits and shifts of 3 to 5
// modules; the glyphs' own cells, and cells off by less than the grid's
// alignment moves, read as before.
TEST(ChainFill, ACellBetweenTwoGlyphsHoldsNone) {
  const GlyphTemplate& t = glyph_template("eh5");
  const int M = t.modules, P = t.pitch_modules;
  const double px = 6;
  // Two glyphs a pitch apart on paper, blurred a little.
  auto draw_pair = [&](int a, int b) {
    const int S = 4, w = static_cast<int>((P + M) * px) + 32, h = static_cast<int>(M * px) + 32;
    cv::Mat big(h * S, w * S, CV_8UC1, cv::Scalar(200));
    for (int g = 0; g < 2; ++g)
      for (int r = 0; r < M; ++r)
        for (int c = 0; c < M; ++c)
          if (t.inked(g == 0 ? a : b, r, c)) cv::rectangle(big, cv::Rect2d((16 + (g * P + c) * px) * S, (16 + r * px) * S, px * S, px * S), cv::Scalar(50), cv::FILLED);
    cv::Mat img;
    cv::resize(big, img, cv::Size(w, h), 0, 0, cv::INTER_AREA);
    cv::GaussianBlur(img, img, cv::Size(), 0.8);
    return img;
  };
  // The cell `along` modules from the first glyph's (pixel centres are integer coordinates).
  auto cell = [&](double along) {
    const double x0 = 15.5 + along * px, x1 = x0 + M * px, y0 = 15.5, y1 = y0 + M * px;
    return std::array<cv::Point2d, 4>{cv::Point2d(x0, y0), cv::Point2d(x1, y0), cv::Point2d(x1, y1), cv::Point2d(x0, y1)};
  };
  CellReadOptions on{20, 3, true, -1, 0.5};
  CellReadOptions off = on;
  off.straddle_check = false;
  for (int a = 0; a < 2; ++a)
    for (int b = 0; b < 2; ++b) {
      const cv::Mat img = draw_pair(a, b);
      for (const double along : {3.0, 4.0, 5.0}) {
        const CellRead r = read_cell_at(img, cell(along), t, on);
        EXPECT_FALSE(r.present && r.glyph.confidence > 0) << a << b << " at " << along;
      }
      for (const double along : {0.0, 0.5, double(P), P - 0.5}) {
        const CellRead r = read_cell_at(img, cell(along), t, on);
        ASSERT_TRUE(r.present) << a << b << " at " << along;
        EXPECT_EQ(r.glyph.bit, along < 2 ? a : b);
        EXPECT_GT(r.glyph.confidence, 0.75);
        EXPECT_EQ(r.glyph.confidence, read_cell_at(img, cell(along), t, off).glyph.confidence);
      }
    }
  // Without the check the cell between an H and the next glyph is a sure H.
  for (int b = 0; b < 2; ++b) {
    const CellRead r = read_cell_at(draw_pair(0, b), cell(4), t, off);
    ASSERT_TRUE(r.present) << b;
    EXPECT_EQ(r.glyph.bit, 0);
    EXPECT_GT(r.glyph.confidence, 0.75);
  }
}

// CellReadOptions::max_shared_wrong (DecodeOptions::cell_max_shared_wrong):
// a cell whose grid leaves two of the modules both bits share on the wrong
// side of the middle (here the ink at (0, 4) and (4, 4) lifted to paper, as
// a grid off the glyph or heavy blur leaves them) and reads an E under
// weak_confidence (its top arm lifted too) is an erasure with the check and
// keeps its confidence without; a surer such read counts as weak in the
// acceptance rule, ordinary without the check, and ordinary with the check
// limited to smaller cells (the erasure too). A clean cell is neither.
TEST(ChainFill, AnUnsureCellWithSharedModulesWrongIsAnErasureWithTheGridCheck) {
  const GlyphTemplate& t = glyph_template("eh5");
  const double px = 6;
  // An E with the shared ink at (0, 4) and (4, 4) lifted to paper, and
  // arm modules lifted fully or half-way.
  auto lifted = [&](const std::vector<std::pair<int, int>>& full, const std::vector<std::pair<int, int>>& half, std::array<cv::Point2d, 4>& q) {
    cv::Mat img = draw_cell(t, 1, false, px, {}, q);
    auto lift = [&](int r, int c, int grey) { img(cv::Rect(static_cast<int>(16 + c * px), static_cast<int>(16 + r * px), static_cast<int>(px), static_cast<int>(px))).setTo(grey); };
    for (const auto& [r, c] : full) lift(r, c, 200);
    for (const auto& [r, c] : half) lift(r, c, 125);
    lift(0, 4, 200);
    lift(4, 4, 200);
    return img;
  };
  CellReadOptions off{20, 3, true, -1, 0.5};
  CellReadOptions on = off;
  on.max_shared_wrong = 1;
  DecodeOptions o;  // the check for cells of every size
  o.cell_max_shared_wrong = 1;
  o.cell_max_shared_wrong_below_px = 1e9;
  DecodeOptions no_check;
  no_check.cell_max_shared_wrong = -1;
  std::array<cv::Point2d, 4> q;
  // Read with `co`: an E, its two shared modules wrong.
  auto read_e = [&](const cv::Mat& img, const CellReadOptions& co) {
    const CellRead r = read_cell_at(img, q, t, co);
    EXPECT_TRUE(r.present);
    EXPECT_EQ(r.glyph.bit, 1);
    EXPECT_EQ(r.glyph.shared_wrong, 2);
    return r.glyph;
  };
  // Unsure: the top arm lifted, most of it fully (the score gap 3 of 8).
  const cv::Mat unsure = lifted({{0, 1}, {0, 2}}, {{0, 3}}, q);
  const GlyphRead a = read_e(unsure, off);
  EXPECT_GT(a.confidence, o.min_confidence);
  EXPECT_LT(a.confidence, o.weak_confidence);
  EXPECT_EQ(read_e(unsure, on).confidence, 0.0);
  // The erasure follows the same size limit as the class (every cell
  // reader, the re-read of another chain's glyph included, takes it from
  // CellReadOptions): this 6 px cell is erased under 8, not under 4.
  CellReadOptions on_small = on;
  on_small.max_shared_wrong_below_px = 4;
  EXPECT_EQ(read_e(unsure, on_small).confidence, a.confidence);
  on_small.max_shared_wrong_below_px = 8;
  EXPECT_EQ(read_e(unsure, on_small).confidence, 0.0);
  // Surer: less of the arm lifted (the gap 5 of 8).
  const GlyphRead c = read_e(lifted({{0, 1}}, {{0, 2}}, q), on);
  EXPECT_GE(c.confidence, o.weak_confidence);
  EXPECT_LT(c.confidence, o.sure_confidence);
  EXPECT_EQ(acceptance_class(c, o), WindowMatcher::kWeak);
  EXPECT_EQ(acceptance_class(c, no_check), WindowMatcher::kOrdinary);
  // With the check for cells under some px a module only
  // (cell_max_shared_wrong_below_px): this 6 px cell is weak under 8, not
  // under 4.
  EXPECT_NEAR(c.module_px, px, 0.1);
  DecodeOptions small_only = o;
  small_only.cell_max_shared_wrong_below_px = 4;
  EXPECT_EQ(acceptance_class(c, small_only), WindowMatcher::kOrdinary);
  small_only.cell_max_shared_wrong_below_px = 8;
  EXPECT_EQ(acceptance_class(c, small_only), WindowMatcher::kWeak);
  // Clean: no module wrong, sure either way.
  const cv::Mat clean = draw_cell(t, 1, false, px, {}, q);
  const CellRead d = read_cell_at(clean, q, t, on);
  ASSERT_TRUE(d.present);
  EXPECT_EQ(d.glyph.shared_wrong, 0);
  EXPECT_EQ(d.glyph.confidence, read_cell_at(clean, q, t, off).glyph.confidence);
  EXPECT_EQ(acceptance_class(d.glyph, o), WindowMatcher::kSure);
  DecodeOptions bad;
  bad.cell_max_shared_wrong = 4;
  EXPECT_THROW(bad.check(), InputError);
  bad.cell_max_shared_wrong = -2;
  EXPECT_THROW(bad.check(), InputError);
  bad = DecodeOptions{};
  bad.cell_max_shared_wrong_below_px = 0;
  EXPECT_THROW(bad.check(), InputError);
}

// CellReadOptions::bit_gap: an E whose module (3, 0) is lifted reads
// nearly as well turned; as the gap to the other bit it is a sure E, as
// the gap to every other pattern (verify) an unsure one. A turned E still
// reads turned.
// A far cell as the forward camera sees it: px_u pixels a module along the
// tape (foreshortened), px_v across, its corner at (ox, oy), blurred by
// sigma 1.3 px with noise of sd 8 grey levels, paper 200 and ink 60
// (hard conditions). pattern: 0 / 1 the bits, 2 an E turned, -1 no glyph,
// -2 covered (an occluder: uniform dark). q: the cell's true corners.
cv::Mat draw_far_cell(const GlyphTemplate& t, int pattern, double px_u, double px_v, double ox, double oy, std::mt19937& rng,
                      std::array<cv::Point2d, 4>& q) {
  const int S = 8, M = t.modules, W = 48, Hh = 40;
  cv::Mat big(Hh * S, W * S, CV_8UC1, cv::Scalar(pattern == -2 ? 70 : 200));
  for (int r = 0; pattern >= 0 && r < M; ++r)
    for (int c = 0; c < M; ++c)
      if (pattern == 2 ? t.inked(1, M - 1 - r, M - 1 - c) : t.inked(pattern, r, c))
        cv::rectangle(big, cv::Rect2d((ox + c * px_u) * S, (oy + r * px_v) * S, px_u * S, px_v * S), cv::Scalar(60), cv::FILLED);
  cv::Mat img;
  cv::resize(big, img, cv::Size(W, Hh), 0, 0, cv::INTER_AREA);
  cv::GaussianBlur(img, img, cv::Size(), 1.3);
  cv::Mat noise(img.size(), CV_32F);
  std::normal_distribution<float> nd(0, 8);
  for (int y = 0; y < noise.rows; ++y)
    for (int x = 0; x < noise.cols; ++x) noise.at<float>(y, x) = nd(rng);
  cv::Mat f;
  img.convertTo(f, CV_32F);
  f += noise;
  f.convertTo(img, CV_8U);  // saturating
  // Pixel centres are integer coordinates: an edge at x is x - 0.5.
  const double a = ox - 0.5, b = oy - 0.5;
  q = {cv::Point2d(a, b), cv::Point2d(a + M * px_u, b), cv::Point2d(a + M * px_u, b + M * px_v), cv::Point2d(a, b + M * px_v)};
  return img;
}

// A forward camera's view of a tape on a floor arc (radius 1.5 m, 3 mm
// modules): the bent strip fitted to the corners of the 16 nearest glyphs
// predicts glyph 40's corners within a hundredth of a pixel, where their
// homography is over 20 px off (167 px); on a straight tape both predict
// alike.
TEST(TapeArc, BentStripPredictsFarGlyphsOnACurve) {
  const double module_mm = 3, h = 400, pitch = 40 * std::numbers::pi / 180, fx = 900, cx = 639.5, cy = 359.5;
  auto pixel = [&](double X, double Y) {
    // Camera at height h looking forward (+X), pitched down; image x right (-Y), y down.
    const double dx = X, dy = Y, dz = -h;
    const double f = std::cos(pitch) * dx - std::sin(pitch) * dz, r = -dy, d = -std::sin(pitch) * dx - std::cos(pitch) * dz;
    return cv::Point2d(cx + fx * r / f, cy + fx * d / f);
  };
  for (const double radius_mm : {1500.0, 0.0}) {
    // Tape point (modules along, across; the glyph rows 0-5 centred on the line) on the floor.
    auto floor_of = [&](double x, double y) {
      const double s = x * module_mm, l = (y - 2.5) * module_mm, X0 = 200;
      if (radius_mm == 0) return cv::Point2d(X0 + s, l);
      const double th = s / radius_mm;
      return cv::Point2d(X0 + (radius_mm - l) * std::sin(th), radius_mm - (radius_mm - l) * std::cos(th));
    };
    auto image_of = [&](double x, double y) {
      const cv::Point2d f = floor_of(x, y);
      return pixel(f.x, f.y);
    };
    std::vector<cv::Point2f> tape, image;
    for (int g = 0; g < 16; ++g)
      for (int c = 0; c < 4; ++c) {
        const double x = g * 8 + kUnitSquare[c][0] * 5, y = kUnitSquare[c][1] * 5;
        tape.emplace_back(static_cast<float>(x), static_cast<float>(y));
        image.emplace_back(image_of(x, y));
      }
    TapeArcMap arc;
    ASSERT_TRUE(fit_tape_arc(tape.data(), image.data(), tape.size(), arc));
    EXPECT_LT(arc.rms_px, 0.01);
    cv::Matx33d H;
    ASSERT_TRUE(fit_homography(tape.data(), image.data(), tape.size(), H, 10));
    double arc_err = 0, hom_err = 0;
    for (int c = 0; c < 4; ++c) {
      const double x = 40 * 8 + kUnitSquare[c][0] * 5, y = kUnitSquare[c][1] * 5;
      const cv::Point2d truth = image_of(x, y);
      arc_err = std::max(arc_err, cv::norm(arc.image_of(x, y) - truth));
      hom_err = std::max(hom_err, cv::norm(apply_homography(H, x, y) - truth));
    }
    if (radius_mm > 0) {
      EXPECT_LT(arc_err, 0.01) << "radius " << radius_mm;
      EXPECT_GT(hom_err, 20.0) << "radius " << radius_mm;
    } else {
      EXPECT_LT(arc_err, 0.05);
      EXPECT_LT(hom_err, 0.05);
    }
  }
}

// fit_tape_arc from a neighbouring stretch's fit (chain_fill.cc starts each
// bent strip from the last): on a floor arc the strip through glyphs 1-16,
// begun from the fit through glyphs 0-15, predicts glyph 40 as the fit
// begun from the homography does; a start that fits these points badly
// (a bend of two modules' radius) is left for the homography.
TEST(TapeArc, BeginsFromANeighbouringStretchsFit) {
  const double module_mm = 3, h = 400, pitch = 40 * std::numbers::pi / 180, fx = 900, cx = 639.5, cy = 359.5, radius_mm = 1500;
  auto image_of = [&](double x, double y) {
    const double s = x * module_mm, l = (y - 2.5) * module_mm, th = s / radius_mm;
    const double X = 200 + (radius_mm - l) * std::sin(th), Y = radius_mm - (radius_mm - l) * std::cos(th);
    const double f = std::cos(pitch) * X + std::sin(pitch) * h, r = -Y, d = -std::sin(pitch) * X + std::cos(pitch) * h;
    return cv::Point2d(cx + fx * r / f, cy + fx * d / f);
  };
  auto corners = [&](int first, std::vector<cv::Point2f>& tape, std::vector<cv::Point2f>& image) {
    tape.clear();
    image.clear();
    for (int g = first; g < first + 16; ++g)
      for (int c = 0; c < 4; ++c) {
        const double x = g * 8 + kUnitSquare[c][0] * 5, y = kUnitSquare[c][1] * 5;
        tape.emplace_back(static_cast<float>(x), static_cast<float>(y));
        image.emplace_back(image_of(x, y));
      }
  };
  auto far_error = [&](const TapeArcMap& arc) {
    double e = 0;
    for (int c = 0; c < 4; ++c) {
      const double x = 40 * 8 + kUnitSquare[c][0] * 5, y = kUnitSquare[c][1] * 5;
      e = std::max(e, cv::norm(arc.image_of(x, y) - image_of(x, y)));
    }
    return e;
  };
  std::vector<cv::Point2f> tape, image;
  corners(0, tape, image);
  TapeArcMap first;
  ASSERT_TRUE(fit_tape_arc(tape.data(), image.data(), tape.size(), first));
  corners(1, tape, image);
  TapeArcMap cold, warm, bad_start = first, from_bad;
  ASSERT_TRUE(fit_tape_arc(tape.data(), image.data(), tape.size(), cold));
  ASSERT_TRUE(fit_tape_arc(tape.data(), image.data(), tape.size(), warm, 8, &first));
  EXPECT_LT(warm.rms_px, 0.01);
  EXPECT_LT(far_error(cold), 0.01);
  EXPECT_LT(far_error(warm), 0.01);
  bad_start.params[8] = 0.5;
  ASSERT_TRUE(fit_tape_arc(tape.data(), image.data(), tape.size(), from_bad, 8, &bad_start));
  EXPECT_LT(from_bad.rms_px, 0.01);
  EXPECT_LT(far_error(from_bad), 0.01);
}

// match_cell (cell_match.cc) on far cells of 1-2.5 px a module along: the
// fit of all pixels reads most of them, never a bit wrong where it passes
// the decoder's thresholds, finds no glyph in a blank or covered cell, and
// reads an E turned as turned; the corners may be predicted off by up to
// 0.4 module (the shift search). read_cell_at with match_below_px reads such
// cells `matched`, in the weak class, where the samples fail.
TEST(CellMatch, ReadsFarCellsByTheirPixels) {
  const GlyphTemplate& t = glyph_template("eh5");
  const CellReadOptions defaults;
  const double min_statistic = defaults.match_min_statistic, min_explained = defaults.match_min_explained;
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u01(0, 1);
  auto passes = [&](const CellMatch& m) { return m.present && !m.turned && m.contrast >= 20 && m.explained >= min_explained && m.statistic >= min_statistic; };
  int cells = 0, read = 0, wrong = 0, sampled_read = 0, matched_weak = 0;
  for (int k = 0; k < 400; ++k) {
    const int bit = k % 2;
    const double px_u = 1.0 + 1.5 * u01(rng), px_v = 2.5 + 1.5 * u01(rng);
    std::array<cv::Point2d, 4> q;
    const cv::Mat img = draw_far_cell(t, bit, px_u, px_v, 10 + u01(rng), 10 + u01(rng), rng, q);
    // The prediction off by up to 0.4 module along and across.
    std::array<cv::Point2d, 4> p = q;
    const cv::Point2d off((u01(rng) - 0.5) * 0.8 * px_u, (u01(rng) - 0.5) * 0.8 * px_v);
    for (auto& c : p) c += off;
    const CellMatch m = match_cell(img, p, t);
    ++cells;
    if (passes(m)) {
      ++read;
      wrong += m.bit != bit;
    }
    const CellRead plain = read_cell_at(img, p, t, {20, 3, true, -1, 0.5});
    sampled_read += plain.present && !plain.turned && plain.glyph.confidence >= 0.25 && plain.glyph.bit == bit;
    CellReadOptions with{20, 3, true, -1, 0.5};
    with.match_below_px = 3;
    const CellRead r = read_cell_at(img, p, t, with);
    if (r.present && r.glyph.matched) {
      EXPECT_EQ(r.glyph.bit, bit);
      EXPECT_GE(r.glyph.confidence, 0.25);
      EXPECT_LT(r.glyph.confidence, 0.5);
      EXPECT_GE(r.glyph.statistic, min_statistic);
      ++matched_weak;
    }
  }
  EXPECT_EQ(wrong, 0);
  EXPECT_GE(read, cells * 95 / 100) << read << " of " << cells;
  EXPECT_GT(read, sampled_read + cells / 5) << "the pixels should read many cells the samples do not (" << sampled_read << ")";
  EXPECT_GT(matched_weak, cells / 5);
  // No glyph: blank tape and an occluder.
  for (const int pattern : {-1, -2})
    for (int k = 0; k < 50; ++k) {
      std::array<cv::Point2d, 4> q;
      const cv::Mat img = draw_far_cell(t, pattern, 1.5, 3, 10.3, 10.6, rng, q);
      EXPECT_FALSE(passes(match_cell(img, q, t))) << "pattern " << pattern;
    }
  // An E turned against the chain.
  int turned = 0;
  for (int k = 0; k < 50; ++k) {
    std::array<cv::Point2d, 4> q;
    const cv::Mat img = draw_far_cell(t, 2, 2.2, 3.5, 10.2, 10.4, rng, q);
    const CellMatch m = match_cell(img, q, t);
    EXPECT_FALSE(passes(m));
    turned += m.present && m.turned;
  }
  EXPECT_GE(turned, 45);
  // A cell the image border cuts is left to the samples.
  std::array<cv::Point2d, 4> q;
  const cv::Mat img = draw_far_cell(t, 1, 2, 3, 0.5, 10, rng, q);
  EXPECT_FALSE(match_cell(img, q, t).present);
}

TEST(ChainFill, ConfidenceIsTheGapToTheOtherBit) {
  const GlyphTemplate& t = glyph_template("eh5");
  int e = -1;  // the bit whose glyph turned by 180 degrees is another pattern
  for (int bit = 0; bit < 2 && e < 0; ++bit)
    for (int r = 0; r < t.modules && e < 0; ++r)
      for (int c = 0; c < t.modules; ++c)
        if (t.inked(bit, r, c) != t.inked(bit, t.modules - 1 - r, t.modules - 1 - c)) {
          e = bit;
          break;
        }
  ASSERT_GE(e, 0);
  ASSERT_TRUE(t.inked(e, 3, 0) && !t.inked(e, 3, 4)) << "E's open side is on the right";
  std::array<cv::Point2d, 4> q;
  const cv::Mat img = draw_cell(t, e, false, 6, {{0, 3.5, 1, 3.5, 1}}, q);
  const CellRead all = read_cell_at(img, q, t, {20, 3, false, -1});
  const CellRead gap = read_cell_at(img, q, t, {20, 3, true, -1});
  ASSERT_TRUE(all.present && gap.present);
  EXPECT_EQ(gap.glyph.bit, e);
  EXPECT_FALSE(gap.turned);
  EXPECT_LT(all.glyph.confidence, 0.35);
  EXPECT_GT(gap.glyph.confidence, 0.75);
  const cv::Mat back = draw_cell(t, e, true, 6, {}, q);
  EXPECT_TRUE(read_cell_at(back, q, t, {20, 3, true, -1}).turned);
  EXPECT_TRUE(read_cell_at(back, q, t, {20, 3, true, 0.25}).turned);
}

// A light object (glare, a sheet of paper) lying across the tape over
// columns 0 and 1 lifts the shared ink there as a wide scratch would: the
// plain read refuses the cell, the masked one reads it. Hidden to column
// 3, what is read, if anything, is still the glyph.
TEST(ChainFill, ReadsACellPartlyUnderALightObject) {
  const GlyphTemplate& t = glyph_template("eh5");
  std::array<cv::Point2d, 4> q;
  for (int bit = 0; bit < 2; ++bit) {
    const cv::Mat img = draw_cell(t, bit, false, 6, {}, q, {-3, 1.9, 210});
    const CellRead before = read_cell_at(img, q, t, {20, 3, true, -1});
    EXPECT_TRUE(!before.present || before.glyph.confidence < 0.25) << "bit " << bit;
    const CellRead after = read_cell_at(img, q, t, {20, 3, true, 0.25});
    ASSERT_TRUE(after.present) << "bit " << bit;
    EXPECT_TRUE(after.glyph.masked);
    EXPECT_EQ(after.glyph.bit, bit);
    const cv::Mat more = draw_cell(t, bit, false, 6, {}, q, {-3, 2.9, 210});
    const CellRead m = read_cell_at(more, q, t, {20, 3, true, 0.25});
    if (m.present && m.glyph.confidence >= 0.25) {
      EXPECT_EQ(m.glyph.bit, bit);
    }
  }
}

// A dark object lying across the tape covers the neighbouring cell and the
// columns beyond its edge in this one (from column 2.4 on the high side,
// from 2.9 down on the low): the plain read refuses the cell or reads it
// unsurely; told which side is covered (CellReadOptions::occluded_side) the
// fill reads it right, marked `masked`. A clean cell is read as before,
// never masked, whichever side it is told.
TEST(ChainFill, ReadsACellBesideACoveredOneOnWhatTheOccluderLeaves) {
  const GlyphTemplate& t = glyph_template("eh5");
  std::array<cv::Point2d, 4> q;
  CellReadOptions plain{20, 3, true, 0.25}, high = plain, low = plain;
  high.occluded_side = 1;
  low.occluded_side = -1;
  for (int bit = 0; bit < 2; ++bit) {
    for (const auto& [occluder, told] : std::vector<std::pair<std::array<double, 3>, CellReadOptions>>{{{2.4, 12, 40}, high}, {{-8, 2.9, 40}, low}}) {
      const cv::Mat img = draw_cell(t, bit, false, 6, {}, q, occluder);
      const CellRead before = read_cell_at(img, q, t, plain);
      EXPECT_TRUE(!before.present || before.glyph.confidence < 0.5) << "bit " << bit << " occluder from column " << occluder[0];
      const CellRead after = read_cell_at(img, q, t, told);
      ASSERT_TRUE(after.present) << "bit " << bit << " occluder from column " << occluder[0];
      EXPECT_TRUE(after.glyph.masked);
      EXPECT_FALSE(after.glyph.clipped);
      EXPECT_EQ(after.glyph.bit, bit);
      EXPECT_GE(after.glyph.confidence, 0.5);
    }
    const cv::Mat clean = draw_cell(t, bit, false, 6, {}, q);
    for (const CellReadOptions& o : {plain, high, low}) {
      const CellRead c = read_cell_at(clean, q, t, o);
      ASSERT_TRUE(c.present);
      EXPECT_FALSE(c.glyph.masked);
      EXPECT_EQ(c.glyph.bit, bit);
    }
  }
}

// A cell cut by the image border is read on the modules left in the image
// when at least clipped_min_differ of those where the bits differ are left
// (CellReadOptions::clipped_min_differ), marked `clipped` and `masked`; it
// is refused where fewer are left.
TEST(ChainFill, ReadsACellCutByTheImageBorderOnWhatIsLeft) {
  const GlyphTemplate& t = glyph_template("eh5");
  const int M = t.modules;
  const double px = 6;
  std::array<cv::Point2d, 4> q;
  CellReadOptions whole{20, 3, true, 0.25}, cut = whole;
  cut.clipped_min_differ = 2;
  // The modules where the bits differ in columns [c0, c1).
  auto differ_in = [&](int c0, int c1) {
    int n = 0;
    for (int r = 0; r < M; ++r)
      for (int c = c0; c < c1; ++c) n += t.inked(0, r, c) != t.inked(1, r, c);
    return n;
  };
  for (int bit = 0; bit < 2; ++bit) {
    const cv::Mat img = draw_cell(t, bit, false, px, {}, q);
    // Columns kept: [0, k) with the right side cut, [M - k, M) with the left.
    for (int k = 1; k < M; ++k)
      for (const bool right_cut : {true, false}) {
        const int c0 = right_cut ? 0 : M - k, c1 = right_cut ? k : M;
        // The border a quarter module past the last column kept.
        const int x_cut = static_cast<int>(std::lround(right_cut ? 16 + (c1 + 0.25) * px : 16 + (c0 - 0.25) * px));
        const cv::Rect keep = right_cut ? cv::Rect(0, 0, x_cut, img.rows) : cv::Rect(x_cut, 0, img.cols - x_cut, img.rows);
        const cv::Mat part = img(keep).clone();
        std::array<cv::Point2d, 4> qp = q;
        for (auto& c : qp) c.x -= keep.x;
        // (the whole cell's grid may shift into the image, but never reads as cut)
        EXPECT_FALSE(read_cell_at(part, qp, t, whole).glyph.clipped);
        const CellRead r = read_cell_at(part, qp, t, cut);
        const bool enough = differ_in(c0, c1) >= cut.clipped_min_differ;
        int ink = 0, paper = 0;
        for (int rr = 0; rr < M; ++rr)
          for (int c = c0; c < c1; ++c) {
            ink += t.inked(0, rr, c) && t.inked(1, rr, c);
            paper += !t.inked(0, rr, c) && !t.inked(1, rr, c);
          }
        if (!enough || ink < 4 || paper < 2) {
          EXPECT_FALSE(r.present) << "bit " << bit << ", " << k << " columns";
          continue;
        }
        ASSERT_TRUE(r.present) << "bit " << bit << ", columns " << c0 << " to " << c1 - 1;
        EXPECT_TRUE(r.glyph.clipped);
        EXPECT_TRUE(r.glyph.masked);
        EXPECT_EQ(r.glyph.bit, bit) << "columns " << c0 << " to " << c1 - 1;
        EXPECT_GE(r.glyph.confidence, cut.rescue_min_confidence);
      }
    // A whole cell reads as before.
    const CellRead w = read_cell_at(img, q, t, cut);
    ASSERT_TRUE(w.present);
    EXPECT_FALSE(w.glyph.clipped || w.glyph.masked);
    EXPECT_EQ(w.glyph.bit, bit);
  }
  DecodeOptions bad;
  bad.fill_clipped_min_differ = -1;
  EXPECT_THROW(bad.check(), InputError);
  bad = {};
  bad.fill_covered_contrast = 1.5;
  EXPECT_THROW(bad.check(), InputError);
}

}  // namespace
}  // namespace guidepath::decode

namespace guidepath::decode {
namespace {

// The head's layout: the warehouse at 0.5 mm modules (tests/blackbox/conditions.json).
const gen::Layout& warehouse_05mm_layout() {
  static const gen::Layout l = gen::build_layout(gen::read_path_file(gen::testing::source_dir() + "/examples/warehouse.json"), [] {
    gen::GenOptions o;
    o.module_mm = 0.5;
    return o;
  }());
  return l;
}

// Every glyph's pose by route and index; the nearest printed glyph to a
// point; and how far the nearest glyph off a glyph's own line is: none on
// some stretches, another tape beside it where routes meet.
TEST(PlaceIndex, PosesNearestGlyphsAndTheOtherTape) {
  const gen::Layout& layout = warehouse_layout();
  const double pitch = layout.tape.pitch_mm(), radius = 40 * pitch;
  const PlaceIndex places(layout, radius);
  EXPECT_DOUBLE_EQ(places.radius_mm(), radius);
  int alone = 0, beside = 0;
  for (const gen::Glyph& g : gen::layout_glyphs(layout)) {
    const gen::Pose2* p = places.pose(g.route, g.index);
    ASSERT_NE(p, nullptr);
    EXPECT_DOUBLE_EQ(p->x_mm, g.pose.x_mm);
    EXPECT_DOUBLE_EQ(p->heading_rad, g.pose.heading_rad);
    int r = -1;
    std::uint64_t i = 0;
    if (g.printed) {
      ASSERT_TRUE(places.nearest(g.pose.x_mm + 0.1, g.pose.y_mm - 0.1, 0.25 * pitch, r, i));
      EXPECT_EQ(r, g.route);
      EXPECT_EQ(i, g.index);
    }
    // Two code bands to the side of a glyph: floor, unless another tape is there.
    const double ct = std::cos(g.pose.heading_rad), sn = std::sin(g.pose.heading_rad), off = 2 * layout.tape.band_mm();
    const bool floor_there = !places.nearest(g.pose.x_mm - off * sn, g.pose.y_mm + off * ct, 0.25 * pitch, r, i);
    const double other = places.other_tape_mm(g.route, g.index);
    EXPECT_TRUE(std::isinf(other) || (other >= 0.5 * layout.tape.band_mm() && other <= radius));
    if (!floor_there) {
      EXPECT_LE(other, off + 0.25 * pitch);
    }
    (std::isinf(other) ? alone : beside) += 1;
  }
  EXPECT_GT(alone, 0);   // stretches with no other tape within a metre
  EXPECT_GT(beside, 0);  // the warehouse's routes branch off main
  EXPECT_EQ(places.pose(0, layout.routes[0].first_index + layout.routes[0].count), nullptr);
  EXPECT_TRUE(std::isinf(places.other_tape_mm(99, 0)));
}

// A read's class in the acceptance rule: its confidence decides, whether it
// was detected or sampled at a predicted cell (both measured: no sampled read
// at sure_confidence or more was wrong in 55,872, bench/RESULTS.md); a read
// past a scratch is a class of its own.
TEST(WindowMatcher, ClassOfARead) {
  const DecodeOptions o;
  const WindowMatcher m(warehouse_layout(), o);
  GlyphRead g;
  for (const bool sampled : {false, true}) {
    g.sampled = sampled;
    g.masked = false;
    g.confidence = 0.9;
    EXPECT_EQ(m.glyph_class(g), WindowMatcher::kSure) << sampled;
    g.confidence = 0.6;
    EXPECT_EQ(m.glyph_class(g), WindowMatcher::kOrdinary) << sampled;
    g.confidence = 0.3;
    EXPECT_EQ(m.glyph_class(g), WindowMatcher::kWeak) << sampled;
    g.masked = true;
    g.confidence = 0.9;
    EXPECT_EQ(m.glyph_class(g), WindowMatcher::kMasked) << sampled;
  }
  // A read by its pixels is weak below matched_ordinary_statistic and
  // ordinary from it, whatever its confidence: never sure.
  g.masked = false;
  g.matched = true;
  for (const double confidence : {0.3, 0.9}) {
    g.confidence = confidence;
    g.statistic = 0.99 * o.matched_ordinary_statistic;
    EXPECT_EQ(m.glyph_class(g), WindowMatcher::kWeak) << confidence;
    g.statistic = o.matched_ordinary_statistic;
    EXPECT_EQ(m.glyph_class(g), WindowMatcher::kOrdinary) << confidence;
    g.statistic = 100 * o.matched_ordinary_statistic;
    EXPECT_EQ(m.glyph_class(g), WindowMatcher::kOrdinary) << confidence;
  }
  EXPECT_LT(m.class_error(WindowMatcher::kSure), m.class_error(WindowMatcher::kOrdinary));
  EXPECT_LT(m.class_error(WindowMatcher::kOrdinary), m.class_error(WindowMatcher::kWeak));
}

// Synthetic chains: A on one route, B on another, each too short to fix
// alone, scored together over placements of both.
TEST(WindowMatcher, ContextPlacementsAreScoredOverBothTapes) {
  const gen::Layout& layout = warehouse_layout();
  ASSERT_GE(layout.routes.size(), 2u);
  const WindowMatcher m(layout, DecodeOptions{});
  const auto& ra = layout.routes[0];
  const auto& rb = layout.routes[1];
  const std::uint64_t ia = ra.first_index + 100, ib = rb.first_index + 40;
  const int ka = 14, kb = 12;
  auto [glyphs, a] = read_chain(layout, ia, ka, 1);
  auto [gb, b] = read_chain(layout, ib, kb, 1);
  for (int& g : b.glyph) g += ka;
  glyphs.insert(glyphs.end(), gb.begin(), gb.end());
  a.oriented = b.oriented = true;
  ASSERT_FALSE(m.can_accept(glyphs, a));  // 14 glyphs over the warehouse's 1,600: too few alone
  ASSERT_FALSE(m.match(glyphs, a).accepted);
  TapeContext ctx;
  ctx.b = 1;
  for (int d = -1; d <= 1; ++d) ctx.placements.push_back({0, ia + static_cast<std::uint64_t>(d + 1) - 1, false, 1, ib + static_cast<std::uint64_t>(d + 1) - 1, false});
  ASSERT_TRUE(m.can_accept_context(glyphs, a, b, ctx));
  const WindowMatch w = m.match_context(glyphs, a, b, ctx);
  ASSERT_TRUE(w.accepted) << w.reason;
  EXPECT_EQ(w.route, 0);
  EXPECT_EQ(w.first_index, ia);
  EXPECT_FALSE(w.reversed);
  EXPECT_EQ(w.symbols, ka + kb);
  EXPECT_EQ(w.errors, 0);
  EXPECT_LE(w.bound, DecodeOptions{}.max_wrong_fix);
  // A smaller share of the limits is spent the same way, just more strictly.
  EXPECT_LE(m.match_context(glyphs, a, b, ctx, 0.5).max_errors, w.max_errors);
  // Without the true placement: every one disagrees with half the glyphs.
  TapeContext shifted = ctx;
  shifted.placements.erase(shifted.placements.begin() + 1);
  const WindowMatch ws = m.match_context(glyphs, a, b, shifted);
  EXPECT_FALSE(ws.accepted);
  EXPECT_NE(ws.reason.find("beside another tape"), std::string::npos) << ws.reason;
  // B read as another tape than the layout has there (its bits turned): no fix.
  std::vector<GlyphRead> turned = glyphs;
  for (int g : b.glyph) turned[static_cast<std::size_t>(g)].bit ^= 1;
  EXPECT_FALSE(m.match_context(turned, a, b, ctx).accepted);
  // Too many placements for the glyphs read: refused by shape.
  TapeContext many = ctx;
  ReadChain few = read_chain(layout, ia, 6, 1);
  few.chain.oriented = true;
  many.placements.assign(5000, ctx.placements[1]);
  EXPECT_FALSE(m.can_accept_context(few.glyphs, few.chain, few.chain, many));
}

// The head at the fork of route main under the hard suite's conditions
// (a frame of bench/decode_suite's head/warehouse_05mm/hard): an occluder
// leaves 19 glyphs of main read in one piece, too few alone; the branch
// beside it says where main is, and the frame fixes where it did not.
// A head hard-suite frame on route main rendered again from its pose and
// seed, and the check that a decode of it is a fix on main within 0.5 mm.
SuiteFrame head_hard_frame(unsigned seed, double s_mm, double lateral_mm, double yaw_deg) {
  const Camera cam = read_camera(gen::testing::source_dir() + "/examples/cameras/head.json");
  return suite_frame(warehouse_05mm_layout(), cam, "hard", seed, {"main", s_mm, lateral_mm, 100, yaw_deg, 90, 0});
}
void expect_fix_on_main(const Fix& f, const nlohmann::json& truth) {
  ASSERT_EQ(f.status, "fix") << f.reason;
  EXPECT_EQ(f.route, "main");
  EXPECT_NEAR(f.s_mm, truth["s_mm"].get<double>(), 0.5);
  EXPECT_NEAR(f.lateral_mm, truth["lateral_mm"].get<double>(), 0.5);
}

TEST(TapeContext, ForkUnderHardConditionsFixesWithTheOtherTape) {
  const gen::Layout& layout = warehouse_05mm_layout();
  const auto [img, truth] = head_hard_frame(3924834141u, 4096.1075193268152, -1.7790632289718138, 90.581016162787591);
  const Fix f = Decoder(layout, std::nullopt).decode(img);
  ASSERT_NO_FATAL_FAILURE(expect_fix_on_main(f, truth));
  // The branch it was read beside is placed by the same match.
  ASSERT_FALSE(f.other_routes.empty());
  EXPECT_NE(f.other_routes.front(), "main");
  DecodeOptions alone;
  alone.tape_context = false;
  const Fix g = Decoder(layout, std::nullopt, alone).decode(img);
  EXPECT_EQ(g.status, "no_fix");
}

// The head under the hard suite's conditions (a frame of
// bench/decode_suite's head/warehouse_05mm/hard): an occluder cuts main
// into a near piece of 22 glyphs and a far piece of 5. The 22 predict the
// gap between cells (three placements, each refused at a third of the
// frame's budget by the foreign-tape rule); the 5 predict it at one cell.
// With both estimates (join_both_sides) the one placement both allow is
// tried, and the frame fixes; from the long piece's side alone, no_fix.
TEST(Join, GapEstimatedFromBothPieces) {
  const gen::Layout& layout = warehouse_05mm_layout();
  const auto [img, truth] = head_hard_frame(881184959u, 6043.6584661667184, -1.526021717712589, 87.18131410201002);
  const Fix f = Decoder(layout, std::nullopt).decode(img);
  ASSERT_NO_FATAL_FAILURE(expect_fix_on_main(f, truth));
  DecodeOptions one_side;
  one_side.join_both_sides = false;
  const Fix g = Decoder(layout, std::nullopt, one_side).decode(img);
  EXPECT_EQ(g.status, "no_fix");
  EXPECT_LT(g.symbols, f.symbols);
}

// The head hard-suite frame at the fork where the foreign-tape limit at
// 1e-3 gave a wrong fix. The cause: a 7-glyph piece of main matched beside
// the branch's 18 glyphs (tape_context.cc) at 12 placements, none of them
// its true one; where the branch's glyphs pinned the branch, main's 7
// glyphs alone told the placements apart, and the best one, a cell short,
// disagreed with 2 of them, which the rule took for misreads: s 1.9 mm off.
// With each placement's neighbours along main tried too
// (DecodeOptions::context_shift_a) the true placement is among them: the
// piece is refused (its neighbours differ from it in too few glyphs), and
// the frame fixes right from the other pieces.
TEST(TapeContext, EachPlacementsNeighboursAlongTheChainAreTried) {
  const gen::Layout& layout = warehouse_05mm_layout();
  const auto [img, truth] = head_hard_frame(871944755u, 4189.652031, -0.495471, 89.055877);
  DecodeOptions looser;
  looser.max_foreign_match = 1e-3;
  ASSERT_NO_FATAL_FAILURE(expect_fix_on_main(Decoder(layout, std::nullopt, looser).decode(img), truth));
  DecodeOptions found_only = looser;
  found_only.context_shift_a = 0;
  found_only.context_beside_joins = false;  // as it was then (the next test)
  const Fix f = Decoder(layout, std::nullopt, found_only).decode(img);
  ASSERT_EQ(f.status, "fix") << f.reason;
  EXPECT_GT(std::abs(f.s_mm - truth["s_mm"].get<double>()), 1.0);  // the wrong fix, half a pitch off
  EXPECT_GT(f.corrected, 0);
  for (const int bad : {-1, 9}) {
    DecodeOptions o;
    o.context_shift_a = bad;
    EXPECT_THROW(o.check(), InputError) << bad;
  }
}

// The same frame: at 1e-3 main's 18-glyph piece passes the foreign-tape
// rule joined to the 7 across the occluder (25 reads), so it had a join
// hypothesis and was not tried beside the branch (tape_context.cc), where
// it reads 36 glyphs; the join was refused, and the frame was fixed from
// the branch's side with 26. Tried beside the branch as well, under the
// same share of the frame's limits (context_beside_joins), it is fixed
// from the 36 as at 1e-4.
TEST(TapeContext, AChainWithOnlyJoinsIsTriedBesideTheOtherTapeToo) {
  const gen::Layout& layout = warehouse_05mm_layout();
  const auto [img, truth] = head_hard_frame(871944755u, 4189.652031, -0.495471, 89.055877);
  DecodeOptions looser;
  looser.max_foreign_match = 1e-3;
  const Fix f = Decoder(layout, std::nullopt, looser).decode(img);
  ASSERT_NO_FATAL_FAILURE(expect_fix_on_main(f, truth));
  EXPECT_GE(f.symbols, 36);
  DecodeOptions joins_alone = looser;
  joins_alone.context_beside_joins = false;
  const Fix g = Decoder(layout, std::nullopt, joins_alone).decode(img);
  ASSERT_NO_FATAL_FAILURE(expect_fix_on_main(g, truth));
  EXPECT_LT(g.symbols, f.symbols);
}

// The foreign-tape limit, rule (c) (DecodeOptions::max_foreign_match,
// decode --foreign-limit; docs/DECISIONS.md, 'The foreign-tape limit: 1e-3
// tried'). A head hard-suite frame whose chain reads 24 glyphs of main is
// refused by (c) at the default, 1e-4 (27 reads on the head's 9,748-glyph
// layout), and fixed right at 1e-3. And the head hard-suite frame at the
// fork where 1e-3 gave the first wrong fix in 41,400 suite frames (s 2.1 mm
// off with the camera file, 1.9 mm without, from 25 glyphs; its cause:
// TapeContext.EachPlacementsNeighboursAlongTheChainAreTried): at the
// default it reads 36 glyphs and fixes right, with and without the camera
// file. Both limits are checked by DecodeOptions::check().
TEST(Foreign, TheLimitDecidesHowFewGlyphsTellTheTape) {
  const gen::Layout& layout = warehouse_05mm_layout();
  const Camera cam = read_camera(gen::testing::source_dir() + "/examples/cameras/head.json");
  DecodeOptions looser;
  looser.max_foreign_match = 1e-3;
  {
    const auto [img, truth] = head_hard_frame(3879340457u, 12142.263494154875, -0.93623931752114897, 88.600842851304918);
    const Fix f = Decoder(layout, std::nullopt).decode(img);
    EXPECT_EQ(f.status, "no_fix");
    EXPECT_NE(f.reason.find("foreign"), std::string::npos) << f.reason;
    // The reason says how many this layout needs: 27 at the least (plan's
    // count, a share of 1), more where the frame's limits are split.
    int read = 0, needed = 0;
    ASSERT_EQ(std::sscanf(f.reason.c_str(), "too few glyphs to tell this tape from a foreign one: %d read, %d needed on this layout", &read, &needed), 2)
        << f.reason;
    EXPECT_EQ(read, f.symbols);
    EXPECT_GE(needed, foreign_min_reads(9748, 1e-4));
    EXPECT_GT(needed, read);
    ASSERT_NO_FATAL_FAILURE(expect_fix_on_main(Decoder(layout, std::nullopt, looser).decode(img), truth));
  }
  {
    const auto [img, truth] = head_hard_frame(871944755u, 4189.652031, -0.495471, 89.055877);
    for (const bool calibrated : {false, true}) {
      const Fix f = Decoder(layout, calibrated ? std::optional<Camera>(cam) : std::nullopt).decode(img);
      ASSERT_EQ(f.status, "fix") << calibrated << " " << f.reason;
      EXPECT_EQ(f.route, "main");
      EXPECT_NEAR(f.s_mm, truth["s_mm"].get<double>(), 0.2) << calibrated;
      EXPECT_GE(f.symbols, 30) << calibrated;
    }
  }
  for (const double bad_limit : {0.0, 1.0, -1e-3, std::nan("")}) {
    DecodeOptions bad;
    bad.max_foreign_match = bad_limit;
    EXPECT_THROW(bad.check(), InputError) << bad_limit;
    DecodeOptions bad_fill;
    bad_fill.fill_enough_foreign_match = bad_limit;
    EXPECT_THROW(bad_fill.check(), InputError) << bad_limit;
  }
}

// A forward hard-suite frame rendered again from its pose and seed.
SuiteFrame forward_hard_frame(unsigned seed, double s_mm, double lateral_mm, double yaw_deg) {
  const Camera cam = forward_camera();
  return suite_frame(warehouse_layout(), cam, "hard", seed, {"main", s_mm, lateral_mm, cam.mount->height_mm, yaw_deg, cam.mount->pitch_deg, 0});
}

// A fix on the truth's route within 3 mm of its s and lateral.
void expect_right_fix(const Fix& f, const nlohmann::json& truth) {
  ASSERT_EQ(f.status, "fix") << f.reason;
  EXPECT_EQ(f.route, truth["route"].get<std::string>());
  EXPECT_NEAR(f.s_mm, truth["s_mm"].get<double>(), 3);
  EXPECT_NEAR(f.lateral_mm, truth["lateral_mm"].get<double>(), 3);
}

// The decoder with `with` (by default, the default one) fixes the frame
// right; with `without` (a step turned off) it is no_fix, having read fewer glyphs.
void expect_fixed_only_by_the_step(const SuiteFrame& frame, const DecodeOptions& without, const gen::Layout& layout = warehouse_layout(),
                                   const DecodeOptions& with = DecodeOptions{}) {
  const Fix f = Decoder(layout, std::nullopt, with).decode(frame.image);
  ASSERT_NO_FATAL_FAILURE(expect_right_fix(f, frame.truth));
  const Fix g = Decoder(layout, std::nullopt, without).decode(frame.image);
  EXPECT_EQ(g.status, "no_fix");
  EXPECT_LT(g.symbols, f.symbols);
}

// A forward clean-suite frame at the start of the bend past s = 11 m, the
// principal point 105 mm off the tape: at a flat 0.25 px for every refined
// corner the guard would move the position by 2.45 mm, over the 2.4 mm
// limit, and refuse it; it errs 0.53 mm. By each glyph's module against
// the frame's edge width (1.6 px, sharp) the near glyphs' corners are taken
// to err less, the figure is under the limit and the fix is right. With a
// blur of 1.3 px (edges 3.3 px wide) the figure is the flat one again.
TEST(Guard, CornerErrorByTheFramesEdgeBlur) {
  const gen::Layout& layout = warehouse_layout();
  const Camera cam = forward_camera();
  const render::TrackPose pose{"main", 11292.230131059994, -3.0908732811429847, cam.mount->height_mm, -1.096543146866725, cam.mount->pitch_deg, 0};
  const SuiteFrame frame = suite_frame(layout, cam, "clean", 1, pose);
  const Fix f = Decoder(layout, std::nullopt).decode(frame.image);
  ASSERT_NO_FATAL_FAILURE(expect_right_fix(f, frame.truth));
  EXPECT_NEAR(f.lateral_mm, frame.truth["lateral_mm"].get<double>(), 1.0);
  EXPECT_LE(f.position_bias_mm, DecodeOptions{}.max_position_bias * layout.tape.pitch_mm());
  DecodeOptions flat;
  flat.corner_bias_by_blur = false;
  const Fix g = Decoder(layout, std::nullopt, flat).decode(frame.image);
  EXPECT_EQ(g.status, "no_fix");
  EXPECT_NE(g.reason.find("off the tape read: a corner error of 0.25 px"), std::string::npos) << g.reason;
  // The same view blurred: the flat figure.
  render::RenderOptions ro = suite_condition("clean", 1);
  ro.degrade.blur_sigma_px = 1.3;
  const cv::Mat blurred = rendered_frame(layout, cam, ro, pose).image;
  const Fix b = Decoder(layout, std::nullopt).decode(blurred), bf = Decoder(layout, std::nullopt, flat).decode(blurred);
  EXPECT_EQ(b.status, bf.status) << b.reason;
  EXPECT_DOUBLE_EQ(b.position_bias_mm, bf.position_bias_mm);
  for (double DecodeOptions::*field : {&DecodeOptions::corner_bias_sharp_px, &DecodeOptions::corner_bias_full_at_ratio}) {
    DecodeOptions bad;
    bad.*field = 0;
    EXPECT_THROW(bad.check(), InputError);
  }
  DecodeOptions above;
  above.corner_bias_sharp_px = 0.3;  // over corner_bias_refined_px
  EXPECT_THROW(above.check(), InputError);
}

// A forward hard-suite frame whose far glyphs, at 1-2.5 px a module under
// blur and JPEG, the samples do not read: with the small cells read by
// their pixels (fill_match_below_px) the chain reads enough to be fixed,
// right within a few mm; without, no_fix.
TEST(CellMatch, ForwardHardFrameFixesWithItsFarCellsReadByTheirPixels) {
  const gen::Layout& layout = warehouse_layout();
  const auto [img, truth] = forward_hard_frame(919693614u, 4591.3403326545995, -9.0436913226890177, -0.13099139087460188);
  const Fix f = Decoder(layout, std::nullopt).decode(img);
  ASSERT_NO_FATAL_FAILURE(expect_right_fix(f, truth));
  int matched = 0;
  for (const auto& g : f.glyphs) matched += g.matched;
  EXPECT_GT(matched, 0);
  DecodeOptions samples_only;
  samples_only.fill_match_below_px = 0;
  samples_only.tape_context = false;  // the chain alone (beside the branch, with context_shift_a, the shorter chain is fixed too)
  const Fix g = Decoder(layout, std::nullopt, samples_only).decode(img);
  EXPECT_EQ(g.status, "no_fix");
  for (const auto& r : g.glyphs) EXPECT_FALSE(r.matched);
}

// A forward hard-suite frame whose far piece lies past empty cells: the
// matching pass predicts the cells there from the 40 nearest glyphs
// (fill_match_extrapolate_glyphs), which land on them; from the 8 nearest,
// small and a few pitches apart, the prediction drifts off and the frame is
// no_fix.
TEST(Fill, FarCellsPredictedFromALongerStretchOfTheChain) {
  DecodeOptions short_baseline;
  short_baseline.fill_match_extrapolate_glyphs = short_baseline.fill_extrapolate_glyphs;
  expect_fixed_only_by_the_step(forward_hard_frame(3826582245u, 5939.8986694270252, 7.9862273634468508, -1.221042537993118), short_baseline);
}

// A forward hard-suite frame on a curve with an occluder across the tape:
// the far piece's cells, predicted by the bent strip through the near
// piece's glyphs (fill_match_arc), are read and the frame is fixed; by
// their homography the prediction runs off the bend and it is no_fix.
TEST(Fill, FarPieceOnACurvePredictedByTheBentStrip) {
  DecodeOptions homography;
  homography.fill_match_arc = false;
  expect_fixed_only_by_the_step(forward_hard_frame(4195360161u, 10607.309836710316, -5.6102348424279818, 1.6940872800094526), homography);
}

// A forward hard-suite frame with an occluder across the tape: cells right
// past a chain's last glyph, where its four nearest glyphs put them, are
// missed; read again where the longer baseline puts them
// (fill_retry_longer_baseline), the chain reads on and the frame is fixed.
// A forward hard-suite frame whose nearest glyphs, blurred and scratched,
// are mostly undetected: the gap after the one found is linked a cell
// short, and the chain past it reads a cell off. Counted again from the far
// side's glyphs (recount_from_far_side), it is fixed; from the near side
// alone, no_fix.
TEST(Fill, GapNearTheCameraCountedFromTheFarSide) {
  DecodeOptions near_only;
  near_only.recount_from_far_side = false;
  expect_fixed_only_by_the_step(forward_hard_frame(3355282631u, 10111.61601509004, 4.4330587972017721, -0.17022532182687033), near_only);
}

// A tape drawn in strong perspective (modules 5.8 px near, 2 px far) with
// an occluder over cells 17-21 and its far piece, cells 22 on, beyond: no
// cell there was detected. find_far_piece (far_piece.cc) finds the piece
// from the chain of cells 0-16 by its structure and reads it, every read at
// its own cell with the bit drawn there; with the far cells covered too, or
// in a view without perspective, it finds none.
TEST(FarPiece, FoundPastAnOccluderByItsStructure) {
  const GlyphTemplate& t = glyph_template("eh5");
  const int M = t.modules, P = t.pitch_modules;
  auto draw = [&](const cv::Matx33d& image_from_tape, int covered_from, int covered_to) {
    cv::Mat img(720, 1280, CV_8UC1, cv::Scalar(90));
    auto quad = [&](double u0, double v0, double u1, double v1, int grey) {
      std::vector<cv::Point> pts;
      for (const auto& [u, v] : {std::pair{u0, v0}, {u1, v0}, {u1, v1}, {u0, v1}}) {
        const cv::Point2d q = apply_homography(image_from_tape, u, v);
        pts.emplace_back(static_cast<int>(std::lround(q.x * 8)), static_cast<int>(std::lround(q.y * 8)));
      }
      cv::fillConvexPoly(img, pts, cv::Scalar(grey), cv::LINE_AA, 3);
    };
    quad(-8, -2, 40 * P, M + 2, 210);  // the tape's band
    for (int cell = 0; cell < 40; ++cell)
      for (int r = 0; r < M; ++r)
        for (int c = 0; c < M; ++c)
          if (t.inked((cell * 7) % 3 == 0, r, c)) quad(cell * P + c, r, cell * P + c + 1, r + 1, 40);
    quad(covered_from * P - 1.5, -4, covered_to * P + M + 1.5, M + 4, 90);  // the occluder
    cv::GaussianBlur(img, img, {0, 0}, 0.8);
    return img;
  };
  auto chain_of = [&](const cv::Matx33d& image_from_tape, std::vector<GlyphRead>& glyphs, std::map<int, int>& at) {
    for (int cell = 0; cell <= 16; ++cell) {
      GlyphRead g;
      for (int c = 0; c < 4; ++c) g.corners[static_cast<std::size_t>(c)] = apply_homography(image_from_tape, cell * P + kUnitSquare[c][0] * M, kUnitSquare[c][1] * M);
      g.centre = apply_homography(image_from_tape, cell * P + M / 2.0, M / 2.0);
      g.module_px = cv::norm(g.corners[1] - g.corners[0]) / M;
      g.bit = (cell * 7) % 3 == 0;
      g.confidence = 1;
      at[cell] = static_cast<int>(glyphs.size());
      glyphs.push_back(g);
    }
  };
  const CellReadOptions co{12, 3, true, 0.25, 0.5, 0, 0, 4, 128, 0.5};
  const cv::Matx33d perspective(0, 5.8, 600, -3, 0, 700, 0.004, 0, 1);  // (along, across) modules -> px
  std::vector<GlyphRead> glyphs;
  std::map<int, int> at;
  chain_of(perspective, glyphs, at);
  const auto piece = find_far_piece(draw(perspective, 17, 21), glyphs, at, t, FarPieceOptions{}, co);
  ASSERT_GE(piece.size(), 3u);
  for (const auto& [cell, g] : piece) {
    EXPECT_GE(cell, 22);
    EXPECT_EQ(g.bit, (cell * 7) % 3 == 0 ? 1 : 0) << cell;
    EXPECT_LT(cv::norm(g.centre - apply_homography(perspective, cell * P + M / 2.0, M / 2.0)), 0.75 * g.module_px) << cell;
  }
  EXPECT_TRUE(find_far_piece(draw(perspective, 17, 39), glyphs, at, t, FarPieceOptions{}, co).empty());
  const cv::Matx33d downward(0, 5, 600, -5, 0, 700, 0, 0, 1);
  std::vector<GlyphRead> flat;
  std::map<int, int> flat_at;
  chain_of(downward, flat, flat_at);
  EXPECT_TRUE(find_far_piece(draw(downward, 17, 21), flat, flat_at, t, FarPieceOptions{}, co).empty());
}

// A forward hard-suite frame whose tape runs on past an occluder as glyphs
// of 1-2 px a module that the detector does not find and the fill's
// prediction across the covered cells misses: the far piece found by its
// structure (fill_far_piece) and joined under the frame's budget fixes it;
// without, no_fix with fewer glyphs read.
TEST(Fill, FarPiecePastAnOccluderJoinsTheChain) {
  DecodeOptions without;
  without.fill_far_piece = false;
  const SuiteFrame frame = forward_hard_frame(1501930012u, 11265.38269227451, 2.5250724926321553, 0.73930335108007839);
  expect_fixed_only_by_the_step(frame, without);
  const Fix f = Decoder(warehouse_layout(), std::nullopt).decode(frame.image);
  EXPECT_TRUE(std::any_of(f.glyphs.begin(), f.glyphs.end(), [](const GlyphRead& g) { return g.far_piece && g.confidence >= 0.25; }));
}

// A downward hard-suite frame over the loop with an occluder across the
// tape: the near piece's fill read on across it onto the far piece's cells,
// so the two chains overlapped and were not joined, each too short alone
// (19 glyphs read). With the shorter chain's overrun cut
// (fill_cut_overruns) chain_join.cc joins them and the frame fixes, right.
TEST(Fill, OverrunOntoTheFarPieceCut) {
  DecodeOptions no_cut;
  no_cut.fill_cut_overruns = false;
  expect_fixed_only_by_the_step(suite_frame(loop_layout(), down_camera(), "hard", 3810279185u, {"loop", 7542.9104234159049, -3.7261351888823229, 400, 93.023037012975863, 90, 0}),
                                no_cut, loop_layout());
}

// A forward moderate-suite frame on a curve: its far piece of 4 glyphs,
// past a gap, lies 9 modules off the line the near piece's end homography
// predicts, so no join is tried and the near piece's 31 glyphs fix it,
// right. Predicted by the bent strip through the same glyphs instead (tried
// on 2026-12-22), the far piece was placed at cells 37-39, one of them
// read with one error of four (a wrong placement agrees so by chance five
// times in 16) while the true placement lay outside them: its glyphs pulled
// the fix 12.9 mm off, a wrong fix.
TEST(Join, ShortFarPieceOffTheLineIsNotJoined) {
  const Camera cam = forward_camera();
  const auto [img, truth] =
      suite_frame(warehouse_layout(), cam, "moderate", 3743241522u, {"main", 10441.395066, -0.472387, cam.mount->height_mm, 2.912347, cam.mount->pitch_deg, 0});
  const Fix f = Decoder(warehouse_layout(), std::nullopt).decode(img);
  ASSERT_NO_FATAL_FAILURE(expect_right_fix(f, truth));
  EXPECT_NEAR(f.s_mm, truth["s_mm"].get<double>(), 0.5);
}

// A forward hard-suite frame on a curve whose principal point lies 80-odd
// mm off the tape read: the detected glyphs' outlines alone, near the
// camera, extrapolate the position past the guard (no_fix, "the principal
// point is ... off the tape read"); with the cells the fill read far ahead
// on the bend in the fit (position_from_fill_cells) it is fixed, right
// within a few mm. (Since the bent strip joins the tape's pieces across the
// bend, join_bent_strip, their outlines hold it too: that join is left out
// here.)
TEST(Decode, PositionFarOffACurveHeldByTheFillCells) {
  const SuiteFrame frame = forward_hard_frame(94016437u, 10571.482266438925, 5.417399486380269, -2.8719974018304812);
  const Fix f = Decoder(warehouse_layout(), std::nullopt).decode(frame.image);
  ASSERT_NO_FATAL_FAILURE(expect_right_fix(f, frame.truth));
  EXPECT_LE(f.position_sigma_mm, 0.1 * warehouse_layout().tape.pitch_mm());
  DecodeOptions outlines;
  outlines.position_from_fill_cells = false;
  outlines.join_bent_strip = false;
  const Fix g = Decoder(warehouse_layout(), std::nullopt, outlines).decode(frame.image);
  EXPECT_EQ(g.status, "no_fix");
  EXPECT_NE(g.reason.find("off the tape read"), std::string::npos) << g.reason;
}

// Without the straddle check (DecodeOptions::fill_straddle_check): with
// it the frame is fixed without the retry too.
TEST(Fill, CellMissedByTheFourNearestReadAgainByTheLongerBaseline) {
  const SuiteFrame frame = forward_hard_frame(2248451284u, 5930.2320574382793, -7.4820682479910934, 2.4214912803699926);
  DecodeOptions unchecked;
  unchecked.fill_straddle_check = false;
  DecodeOptions once = unchecked;
  once.fill_retry_longer_baseline = false;
  expect_fixed_only_by_the_step(frame, once, warehouse_layout(), unchecked);
  DecodeOptions checked_once;
  checked_once.fill_retry_longer_baseline = false;
  ASSERT_NO_FATAL_FAILURE(expect_right_fix(Decoder(warehouse_layout(), std::nullopt, checked_once).decode(frame.image), frame.truth));
}

// Four forward hard-suite frames at a branch with an occluder across both
// tapes, which the decoder once fixed 17-31 mm wrong: a chain read past the
// occluder onto the wrong stretch, and the best placement beside the other
// tape followed that stretch, with 5-14 errors gathered in the rest. The
// errors cluster (4-7 in 8 consecutive reads; the 2,148 right matches of
// the same run had at most 1), so the match is refused: no wrong fix, and
// without the test (cluster_reads 0) at least one of the four is wrong.
// That was with the placements beside the other tape as found; with each
// one's neighbours along the chain tried too (context_shift_a, tape_context.cc)
// the three of them wrong without it now hold their true placement, which
// matches with no error, and all four are fixed right even without the test.
TEST(Decode, MatchWhoseErrorsClusterIsRefused) {
  const gen::Layout& layout = warehouse_layout();
  struct Frame {
    unsigned seed;
    double s, lateral, yaw;
  };
  const Frame frames[] = {{128051113u, 3826.636509, 8.168177, -1.534498},
                          {4193611295u, 4066.085986, -6.880125, -2.236973},
                          {2684028118u, 4120.685435, 0.046434, 2.689432},
                          {3566326496u, 4179.843969, -1.916356, 0.966033}};
  DecodeOptions unchecked;
  unchecked.cluster_reads = 0;
  unchecked.context_shift_a = 0;
  DecodeOptions unchecked_shifted;
  unchecked_shifted.cluster_reads = 0;
  int wrong_unchecked = 0;
  for (const Frame& fr : frames) {
    const auto [img, truth] = forward_hard_frame(fr.seed, fr.s, fr.lateral, fr.yaw);
    const double pitch = layout.tape.pitch_mm();
    auto wrong = [&](const Fix& f) {
      return f.status == "fix" && std::hypot(f.x_mm - truth["x_mm"].get<double>(), f.y_mm - truth["y_mm"].get<double>()) > pitch / 2;
    };
    const Fix f = Decoder(layout, std::nullopt).decode(img);
    EXPECT_FALSE(wrong(f)) << fr.s << ": " << f.s_mm << " against " << truth["s_mm"].get<double>();
    wrong_unchecked += wrong(Decoder(layout, std::nullopt, unchecked).decode(img));
    const Fix g = Decoder(layout, std::nullopt, unchecked_shifted).decode(img);
    EXPECT_EQ(g.status, "fix") << fr.s << ": " << g.reason;
    EXPECT_FALSE(wrong(g)) << fr.s << ": " << g.s_mm << " against " << truth["s_mm"].get<double>();
  }
  EXPECT_GE(wrong_unchecked, 1);
}

// Errors counted along a chain: the most among any `run` consecutive reads.
TEST(WindowMatcher, ClusteredErrorsCountsTheWorstStretch) {
  const gen::Layout& layout = warehouse_layout();
  const DecodeOptions o;
  const WindowMatcher m(layout, o);
  const auto& route = layout.routes.front();
  const std::uint64_t first = route.first_index + 100;
  const auto bits = layout.sequence().generate_packed(first, 30);
  std::vector<GlyphRead> glyphs(30);
  Chain chain;
  chain.oriented = true;
  for (int p = 0; p < 30; ++p) {
    glyphs[static_cast<std::size_t>(p)].bit = MSequence::packed_bit(bits, static_cast<std::uint64_t>(p));
    glyphs[static_cast<std::size_t>(p)].confidence = 0.9;
    chain.glyph.push_back(p);
    chain.offset.push_back(p);
  }
  EXPECT_EQ(m.clustered_errors(glyphs, chain, 0, first, false), 0);
  // Two misreads far apart: one in any 8.
  glyphs[3].bit ^= 1;
  glyphs[20].bit ^= 1;
  EXPECT_EQ(m.clustered_errors(glyphs, chain, 0, first, false), 1);
  // Three within 8 reads (an erasure between them does not count).
  glyphs[22].bit ^= 1;
  glyphs[25].bit ^= 1;
  glyphs[21].confidence = 0;
  EXPECT_EQ(m.clustered_errors(glyphs, chain, 0, first, false), 3);
  EXPECT_EQ(m.clustered_errors(glyphs, chain, 0, first, false, 4), 2);
}

// A forward hard-suite frame on the bend whose outlines' fit is degenerate
// (the guard's sensitivity 1e9 mm): refined, its corners gave a plausible
// fit (1.4 mm) that put the position 12.7 mm off, a wrong fix at 24 mm
// pitch. The refined corners are a second chance only for an outline fit
// within refine_guard_ratio of the guard's limits; without that limit the
// wrong fix comes back.
TEST(Decode, NoSecondChanceForADegenerateOutlineFit) {
  const gen::Layout& layout = warehouse_layout();
  const auto [img, truth] = forward_hard_frame(3218338783u, 9976.274346, 8.955935, -0.901318);
  const Fix f = Decoder(layout, std::nullopt).decode(img);
  EXPECT_EQ(f.status, "no_fix");
  EXPECT_NE(f.reason.find("the position would be extrapolated"), std::string::npos) << f.reason;
  DecodeOptions unlimited;
  unlimited.refine_guard_ratio = 1e12;
  unlimited.estimate_lens = false;  // the fit as it was: a lens fitted to its degenerate corners moves it 6.7 mm off instead
  const Fix g = Decoder(layout, std::nullopt, unlimited).decode(img);
  ASSERT_EQ(g.status, "fix") << g.reason;
  // Wrong as the black-box suites count it: the floor point more than half a pitch off.
  EXPECT_GT(std::hypot(g.x_mm - truth["x_mm"].get<double>(), g.y_mm - truth["y_mm"].get<double>()), 0.5 * layout.tape.pitch_mm());
}

// A forward hard-suite frame whose detected glyphs fall into short chains
// and whose longest chain no E glyph orients: filled in the frame it was
// given, which runs against the tape, every E read turned (an erasure) and
// only H glyphs were left. The fill turns it round (fill_reorient) and
// reads the E glyphs; the fix is right. (Which way such a chain is given
// follows its H glyphs' corner order, a tie between two turns of the same
// grid; the frame was found again when the grid's sampling changed.)
TEST(Fill, UnorientedChainTurnedRoundWhereItsEGlyphsReadTurned) {
  const gen::Layout& layout = warehouse_layout();
  const auto [img, truth] = forward_hard_frame(411091722u, 2708.4335678040929, -3.8661936292627672, -0.40751252853402953);
  const Fix f = Decoder(layout, std::nullopt).decode(img);
  ASSERT_NO_FATAL_FAILURE(expect_right_fix(f, truth));
  EXPECT_NE(f.window.find('1'), std::string::npos);
  DecodeOptions as_given;
  as_given.fill_reorient = false;
  const Fix g = Decoder(layout, std::nullopt, as_given).decode(img);
  EXPECT_EQ(g.status, "no_fix");
  int e_read = 0;
  for (const auto& r : g.glyphs) e_read += r.bit == 1 && r.confidence >= as_given.min_confidence;
  EXPECT_EQ(e_read, 0);
}

// A forward hard-suite frame on a bend: 8 glyphs near the camera, an
// occluder, then 20 glyphs on round the bend. The far piece's end
// homography puts the near piece 9.5 modules off its centre line, so no
// join was tried and the 20 alone are too few for the wrong-fix bound; the
// bent strip through the far piece's glyphs there (tape_arc.cc) puts the
// near piece on its line, and joined they fix it. Without the straddle
// check (DecodeOptions::fill_straddle_check), which came later: the far
// piece's last cell before the occluder, predicted half a pitch short of
// where the next glyph lies, reads as an H there; with the check it holds
// none, and the frame is no_fix.
TEST(Join, AcrossAnOccluderOnABendByTheBentStrip) {
  const SuiteFrame frame = forward_hard_frame(2469741762u, 10888.205595263633, -6.2989153070457391, 2.9709517013288744);
  DecodeOptions unchecked;
  unchecked.fill_straddle_check = false;
  const Fix f = Decoder(warehouse_layout(), std::nullopt, unchecked).decode(frame.image);
  ASSERT_NO_FATAL_FAILURE(expect_right_fix(f, frame.truth));
  EXPECT_EQ(Decoder(warehouse_layout(), std::nullopt).decode(frame.image).status, "no_fix");
  DecodeOptions straight = unchecked;
  straight.join_bent_strip = false;
  const Fix g = Decoder(warehouse_layout(), std::nullopt, straight).decode(frame.image);
  EXPECT_EQ(g.status, "no_fix");
  EXPECT_NE(g.reason.find("too few glyphs for a trustworthy fix"), std::string::npos) << g.reason;
}

// The frame of Join.ShortFarPieceOffTheLineIsNotJoined with the gap
// predicted from 8 pitches of the near piece: the bent strip places the
// 4-glyph far piece off its true cell, the bits accept it there (within
// the one error allowed) and its corners pull the fix 11 mm off. The floor
// homography of the near piece's glyphs puts the far piece's nearest glyph
// 0.9 pitch from where it shows, so the join is refused and the near piece
// alone fixes the frame, right.
TEST(Join, MisplacedFarPieceRefusedByTheLayout) {
  const Camera cam = forward_camera();
  const auto [img, truth] =
      suite_frame(warehouse_layout(), cam, "moderate", 3743241522u, {"main", 10441.395066, -0.472387, cam.mount->height_mm, 2.912347, cam.mount->pitch_deg, 0});
  DecodeOptions o;
  o.join_fit_pitches = 8;
  const Fix f = Decoder(warehouse_layout(), std::nullopt, o).decode(img);
  ASSERT_NO_FATAL_FAILURE(expect_right_fix(f, truth));
  EXPECT_NEAR(f.s_mm, truth["s_mm"].get<double>(), 0.5);
  // Without the layout's check, and without the grid check for small
  // cells (DecodeOptions::cell_max_shared_wrong; it came later, and it
  // erases enough of the far piece's cells that the join no longer pulls
  // the fix off): 11 mm off.
  o.join_layout_max_pitches = 0;
  const Fix h = Decoder(warehouse_layout(), std::nullopt, o).decode(img);
  ASSERT_NO_FATAL_FAILURE(expect_right_fix(h, truth));
  EXPECT_NEAR(h.s_mm, truth["s_mm"].get<double>(), 0.5);
  o.cell_max_shared_wrong = -1;
  const Fix h2 = Decoder(warehouse_layout(), std::nullopt, o).decode(img);
  ASSERT_NO_FATAL_FAILURE(expect_right_fix(h2, truth));
  EXPECT_NEAR(h2.s_mm, truth["s_mm"].get<double>(), 0.5);
  // ... and without the straddle check (fill_straddle_check, later again:
  // the far piece's cells a cell off lie half a pitch off at their far end).
  o.fill_straddle_check = false;
  const Fix g = Decoder(warehouse_layout(), std::nullopt, o).decode(img);
  ASSERT_EQ(g.status, "fix");
  EXPECT_GT(std::abs(g.s_mm - truth["s_mm"].get<double>()), 5);
}

// A forward moderate-suite frame (the one wrong fix of decode_suite 2300
// with the bent strip's joins and only the nearest glyph tested): a
// 3-glyph far piece past a gap on a bend, placed right at its first glyph
// (0.03 pitch from where the layout puts it) but with its 2nd and 3rd read
// a cell off within it. Joined, the bits agree (35 glyphs, no error) and
// the pieces' corners pull the floor point 12.5 mm off; the 2nd glyph lies
// 0.79 pitch from where the 1st's residual says, and the join is refused.
TEST(Join, FarPieceWithAGlyphMisplacedInItRefusedByTheLayout) {
  const Camera cam = forward_camera();
  const auto [img, truth] =
      suite_frame(warehouse_layout(), cam, "moderate", 2673466149u, {"main", 10509.239520, -1.915124, cam.mount->height_mm, -2.906231, cam.mount->pitch_deg, 0});
  const Fix f = Decoder(warehouse_layout(), std::nullopt).decode(img);
  ASSERT_NO_FATAL_FAILURE(expect_right_fix(f, truth));
  EXPECT_LT(std::hypot(f.x_mm - truth["x_mm"].get<double>(), f.y_mm - truth["y_mm"].get<double>()), 2);
  DecodeOptions unchecked;
  unchecked.join_layout_max_pitches = 0;
  const Fix g = Decoder(warehouse_layout(), std::nullopt, unchecked).decode(img);
  ASSERT_EQ(g.status, "fix");
  EXPECT_GT(std::hypot(g.x_mm - truth["x_mm"].get<double>(), g.y_mm - truth["y_mm"].get<double>()), 0.5 * warehouse_layout().tape.pitch_mm());
}


// Without a camera file, a downward camera beside a straight tape: the
// free homography takes the scale across the strip from the glyphs' width
// alone, and 100-140 mm off the warehouse's main straight (900 mm up) the
// guard refuses it; 60-140 mm off the loop (400 mm up) it passes but errs
// 0.1-1 mm across. The nominal pose (a pinhole at the image centre, fitted
// over a sweep of f and radial distortion, used where the point does not
// depend on them) takes the scale across from the pitch along: right within
// 0.2 mm along and 0.05 mm across at every one. On the head's distorted
// lens (k1 -0.12, no camera file) 10-30 mm off the tape it is right within
// 0.1 mm, where the homography errs 0.1-0.2 mm or is refused. A view tilted
// 15 degrees (pitch 75) is no downward view: the homography's answer, here
// no_fix, as without the nominal pose. (On the warehouse's 3 px modules the
// outlines read 0.4 px of growth that our renderer does not draw:
// taking it off (DecodeOptions::correct_outline_dilation, the default)
// moves the point across by 0.1-0.15 mm, a two-hundredth of the pitch;
// the figures above are with the outlines as seen.)
TEST(Decode, NominalPoseHoldsThePrincipalPointWithoutACameraFile) {
  render::RenderOptions ro;
  ro.supersample = 2;
  DecodeOptions homography, as_grown;
  homography.position_from_nominal_pose = false;
  homography.estimate_lens = false;  // the plain homography, which the head's lens (fitted from the tape) no longer bends
  homography.correct_outline_dilation = as_grown.correct_outline_dilation = false;
  struct Case {
    const gen::Layout* layout;
    const char* route;
    double s, lateral, height, pitch;
    bool homography_fixes;
  };
  for (const Case& c : {Case{&warehouse_layout(), "main", 3000, 100, 900, 90, false}, Case{&warehouse_layout(), "main", 3000, 140, 900, 90, false},
                        Case{&loop_layout(), "loop", 1500.3, 60, 400, 90, true}, Case{&loop_layout(), "loop", 1500.3, 140, 400, 90, true}}) {
    const render::Scene scene(*c.layout);
    const render::ViewGeometry view(down_camera(), render::camera_pose_from_track(*c.layout, {}, render::TrackPose{c.route, c.s, c.lateral, c.height, 90, c.pitch, 0}, "t"), {});
    const auto truth = render::view_truth(scene, view, "v");
    const cv::Mat img = render::render_view(scene, view, ro);
    const Fix a = Decoder(*c.layout, std::nullopt, as_grown).decode(img), b = Decoder(*c.layout, std::nullopt, homography).decode(img);
    ASSERT_EQ(a.status, "fix") << c.lateral << ": " << a.reason;
    EXPECT_NEAR(a.s_mm, truth["s_mm"].get<double>(), 0.2) << c.lateral;
    EXPECT_NEAR(a.lateral_mm, truth["lateral_mm"].get<double>(), 0.05) << c.lateral;
    EXPECT_LE(a.position_bias_mm, DecodeOptions{}.max_position_bias * c.layout->tape.pitch_mm());
    const Fix d = Decoder(*c.layout, std::nullopt).decode(img);
    ASSERT_EQ(d.status, "fix") << c.lateral << ": " << d.reason;
    EXPECT_NEAR(d.lateral_mm, truth["lateral_mm"].get<double>(), 0.2) << c.lateral;
    if (!c.homography_fixes) {
      EXPECT_EQ(b.status, "no_fix") << c.lateral;
      EXPECT_NE(b.reason.find("off the tape read"), std::string::npos) << b.reason;
    } else {
      ASSERT_EQ(b.status, "fix") << c.lateral << ": " << b.reason;
      EXPECT_GT(std::abs(b.lateral_mm - truth["lateral_mm"].get<double>()), 0.1) << c.lateral;  // what the pose mends
      EXPECT_GT(b.position_bias_mm, a.position_bias_mm) << c.lateral;
    }
  }
  const Camera head = read_camera(gen::testing::source_dir() + "/examples/cameras/head.json");
  const gen::Layout& layout = warehouse_05mm_layout();
  const render::Scene scene(layout);
  for (const double lateral : {10.0, 20.0, 30.0}) {
    const render::ViewGeometry view(head, render::camera_pose_from_track(layout, {}, render::TrackPose{"main", 3000.2, lateral, 100, 90, 90, 0}, "t"), {});
    const auto truth = render::view_truth(scene, view, "v");
    const cv::Mat img = render::render_view(scene, view, ro);
    const Fix a = Decoder(layout, std::nullopt).decode(img), b = Decoder(layout, std::nullopt, homography).decode(img);
    ASSERT_EQ(a.status, "fix") << lateral << ": " << a.reason;
    EXPECT_NEAR(a.s_mm, truth["s_mm"].get<double>(), 0.1) << lateral;
    EXPECT_NEAR(a.lateral_mm, truth["lateral_mm"].get<double>(), 0.1) << lateral;
    if (b.status == "fix") {
      EXPECT_GT(std::abs(b.lateral_mm - truth["lateral_mm"].get<double>()), 0.1) << lateral;
    }
  }
  const render::ViewGeometry tilted(down_camera(), render::camera_pose_from_track(warehouse_layout(), {}, render::TrackPose{"main", 3000, 100, 900, 90, 75, 0}, "t"), {});
  const cv::Mat img = render::render_view(render::Scene(warehouse_layout()), tilted, ro);
  const Fix a = Decoder(warehouse_layout(), std::nullopt).decode(img), b = Decoder(warehouse_layout(), std::nullopt, homography).decode(img);
  EXPECT_EQ(a.status, "no_fix");
  EXPECT_EQ(a.reason, b.reason);
  DecodeOptions bad;
  bad.nominal_pose_distortions = {0.7};
  EXPECT_THROW(bad.check(), InputError);
  bad = DecodeOptions{};
  bad.nominal_pose_max_f = 0.1;
  EXPECT_THROW(bad.check(), InputError);
}

// The outlines' growth taken off (decoder.cc's outline_dilation, on views
// drawn from the SPEC: tests/blackbox/spec_view_test.cc): its options are
// checked.
TEST(Decode, OutlineGrowthOptionsAreChecked) {
  DecodeOptions bad;
  bad.max_outline_dilation_px = -0.1;
  EXPECT_THROW(bad.check(), InputError);
  bad = DecodeOptions{};
  bad.max_dilation_sigma_px = 0;
  EXPECT_THROW(bad.check(), InputError);
  bad = DecodeOptions{};
  bad.dilation_deadband_px = -1;
  EXPECT_THROW(bad.check(), InputError);
  bad = DecodeOptions{};
  bad.correct_outline_dilation = false;
  EXPECT_NO_THROW(bad.check());
}

}  // namespace
}  // namespace guidepath::decode

namespace guidepath::decode {
namespace {

// The blur along the tape measured on a head frame's glyph edges
// (blur_measure.cc): next to none on a sharp frame and on one blurred alike
// in every direction, the blur's length where a linear blur runs along the
// tape, and next to none where the same blur runs across it.
TEST(Blur, MeasuresTheBlurAlongTheTapeOnly) {
  const gen::Layout& layout = warehouse_05mm_layout();
  const Camera cam = read_camera(gen::testing::source_dir() + "/examples/cameras/head.json");
  const render::Scene scene(layout);
  const render::ViewGeometry view(cam, render::camera_pose_from_track(layout, {}, render::TrackPose{"main", 3000.2, 1, 100, 91, 90, 0}, "b"), {});
  render::RenderOptions ro;
  ro.supersample = 2;
  const GlyphTemplate& t = glyph_template(layout.tape.template_name);
  const Decoder decoder(layout, std::nullopt);
  const Fix sharp_fix = decoder.decode(render::render_view(scene, view, ro));
  ASSERT_EQ(sharp_fix.status, "fix") << sharp_fix.reason;
  // The tape's image direction: the detected glyphs' column axes.
  cv::Point2d axis(0, 0);
  double module_px = 0;
  int n = 0;
  for (const GlyphRead& g : sharp_fix.glyphs) {
    if (g.sampled) continue;
    cv::Point2d d = g.corners[1] - g.corners[0];
    if (d.dot(axis) < 0) d = -d;
    axis += d;
    module_px += g.module_px;
    ++n;
  }
  ASSERT_GT(n, 10);
  module_px /= n;
  const double along_deg = std::atan2(axis.y, axis.x) * 180 / std::numbers::pi;
  const auto measured = [&](double length_px, double deg, double sigma_px) {
    render::RenderOptions o = ro;
    o.degrade.motion_blur_px = length_px;
    o.degrade.motion_blur_deg = deg;
    o.degrade.blur_sigma_px = sigma_px;
    const cv::Mat img = render::render_view(scene, view, o);
    const Fix f = decoder.decode(img);
    cv::Mat grey;
    EXPECT_TRUE(frame_grey(img, grey));
    return measure_tape_blur(grey, f.glyphs, t);
  };
  const TapeBlur sharp = measured(0, 0, 0);
  ASSERT_TRUE(sharp.measured);
  EXPECT_GE(sharp.glyphs, 6);  // of the 8 largest
  EXPECT_LT(sharp.along_px, 0.35 * module_px);
  EXPECT_LT(measured(0, 0, 1.2).along_px, 0.35 * module_px);  // the optics' blur widens both kinds of side alike
  for (const double modules : {1.0, 2.0}) {
    const double L = modules * module_px;
    const TapeBlur along = measured(L, along_deg, 0);
    ASSERT_TRUE(along.measured) << modules;
    EXPECT_NEAR(along.along_px, L, 0.25 * L) << modules << " modules along the tape";
    EXPECT_GT(along.edge_along_px, along.edge_across_px);
    EXPECT_LT(measured(L, along_deg + 90, 0).along_px, 0.35 * module_px) << modules << " modules across the tape";
  }
}

// The position under a motion blur along the tape: forward views (the
// example camera, no camera file) blurred by 8 px down the image, about the
// tape's direction there, 1.5-2 of the near glyphs' modules. With the
// measured blur the corners are refined where the edges stay in place and
// the cells blurred most are left out of the fit: s within 0.5 mm, 0.3 mm
// RMS; without, the E's backs move out and the position with them.
TEST(Blur, PositionUnderAMotionBlurAlongTheTape) {
  const gen::Layout& layout = warehouse_layout();
  const render::Scene scene(layout);
  const Camera cam = forward_camera();
  DecodeOptions before;
  before.refine_for_blur = false;
  before.position_cell_max_blur_modules = 0;
  const Decoder with(layout, std::nullopt), without(layout, std::nullopt, before);
  double sq_with = 0, sq_without = 0;
  int n = 0;
  for (const double s_mm : {2000.0, 2600.0, 3000.0, 3400.0, 4200.0, 5000.0}) {
    const render::ViewGeometry view(cam, render::camera_pose_from_track(layout, {}, render::TrackPose{"main", s_mm, 3, 400, 2, 40, 0}, "b"), {});
    render::RenderOptions ro;
    ro.degrade.motion_blur_px = 8;
    ro.degrade.motion_blur_deg = 90;
    const cv::Mat img = render::render_view(scene, view, ro);
    const double truth = render::view_truth(scene, view, "v")["s_mm"].get<double>();
    const Fix a = with.decode(img), b = without.decode(img);
    ASSERT_EQ(a.status, "fix") << s_mm << ": " << a.reason;
    EXPECT_GT(a.motion_blur_px, 6) << s_mm;
    EXPECT_LT(std::abs(a.s_mm - truth), 0.5) << s_mm;
    sq_with += std::pow(a.s_mm - truth, 2);
    if (b.status == "fix") sq_without += std::pow(b.s_mm - truth, 2);
    ++n;
  }
  // Measured: 0.17 mm RMS against 1.58 mm (pitch 24 mm).
  EXPECT_LT(std::sqrt(sq_with / n), 0.3);
  EXPECT_GT(std::sqrt(sq_without / n), 3 * std::sqrt(sq_with / n));
}

// How a cell read through the blur counts in the acceptance rule: as it
// would without blur up to blur_weak_modules of its modules, weak past
// them, by its samples or by its pixels; a detected glyph and a read past
// a scratch as before; the rule off, as before.
TEST(Blur, CellsReadThroughMoreBlurCountAsWeak) {
  DecodeOptions o;
  GlyphRead g;
  g.sampled = true;
  g.confidence = 0.9;
  g.module_px = 3;
  g.blur_modules = 0.9 * o.blur_weak_modules;
  EXPECT_EQ(acceptance_class(g, o), kSureRead);
  g.blur_modules = 1.1 * o.blur_weak_modules;
  EXPECT_EQ(acceptance_class(g, o), kWeakRead);
  g.confidence = 0.6;
  EXPECT_EQ(acceptance_class(g, o), kWeakRead);
  GlyphRead detected = g;
  detected.sampled = false;
  EXPECT_EQ(acceptance_class(detected, o), kOrdinaryRead);
  GlyphRead matched = g;  // read by its pixels at a statistic that makes it ordinary
  matched.matched = true;
  matched.statistic = 2 * o.matched_ordinary_statistic;
  EXPECT_EQ(acceptance_class(matched, o), kWeakRead);
  matched.blur_modules = 0.9 * o.blur_weak_modules;
  EXPECT_EQ(acceptance_class(matched, o), kOrdinaryRead);
  GlyphRead masked = g;  // read past a scratch: that class, blur or none
  masked.masked = true;
  EXPECT_EQ(acceptance_class(masked, o), kMaskedRead);
  DecodeOptions off = o;
  off.blur_weak_modules = 0;
  off.check();
  g.confidence = 0.9;
  EXPECT_EQ(acceptance_class(g, off), kSureRead);
  DecodeOptions bad = o;
  bad.blur_erase_modules = 0.5 * o.blur_weak_modules;
  EXPECT_THROW(bad.check(), InputError);
  DecodeOptions bad_cells = o;
  bad_cells.position_cell_max_blur_modules = -1;
  EXPECT_THROW(bad_cells.check(), InputError);
}

TEST(Lens, OptionsAreChecked) {
  DecodeOptions o;
  EXPECT_NO_THROW(o.check());
  DecodeOptions z = o, m = o, m2 = o;
  z.lens_min_z = 0;
  m.lens_max_shift = 0;
  m2.lens_max_shift = 0.6;
  EXPECT_THROW(z.check(), InputError);
  EXPECT_THROW(m.check(), InputError);
  EXPECT_THROW(m2.check(), InputError);
}

// The lens's radial distortion from the tape (lens_estimate.cc): a strip of
// glyph corners on the floor seen through a pinhole with k1 = -0.12 (the
// head's lens) across the frame at a slant; the fit finds the shift at the
// frame's corner that takes the lens off, surely; without a lens it finds
// none it can tell from zero.
TEST(Lens, RadialDistortionFromTheCornersOfAStraightStrip) {
  const double f = 1065, cx = 639.5, cy = 359.5, R = 0.5 * std::hypot(1280.0, 720.0);
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0, 0.1);
  for (const double k1 : {-0.12, 0.0}) {
    int told = 0;
    for (int trial = 0; trial < 20; ++trial) {
      std::vector<cv::Point2f> floor, seen;
      std::vector<double> sigma;
      // 34 glyphs, 2.5 mm square, 4 mm apart, the strip 30 degrees off the
      // image's x axis and 20 px off its centre; camera 100 mm up.
      const double a = 30 * std::numbers::pi / 180;
      for (int g = -17; g < 17; ++g)
        for (int c = 0; c < 4; ++c) {
          const double X = 4.0 * g + ((c == 1 || c == 2) ? 1.25 : -1.25), Y = (c < 2 ? 1.25 : -1.25) + 1.9;
          floor.emplace_back(static_cast<float>(X), static_cast<float>(Y));
          const double xn = (std::cos(a) * X - std::sin(a) * Y) / 100, yn = (std::sin(a) * X + std::cos(a) * Y) / 100;
          const double r2 = xn * xn + yn * yn, g1 = 1 + k1 * r2;
          seen.emplace_back(static_cast<float>(f * xn * g1 + cx + noise(rng)), static_cast<float>(f * yn * g1 + cy + noise(rng)));
          sigma.push_back(0.1);
        }
      cv::Point2d mean(0, 0);
      for (const auto& p : floor) mean += cv::Point2d(p.x, p.y);
      mean *= 1.0 / static_cast<double>(floor.size());
      std::vector<cv::Point2d> fr, im;
      for (std::size_t i = 0; i < floor.size(); ++i) {
        fr.emplace_back(floor[i].x - mean.x, floor[i].y - mean.y);
        im.emplace_back(seen[i].x, seen[i].y);
      }
      cv::Matx33d G;
      ASSERT_TRUE(fit_homography(fr.data(), im.data(), fr.size(), G));
      const LensEstimate e = estimate_radial_distortion(floor, seen, sigma, mean, G, {cx, cy}, R);
      ASSERT_TRUE(e.ok);
      EXPECT_LT(e.chi2_with, e.chi2_without + 1e-6);
      told += std::abs(e.d) >= DecodeOptions{}.lens_min_z * e.sigma_d;
      if (k1 != 0) {
        // The model's inverse to second order at the frame's corner:
        // r = r_d (1 - k1 r_d^2 + 3 k1^2 r_d^4 ...).
        const double c = std::pow(R / f, 2);
        EXPECT_NEAR(e.d, -k1 * c + 3 * k1 * k1 * c * c, 0.005) << trial;
      }
    }
    if (k1 != 0) EXPECT_EQ(told, 20);
    else EXPECT_EQ(told, 0);
  }
  // Taking it off is the model's own inverse to first order: a point at
  // the frame's corner moves out by d of its radius.
  const auto u = undistort_radial({cv::Point2f(1279.5f, 719.5f)}, 0.05, {cx, cy}, R);
  EXPECT_NEAR(std::hypot(u[0].x - cx, u[0].y - cy), 1.05 * R, 1e-3);
}

// The head without its camera file over a 0.5 mm tape crossing the frame at
// a slant, beside the tape and where the straight runs into the loop's
// bend: the position with the lens fitted from the tape against without.
TEST(Lens, HeadWithoutItsCameraFileAtASlant) {
  gen::GenOptions go;
  go.module_mm = 0.5;
  const gen::Layout layout = gen::build_layout(gen::read_path_file(gen::testing::source_dir() + "/examples/loop.json"), go);
  const render::Scene scene(layout);
  const Camera cam = read_camera(gen::testing::source_dir() + "/examples/cameras/head.json");
  DecodeOptions off;
  off.estimate_lens = false;
  const Decoder with(layout, std::nullopt), without(layout, std::nullopt, off);
  double worst_with = 0, worst_without = 0;
  for (const double s_mm : {1500.0, 2975.0, 2990.0, 3000.0}) {
    const render::ViewGeometry view(cam, render::camera_pose_from_track(layout, {}, render::TrackPose{"loop", s_mm, 3, 100, 120, 90, 0}, "l"), {});
    const cv::Mat img = render::render_view(scene, view, render::RenderOptions{});
    const auto truth = render::view_truth(scene, view, "v");
    const Fix a = with.decode(img), b = without.decode(img);
    ASSERT_EQ(a.status, "fix") << s_mm << ": " << a.reason;
    ASSERT_EQ(b.status, "fix") << s_mm << ": " << b.reason;
    EXPECT_GT(a.lens_shift, 0.04) << s_mm;  // -k1 (R / f)^2 = 0.057
    EXPECT_LT(a.lens_shift, 0.08) << s_mm;
    EXPECT_EQ(b.lens_shift, 0) << s_mm;
    const double ea = std::hypot(a.s_mm - truth["s_mm"].get<double>(), a.lateral_mm - truth["lateral_mm"].get<double>());
    const double eb = std::hypot(b.s_mm - truth["s_mm"].get<double>(), b.lateral_mm - truth["lateral_mm"].get<double>());
    worst_with = std::max(worst_with, ea);
    worst_without = std::max(worst_without, eb);
    EXPECT_LT(ea, 0.05) << s_mm;
  }
  // Measured: at most 0.024 mm against 0.32 mm.
  EXPECT_GT(worst_without, 0.15);
}

}  // namespace
}  // namespace guidepath::decode
