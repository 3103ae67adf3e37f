// Views of tapes made from SPEC §1-§4 alone, as another program would make
// them (tests/blackbox/spec_drawing.h: its own sequence generator, the
// SPEC's glyph pictures as text, glyph placement and the camera, and a
// layout file holding only the keys SPEC §3 lists). Nothing of gen's or
// render's drawing is used, so a convention that the decoder and our
// renderer share but the SPEC does not (a mirrored glyph, the fill, the
// offset, a sign) fails here.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <numbers>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "common/camera.h"
#include "decode/decoder.h"
#include "gen/layout.h"
#include "tests/blackbox/spec_drawing.h"

namespace {

using guidepath::decode::Decoder;
using guidepath::decode::DecodeOptions;
using guidepath::decode::Fix;

using namespace guidepath::spec_drawing;

struct Case {
  const char* what;
  SpecTape tape;
  double cam_s, cam_lateral, cam_yaw_from_track_deg, h_mm, pitch_deg, f_px;
  double max_s_error_mm, max_lateral_error_mm;
  Drawing how = {};
  double cx = -1, cy = -1;       // the camera's principal point (-1: the image centre)
  std::array<double, 5> dist{};  // and lens; decoded without a camera file only where there is none
  int width = 1280, height = 720;
  DecodeOptions options = {};
};

// The camera stands over (cam_s, cam_lateral), turned cam_yaw from the
// direction of increasing index; for an oblique view its principal point
// looks further along.
SpecCamera camera_of(const Case& c) {
  double h = 0;
  const cv::Point2d foot = c.tape.route.at(c.cam_s, &h) + c.cam_lateral * cv::Point2d(-std::sin(h), std::cos(h));
  return SpecCamera{c.width, c.height, c.f_px, foot.x, foot.y, c.h_mm, h * 180 / kPi + c.cam_yaw_from_track_deg, c.pitch_deg, c.cx, c.cy, c.dist};
}

void expect_reads(const Case& c) {
  SCOPED_TRACE(c.what);
  const SpecTape& t = c.tape;
  const guidepath::gen::Layout layout = guidepath::gen::layout_from_json(spec_layout(t), "spec_layout.json");
  const SpecCamera cam = camera_of(c);
  const bool plain = c.cx < 0 && c.cy < 0 && c.dist == std::array<double, 5>{};
  const cv::Mat img = spec_view(t, cam, c.how);
  const cv::Point2d seen = cam.principal_floor();
  const cv::Point2d truth = t.route.track(seen);
  // The direction of increasing index at the principal point: the track
  // frame's s axis there (the tangent at its foot on the route), as it
  // appears in the image. Off a curve in an oblique view this differs from
  // the tape's own direction at the foot by several degrees.
  double hs;
  t.route.at(truth.x, &hs);
  const cv::Point2d a = cam.project(seen), b = cam.project(seen + cv::Point2d(std::cos(hs), std::sin(hs)));
  const double angle = std::atan2(-(b.y - a.y), b.x - a.x) * 180 / kPi;
  const std::uint64_t index = t.first_index + static_cast<std::uint64_t>(std::floor((truth.x - t.offset_mm) / t.pitch() + 0.5));

  // The camera block (SPEC §4): its nadir in track coordinates, height,
  // yaw from the direction of increasing index counter-clockwise, pitch
  // below the horizontal, roll 0; from a camera file, and self-calibrated
  // where the view shows perspective.
  auto expect_camera = [&](const Fix& f, const char* how) {
    SCOPED_TRACE(how);
    ASSERT_TRUE(f.camera.has_value()) << f.self_calibration;
    const cv::Point2d nadir = t.route.track(cv::Point2d(cam.x, cam.y));
    EXPECT_NEAR(f.camera->s_mm, nadir.x, 0.01 * c.h_mm);
    EXPECT_NEAR(f.camera->lateral_mm, nadir.y, 0.01 * c.h_mm);
    EXPECT_NEAR(f.camera->x_mm, cam.x, 0.01 * c.h_mm);
    EXPECT_NEAR(f.camera->y_mm, cam.y, 0.01 * c.h_mm);
    EXPECT_NEAR(f.camera->height_mm, c.h_mm, 0.01 * c.h_mm);
    EXPECT_NEAR(std::remainder(f.camera->yaw_deg - c.cam_yaw_from_track_deg, 360.0), 0, 0.5);
    EXPECT_NEAR(f.camera->pitch_deg, c.pitch_deg, 0.5);
    EXPECT_NEAR(f.camera->roll_deg, 0, 0.5);
    // The pose comes with its predicted sigmas (from a camera file and
    // self-calibrated), and they hold its errors.
    EXPECT_GT(f.camera->rotation_sigma_deg, 0);
    EXPECT_GT(f.camera->nadir_sigma_mm, 0);
    EXPECT_GT(f.camera->height_sigma_mm, 0);
    EXPECT_LE(std::hypot(f.camera->s_mm - nadir.x, f.camera->lateral_mm - nadir.y), 4 * f.camera->nadir_sigma_mm + 1e-3 * c.h_mm);
    EXPECT_LE(std::abs(f.camera->height_mm - c.h_mm), 4 * f.camera->height_sigma_mm + 1e-3 * c.h_mm);
  };
  guidepath::Camera file = cam.file();
  file.mount = guidepath::CameraMount{c.h_mm, c.pitch_deg, 0};  // the camera sits exactly on it: the flat-earth model is exact
  for (const bool with_file : {false, true}) {
    if (!with_file && !plain) continue;  // the principal point and the lens are the camera file's
    SCOPED_TRACE(with_file ? "with a camera file" : "without a camera file");
    const Decoder decoder(layout, with_file ? std::optional<guidepath::Camera>(file) : std::nullopt, c.options);
    const Fix f = decoder.decode(img);
    ASSERT_EQ(f.status, "fix") << f.reason;
    EXPECT_EQ(f.route, "main");
    EXPECT_EQ(f.index, index);
    EXPECT_NEAR(f.s_mm, truth.x, c.max_s_error_mm);
    EXPECT_NEAR(f.lateral_mm, truth.y, c.max_lateral_error_mm);
    EXPECT_NEAR(std::remainder(f.track_angle_deg - angle, 360.0), 0, 0.5);
    EXPECT_NEAR(f.x_mm, seen.x, 2 * std::max(c.max_s_error_mm, c.max_lateral_error_mm));
    EXPECT_NEAR(f.y_mm, seen.y, 2 * std::max(c.max_s_error_mm, c.max_lateral_error_mm));
    if (with_file) {
      expect_camera(f, "calibrated");
      ASSERT_TRUE(f.flat_earth.has_value());
      const cv::Point2d nadir = t.route.track(cv::Point2d(cam.x, cam.y));
      EXPECT_NEAR(f.flat_earth->s_mm, nadir.x, 0.01 * c.h_mm);
      EXPECT_NEAR(f.flat_earth->lateral_mm, nadir.y, 0.01 * c.h_mm);
      EXPECT_NEAR(std::remainder(f.flat_earth->yaw_deg - c.cam_yaw_from_track_deg, 360.0), 0, 0.5);
    }
    else if (c.pitch_deg < 80) expect_camera(f, "self-calibrated");
    else EXPECT_FALSE(f.camera.has_value()) << "a camera looking straight down cannot see its focal length: " << f.to_json("x").dump();
  }
}

// The thesis' order 8 (x^8+x^4+x^3+x^2+1) on a line starting away from the
// origin, seen straight down, off the centre line and turned: lateral's and
// the track angle's signs, the offset and the index range.
TEST(SpecViews, DownwardOrder8DarkOnLight) {
  expect_reads({"order 8, downward", {8, 0x11d, {8, 4, 3, 2, 0}, 3, false, 0, 12, {250, -120, 30, 3000, 0, 0}}, 1500, 7, 75, 400, 90, 900, 0.15, 0.15});
}

// A calibrated camera file as OpenCV writes one: a principal point off the
// image centre and barrel distortion with tangential terms, the forward
// camera's oblique view and a reading head's.
TEST(SpecViews, CalibratedLensWithAnOffCentrePrincipalPoint) {
  Case forward{"order 12, forward, lens", {12, 0x1053, {12, 6, 4, 1, 0}, 3, false, 0, 12, {100, 50, 10, 4000, 0, 0}}, 2000, -6, 3, 400, 40, 900, 1.0, 1.0};
  forward.cx = 652.3;
  forward.cy = 347.8;
  forward.dist = {-0.21, 0.05, 0.0012, -0.0008, 0};
  expect_reads(forward);
  Case head{"order 12, head, lens", {12, 0x1053, {12, 6, 4, 1, 0}, 0.5, false, 0, 2, {0, 0, 0, 2000, 0, 0}}, 1001.3, 1, 92, 100, 90, 1065, 0.06, 0.06};
  head.cx = 631.1;
  head.cy = 366.4;
  head.dist = {-0.12, 0.03, 0, 0, 0};
  expect_reads(head);
}

// The same tape's glyphs printed straight on a white floor (no band to
// see), drawn without anti-aliasing or blur.
TEST(SpecViews, GlyphsOnAWhiteFloorWithHardEdges) {
  expect_reads({"order 8, on white, sharp", {8, 0x11d, {8, 4, 3, 2, 0}, 3, false, 0, 12, {250, -120, 30, 3000, 0, 0}}, 1500, -4, 100, 400, 90, 900, 0.2, 0.2, {225, false}});
}

// A tape darker than the floor around it: dark glyphs on a light tape laid
// on a white floor, and light glyphs on a dark tape on a black one, small
// in a large frame (3.25 px a module at 1920x1080). The threshold's local
// mean is then mostly the floor's, the tape's paper falls below it with its
// glyphs, and the code band comes out as one dark region. detect_glyphs
// splits it at its own grey level (split_region) and tries a window a
// third as wide (retry_window_scale); each alone reads these views, and
// with neither they are "no glyphs found".
TEST(SpecViews, TapeDarkerThanTheFloorInALargeFrame) {
  for (const bool light_on_dark : {false, true})
    for (const bool split : {false, true}) {
      Case c{light_on_dark ? "light on dark, black floor" : "dark on light, white floor",
             {12, 0x1053, {12, 6, 4, 1, 0}, 1, light_on_dark, 0, 4, {0, 0, 20, 3000, 0, 0}},
             1500, 2, 80, 400, 90, 1300, 0.2, 0.2, {light_on_dark ? 0 : 255, true}};
      c.width = 1920;
      c.height = 1080;
      c.options.split_dark_regions = split;
      if (split) c.options.retry_window_scale = 0;
      SCOPED_TRACE(split ? "split, no smaller window" : "smaller window, no split");
      expect_reads(c);
    }
}

// The other way round: a light tape on a black floor, printed in a grey
// ink (75), small in a large frame. The wide window's mean is mostly the
// floor's and falls below the ink, so the glyphs threshold as paper (there
// is nothing to split); detect_glyphs tries again with a window a third as
// wide (DecodeOptions::retry_window_scale): without that, "no glyphs
// found".
TEST(SpecViews, GreyInkOnATapeOnABlackFloorInALargeFrame) {
  Case c{"grey ink, black floor", {12, 0x1053, {12, 6, 4, 1, 0}, 1, false, 0, 4, {0, 0, 20, 3000, 0, 0}}, 1500, 2, 80, 400, 90, 1300, 0.2, 0.2, {5, true, 75}};
  c.width = 1920;
  c.height = 1080;
  expect_reads(c);
}

// A downward camera beside the tape, not over it: its principal point 15 mm
// off the centre line of a straight tape whose glyphs are 3 mm wide, small
// in the frame (3 px a module). The floor point is extrapolated from one narrow strip, and the
// outlines' corners (a systematic error of 0.5 px assumed: blur and the
// threshold) would move it by more than the guard allows, a tenth of a
// pitch. The refined corners (a quarter pixel) hold it within the limit,
// and so, without them, does the nominal pose (a pinhole fitted over a
// sweep of f and distortion: DecodeOptions::position_from_nominal_pose);
// with both off the same view is no_fix, "the position would be
// extrapolated".
TEST(SpecViews, DownwardCameraBesideTheTape) {
  Case c{"downward, beside the tape", {12, 0x1053, {12, 6, 4, 1, 0}, 0.6, false, 0, 4, {0, 0, 20, 3000, 0, 0}}, 1500, 15, 80, 200, 90, 1000, 0.2, 0.5};
  expect_reads(c);
  c.options.refine_when_extrapolated = false;
  expect_reads(c);
  c.options.position_from_nominal_pose = false;
  const guidepath::gen::Layout layout = guidepath::gen::layout_from_json(spec_layout(c.tape), "spec_layout.json");
  const Fix f = Decoder(layout, std::nullopt, c.options).decode(spec_view(c.tape, camera_of(c), c.how));
  EXPECT_EQ(f.status, "no_fix");
  EXPECT_NE(f.reason.find("the position would be extrapolated"), std::string::npos) << f.reason;
}

// cv::fillConvexPoly, as another program would draw the glyphs sharp,
// fills every pixel its polygon's edges touch: each glyph's ink grows by
// half a pixel all round, as ink spreads in print. 400 mm over a straight
// tape at 2.8 px a module with the principal point 40-45 mm beside it, the
// free homography takes that growth across the strip for a wider strip:
// the point moves by 2.5-2.8 mm and the guard refuses the view. The
// outlines' growth is seen along the strip (the glyphs' centres are a pitch
// apart whatever their outlines do), and taken off every corner
// (DecodeOptions::correct_outline_dilation) the view is read right within
// 0.1 mm; drawn smooth (4 x 4 samples a pixel: an eighth of a pixel of
// growth) hardly any is taken off.
TEST(SpecViews, SharpGlyphsGrownHalfAPixelBesideTheTape) {
  for (const double lateral : {15.0, 20.0})
    for (const bool smooth : {false, true}) {
      Case c{"sharp, beside the tape", {12, 0x1053, {12, 6, 4, 1, 0}, 1.5, false, 0, 6, {0, 0, 20, 3000, 0, 0}}, 1500, lateral, 70, 400, 86, 752, 0.15, 0.15, {239, smooth}};
      c.width = 1024;
      c.height = 768;
      SCOPED_TRACE(std::string(smooth ? "smooth" : "sharp") + ", camera " + std::to_string(lateral) + " mm off the tape");
      const guidepath::gen::Layout layout = guidepath::gen::layout_from_json(spec_layout(c.tape), "spec_layout.json");
      const SpecCamera cam = camera_of(c);
      const cv::Mat img = spec_view(c.tape, cam, c.how);
      const cv::Point2d truth = c.tape.route.track(cam.principal_floor());
      const Fix f = Decoder(layout, std::nullopt).decode(img);
      ASSERT_EQ(f.status, "fix") << f.reason;
      EXPECT_EQ(f.index, static_cast<std::uint64_t>(std::floor((truth.x - c.tape.offset_mm) / c.tape.pitch() + 0.5)));
      EXPECT_NEAR(f.s_mm, truth.x, c.max_s_error_mm);
      EXPECT_NEAR(f.lateral_mm, truth.y, c.max_lateral_error_mm);
      if (smooth) {
        EXPECT_GE(f.outline_growth_px, 0);
        EXPECT_LT(f.outline_growth_px, 0.15);
        continue;
      }
      // Half a pixel less the deadband (DecodeOptions::dilation_deadband_px).
      EXPECT_GT(f.outline_growth_px, 0.25);
      EXPECT_LT(f.outline_growth_px, 0.5);
      DecodeOptions as_seen;
      as_seen.correct_outline_dilation = false;
      const Fix g = Decoder(layout, std::nullopt, as_seen).decode(img);
      EXPECT_EQ(g.status, "no_fix");
      EXPECT_NE(g.reason.find("the position would be extrapolated"), std::string::npos) << g.reason;
    }
}

// Light glyphs on a dark tape laid on a floor as dark, sharp.
TEST(SpecViews, LightOnDarkOnADarkFloorWithHardEdges) {
  expect_reads({"order 12, light on dark, sharp", {12, 0x1053, {12, 6, 4, 1, 0}, 0.5, true, 200, 1, {0, 0, -90, 2000, 0, 0}}, 900, 1, 85, 100, 90, 1065, 0.06, 0.06, {30, false}});
}

// A reading head's small modules, light glyphs on a dark tape, a tape that
// starts at index 200 with its own offset.
TEST(SpecViews, ReadingHeadOrder12LightOnDark) {
  expect_reads({"order 12, head", {12, 0x1053, {12, 6, 4, 1, 0}, 0.5, true, 200, 1, {0, 0, -90, 2000, 0, 0}}, 900, -1.5, 95, 100, 90, 1065, 0.05, 0.05});
}

// A polynomial other than the default (x^10+x^7+1), the forward camera's
// oblique view of a curve.
TEST(SpecViews, ForwardViewOfACurveWithAnotherPolynomial) {
  expect_reads({"order 10, forward", {10, 0x481, {10, 7, 0}, 3, false, 40, 12, {0, 0, 0, 1000, 1500, 60}}, 1200, 5, -4, 400, 40, 900, 1.5, 1.5});
}

// The calibrated pose's sigmas (docs/DECISIONS.md, 'The camera pose's
// sigmas') say how well a view holds it: a downward
// camera over a straight tape holds its turn about the tape's axis only by
// the glyphs' width, so the same view of glyphs a sixth the size (3 mm and
// 0.5 mm modules, 400 mm up) has a rotation sigma several times larger;
// in both the turn's error (the optical axis's, and the image's up
// direction's on the floor) stays within three of it.
TEST(SpecViews, CalibratedPoseSigmasSayHowWellTheViewHoldsThePose) {
  double sigma[2] = {};
  for (const int k : {0, 1}) {
    Case c{k ? "0.5 mm modules" : "3 mm modules", {12, 0x1053, {12, 6, 4, 1, 0}, k ? 0.5 : 3.0, false, 0, k ? 2.0 : 12.0, {0, 0, 20, 3000, 0, 0}},
           1500, 3, 60, 400, 90, k ? 1600.0 : 900.0, 0.2, 0.2};
    c.width = 1920;
    c.height = 1080;
    SCOPED_TRACE(c.what);
    const guidepath::gen::Layout layout = guidepath::gen::layout_from_json(spec_layout(c.tape), "spec_layout.json");
    const SpecCamera cam = camera_of(c);
    const Fix f = Decoder(layout, cam.file(), c.options).decode(spec_view(c.tape, cam, c.how));
    ASSERT_EQ(f.status, "fix") << f.reason;
    ASSERT_TRUE(f.camera.has_value());
    sigma[k] = f.camera->rotation_sigma_deg;
    ASSERT_GT(sigma[k], 0);
    // The optical axis (straight down here) and the image's up direction
    // on the floor (yaw, which SPEC §4 takes for a camera looking down).
    EXPECT_LE(90 - f.camera->pitch_deg, 3 * sigma[k]);
    EXPECT_LE(std::abs(std::remainder(f.camera->yaw_deg - c.cam_yaw_from_track_deg, 360.0)), 3 * sigma[k]);
    const nlohmann::json j = f.to_json("x");
    EXPECT_TRUE(j["camera"].contains("rotation_sigma_deg"));
    EXPECT_TRUE(j["camera"].contains("nadir_sigma_mm"));
  }
  EXPECT_GT(sigma[1], 3 * sigma[0]) << sigma[0] << " " << sigma[1];
}

// A forward camera standing 300 mm before the tape's first glyph, reading
// its start: the camera's nadir is off the route, and its track
// coordinates continue along the start's tangent (s = -300 mm, not the
// route's end at 0 with the along-track part lost).
TEST(SpecViews, ForwardCameraBeforeTheTapesStart) {
  expect_reads({"before the start", {10, 0x409, {10, 3, 0}, 3, false, 100, 12, {50, -20, 30, 3000, 0, 0}}, -300, 8, 3, 400, 40, 900, 1.5, 1.5});
}

// DecodeOptions::fill_cross_check: an oblique view 45 degrees down, blurred
// (1.6 px), its far cells under 3 px a module. Predicted from the four
// nearest glyphs, sampled cells among them, two far cells read wrong and
// the frame is refused; each small cell read unsurely, read again where the
// bent strip through the chain's 40 nearest glyphs puts it (the surer read
// kept, neither where they differ), leaves none misread and the view fixes;
// so does the grid check for small cells (DecodeOptions::cell_max_shared_wrong
// under cell_max_shared_wrong_below_px), alone or with it.
TEST(SpecViews, FarCellsCheckedAgainstTheBentStrip) {
  Case c{"oblique, blurred far field", {9, 0x2a5, {9, 7, 5, 2, 0}, 3.05, false, 0, 12, {0, 0, 0, 4000, 0, 0}}, 1500, 0, 0, 900, 45, 2379, 5, 5, {60, true}};
  c.width = 1920;
  c.height = 1080;
  const SpecTape& t = c.tape;
  const guidepath::gen::Layout layout = guidepath::gen::layout_from_json(spec_layout(t), "spec_layout.json");
  const SpecCamera cam = camera_of(c);
  cv::Mat img = spec_view(t, cam, c.how);
  cv::GaussianBlur(img, img, cv::Size(), 1.6);
  const std::vector<int> bits = spec_sequence(t.order, t.mask, t.first_index + t.count());
  const cv::Point2d truth = t.route.track(cam.principal_floor());
  const std::uint64_t index = t.first_index + static_cast<std::uint64_t>(std::floor((truth.x - t.offset_mm) / t.pitch() + 0.5));
  // Reads (at min_confidence or more) misread against the printed bit of
  // the glyph whose centre is nearest in the image.
  const std::vector<cv::Point2d> centres = glyph_centres_in_image(t, cam);
  auto misread = [&](const Fix& f, const DecodeOptions& o) {
    int bad = 0;
    for (const auto& g : f.glyphs) {
      if (g.confidence < o.min_confidence) continue;
      double best;
      const std::size_t k = nearest_glyph(centres, g.centre, &best);
      if (best <= 2 * g.module_px) bad += bits[t.first_index + k] != g.bit;
    }
    return bad;
  };
  // Neither the cross-check nor the small cells' grid check
  // (cell_max_shared_wrong): misreads, no fix. Either alone, and both (the
  // default): the right fix, nothing misread.
  DecodeOptions plain, cross_checked, grid_checked, both;
  plain.fill_cross_check = false;
  plain.cell_max_shared_wrong = -1;
  cross_checked.cell_max_shared_wrong = -1;
  grid_checked.fill_cross_check = false;
  const Fix before = Decoder(layout, std::nullopt, plain).decode(img);
  EXPECT_EQ(before.status, "no_fix");
  EXPECT_GE(misread(before, plain), 1);
  for (const DecodeOptions& o : {cross_checked, grid_checked, both}) {
    const Fix after = Decoder(layout, std::nullopt, o).decode(img);
    ASSERT_EQ(after.status, "fix") << after.reason;
    EXPECT_EQ(after.index, index);
    EXPECT_NEAR(after.s_mm, truth.x, 0.1 * t.pitch());
    EXPECT_NEAR(after.lateral_mm, truth.y, 0.1 * t.pitch());
    EXPECT_EQ(misread(after, o), 0);
  }
}

// Glyphs of 2.6 px a module in a 1280 x 720 frame, blurred by 1.1 px, at
// low contrast with noise (spec_sweep's view 1883 of seed 4): at half
// resolution the glyphs' one-module gaps close and each glyph is a blob,
// so the detector finds almost none and the chain fill has nothing to
// start from. The frame is found again at full resolution, where it shows
// blobs of a small glyph's size (DecodeOptions::full_resolution_retry):
// the right fix; without the retry, no fix; with detect_scale 1 (every
// frame at full resolution) the same fix.
TEST(SpecViews, SmallBlurredGlyphsAreFoundAgainAtFullResolution) {
  const SpecTape t{8, 0x11d, {8, 4, 3, 2, 0}, 0.8, false, 1, 12.172, {478.77, 477.70, 207.51, 1619.20, 0, 0}};
  const SpecCamera cam{1280, 720, 1508.434, -480.378, -22.495, 469.439, 545.301, 86.358};
  const guidepath::gen::Layout layout = guidepath::gen::layout_from_json(spec_layout(t), "spec_layout.json");
  cv::Mat img = spec_view(t, cam, {207, false});
  // spec_sweep's photometric chain: blur, gamma, vignetting, contrast about
  // mid-grey, brightness, noise.
  cv::Mat f;
  img.convertTo(f, CV_32F, 1 / 255.0);
  cv::GaussianBlur(f, f, {0, 0}, 1.141);
  cv::pow(f, 1.496, f);
  for (int y = 0; y < f.rows; ++y)
    for (int x = 0; x < f.cols; ++x) {
      const double r2 = (std::pow((x - f.cols / 2.0) / (f.cols / 2.0), 2) + std::pow((y - f.rows / 2.0) / (f.rows / 2.0), 2)) / 2;
      f.at<float>(y, x) = static_cast<float>(f.at<float>(y, x) * (1 - 0.243 * r2));
    }
  f = f * (255 * 0.693) + (128 * (1 - 0.693) + 25.5);
  cv::Mat noise(f.size(), CV_32F);
  cv::RNG rng(1883);
  rng.fill(noise, cv::RNG::NORMAL, 0, 4.8);
  f += noise;
  f.convertTo(img, CV_8U);
  const cv::Point2d truth = t.route.track(cam.principal_floor());
  const std::uint64_t index = t.first_index + static_cast<std::uint64_t>(std::floor((truth.x - t.offset_mm) / t.pitch() + 0.5));
  DecodeOptions no_retry, full;
  no_retry.full_resolution_retry = false;
  full.detect_scale = 1;
  EXPECT_EQ(Decoder(layout, std::nullopt, no_retry).decode(img).status, "no_fix");
  for (const DecodeOptions& o : {DecodeOptions{}, full}) {
    const Fix fix = Decoder(layout, std::nullopt, o).decode(img);
    ASSERT_EQ(fix.status, "fix") << fix.reason;
    EXPECT_EQ(fix.index, index);
    EXPECT_NEAR(fix.s_mm, truth.x, 0.1 * t.pitch());
    EXPECT_NEAR(fix.lateral_mm, truth.y, 0.1 * t.pitch());
  }
}

}  // namespace
