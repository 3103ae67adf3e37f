// Black-box suites (conditions as data): pass thresholds per suite, a hard
// zero for wrong fixes. CI runs ci_frames per suite; bench/decode_suite the full set.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "common/camera.h"
#include "common/json_file.h"
#include "decode/decoder.h"
#include "gen/path_file.h"
#include "render/installation.h"
#include "render/track_pose.h"
#include "render/truth.h"
#include "tests/blackbox/profile_suite.h"
#include "tests/blackbox/rect_suite.h"
#include "tests/blackbox/suite.h"

namespace guidepath::blackbox {
namespace {

TEST(Blackbox, SuitesMeetTheirReadRatesWithZeroWrongFixes) {
  const auto results = run_suites(GUIDEPATH_SOURCE_DIR, 0, 2026);
  ASSERT_FALSE(results.empty());
  int wrong = 0;
  for (const auto& r : results) {
    std::string why;
    for (const auto& [reason, c] : r.reasons) why += reason + " x" + std::to_string(c) + "; ";
    EXPECT_GE(r.read_rate(), r.min_read_rate) << r.name << ": " << r.fixes << "/" << r.frames << " (" << why << ")";
    EXPECT_EQ(r.wrong, 0) << r.name << ": " << why;
    wrong += r.wrong;
    std::printf("%-28s %3d/%3d fixes, %d wrong, %d on another tape, rms s %.3f lat %.3f mm, median %.1f ms\n", r.name.c_str(), r.fixes,
                r.frames, r.wrong, r.other_tape, r.rms_s_mm, r.rms_lateral_mm, r.median_ms);
  }
  EXPECT_EQ(wrong, 0);
}

}  // namespace
}  // namespace guidepath::blackbox

namespace guidepath::blackbox {
namespace {

// Issue 5's calibrated forward camera on clean views: its nadir within 2 mm
// and its yaw within 0.1 degrees RMS, yawed by 10 degrees either way (where
// the narrow strip's weakly held rotation about its axis leaks into yaw;
// bench/selfcal_suite runs 200 frames of each).
TEST(PoseBlackbox, CalibratedForwardCameraNadirAndYaw) {
  auto rms = [](const std::vector<double>& v) {
    double m = 0;
    for (double x : v) m += x * x / static_cast<double>(v.size());
    return std::sqrt(m);
  };
  for (const double yaw : {10.0, -10.0}) {
    const CameraPoseResult r = run_camera_pose_suite(GUIDEPATH_SOURCE_DIR, "examples/cameras/forward.json", "clean", yaw, 25, 77u + static_cast<unsigned>(yaw + 20), true);
    std::printf("calibrated forward yaw %+.0f: %d/%d with pose, nadir RMS %.2f mm, yaw RMS %.3f deg\n", yaw, r.with_camera, r.frames, rms(r.nadir_mm),
                rms(r.yaw_err_deg));
    EXPECT_GE(r.with_camera, 21);
    ASSERT_FALSE(r.yaw_err_deg.empty());
    EXPECT_LE(rms(r.nadir_mm), 2.0);
    EXPECT_LE(rms(r.yaw_err_deg), 0.1);
  }
}

// `guidepath rect` on rendered, well-conditioned views (issue 6): the quad
// found in >= 95 % of them and the pose within the 0.5 px accuracy of CLC.md §9
// (f <= 1.5 %, aspect <= 0.6 %, rotation <= 0.4 deg, medians).
void expect_rect_suite(bool frame) {
  RectSuiteOptions o;
  o.views = 40;
  o.frame = frame;
  o.seed = frame ? 11 : 7;
  const RectSuiteResult r = run_rect_suite(o);
  std::printf("rect %-6s %d views, %d found, %d solved: f %.3f %%, aspect %.3f %%, rotation %.3f deg, corners %.3f px\n", frame ? "frame" : "plain", r.views,
              r.found, r.solved, 100 * median(r.f_err), 100 * median(r.aspect_err), median(r.rotation_deg), median(r.corner_err_px));
  EXPECT_GE(r.found, 0.95 * r.views);
  EXPECT_GE(r.solved, 0.95 * r.found);
  EXPECT_LE(median(r.f_err), 0.015);
  EXPECT_LE(median(r.aspect_err), 0.006);
  EXPECT_LE(median(r.rotation_deg), 0.4);
}

TEST(RectBlackbox, FilledRectangleOnAClutteredFloor) { expect_rect_suite(false); }
TEST(RectBlackbox, DockMarkerFrame) { expect_rect_suite(true); }

}  // namespace
}  // namespace guidepath::blackbox

namespace guidepath::blackbox {
namespace {

// decode's dock markers (issue 6): seen by the forward camera, with a camera
// file and without one (f from the marker, oblique views), never another
// marker or a position off by more than 100 mm.
// decode --profile and the flat-earth model (bench/profile_suite has the
// full table): the forward camera, calibrated, with its mount.
TEST(ProfileBlackbox, RampAheadReadFromTheProfileNotTheFlatEarthModel) {
  const auto r = run_profile_suite(GUIDEPATH_SOURCE_DIR, "clean", 10, 700, 2, 12, 5);
  EXPECT_GE(r.fixes, 10) << r.name;
  ASSERT_GT(r.points_on_ramp, 50);
  // The profile follows the 10 % ramp; the flat-earth model puts it on the floor.
  EXPECT_LT(r.profile_rms_z_ramp, 0.6 * r.flat_rms_z_ramp) << r.profile_rms_z_ramp << " vs " << r.flat_rms_z_ramp;
  EXPECT_LT(r.profile_rms_xy_ramp, 0.6 * r.flat_rms_xy_ramp) << r.profile_rms_xy_ramp << " vs " << r.flat_rms_xy_ramp;
  EXPECT_NEAR(r.grade_read_percent, 10, 3);
  // Neighbouring points do not saw-tooth.
  EXPECT_LT(r.profile_rms_dz, 6);
}

// The turn ahead: the main route's 1 m radius bend, near the camera within a
// few millimetres (far along a bend the glyphs are seen edge-on and the
// points scatter: bench/profile_suite).
TEST(ProfileBlackbox, TurnAheadFollowsTheBend) {
  const auto r = run_profile_suite(GUIDEPATH_SOURCE_DIR, "clean", 0, 700, 2, 10, 8, 0, 9700, 10900);
  EXPECT_GE(r.fixes, 8) << r.name;
  EXPECT_LT(r.profile_rms_xy_near, 8) << r.name;
  EXPECT_LT(r.flat_rms_xy, 3) << r.name;  // the floor is flat there: the flat-earth model is right
}

TEST(ProfileBlackbox, FlatEarthModelExactOnAFlatFloorAndHurtByRocking) {
  const auto flat = run_profile_suite(GUIDEPATH_SOURCE_DIR, "clean", 0, 700, 2, 10, 6);
  EXPECT_GE(flat.fixes, 9);
  EXPECT_LT(flat.profile_rms_z, 12);
  EXPECT_LT(flat.flat_rms_xy, 3);          // per glyph
  EXPECT_LT(flat.flat_nadir_rms_mm, 1.5);  // the camera's nadir, three unknowns with the mount known
  const auto rocked = run_profile_suite(GUIDEPATH_SOURCE_DIR, "clean", 0, 700, 2, 10, 7, 2.0);
  EXPECT_GE(rocked.fixes, 7);
  EXPECT_GT(rocked.flat_nadir_rms_mm, 20);  // 2 degrees of pitch the mount does not know
  EXPECT_LT(rocked.pnp_nadir_rms_mm, 5);    // PnP estimates the pitch
  EXPECT_LT(rocked.profile_rms_z, 12);      // and the profile's floor frame is the floor's, not the mount's
}

TEST(MarkerBlackbox, DockMarkerPoseWithAndWithoutACameraFile) {
  for (bool calibrated : {true, false}) {
    MarkerSuiteOptions o;
    o.views = 20;
    o.calibrated = calibrated;
    o.min_bearing_deg = calibrated ? 0 : 15;
    o.seed = calibrated ? 21 : 22;
    const MarkerSuiteResult r = run_marker_suite(GUIDEPATH_SOURCE_DIR, o);
    std::printf("markers %s: %d views, %d found, %d wrong, position %.2f mm, height %.3f %%\n", calibrated ? "calibrated" : "self-calibrated", r.views, r.found,
                r.wrong, median(r.position_mm), 100 * median(r.height_err));
    EXPECT_EQ(r.wrong, 0);
    EXPECT_GE(r.found, 0.9 * r.views);
    EXPECT_LE(median(r.position_mm), 5.0);
    EXPECT_LE(median(r.height_err), 0.01);
  }
}

}  // namespace
}  // namespace guidepath::blackbox

namespace guidepath::blackbox {
namespace {

// Views along the dock layout's route among clutter: a marker is reported
// only where one is in view, and then with the camera where it is.
TEST(MarkerBlackbox, NoFalseMarkersAlongTheRoute) {
  const std::string root = GUIDEPATH_SOURCE_DIR;
  const gen::Layout layout = gen::build_layout(gen::read_path_file(root + "/examples/dock.json"), gen::GenOptions{});
  const render::Scene scene(layout);
  const Camera cam = read_camera(root + "/examples/cameras/forward.json");
  const decode::Decoder decoder(layout, cam);
  int seen = 0;
  for (int k = 0; k < 16; ++k) {
    const render::TrackPose t{"approach", 150.0 + 190 * k, (k % 3 - 1) * 15.0, 400, (k % 5 - 2) * 4.0, 40, 0};
    render::RenderOptions ro;
    ro.clutter = true;
    ro.clutter_seed = 100 + static_cast<std::uint64_t>(k);
    ro.degrade.noise_sigma = 3;
    const render::ViewGeometry view(cam, render::camera_pose_from_track(layout, ro.floor, t, "t"), ro.floor);
    const decode::Fix f = decoder.decode(render::render_view(scene, view, ro));
    if (!f.marker) continue;
    ++seen;
    EXPECT_LT(std::hypot(f.marker->x_mm - view.pose().x_mm, f.marker->y_mm - view.pose().y_mm), 50) << "view " << k << " marker " << f.marker->id;
  }
  std::printf("markers along the route: %d of 16 views report one\n", seen);
}

}  // namespace
}  // namespace guidepath::blackbox

namespace guidepath::blackbox {
namespace {

// The thesis' two experiments (issue 5): an order-8 track read with at least
// 24 glyphs in view, and an obstacle hiding part of the track with one of
// the visible glyphs missed (unreadable) — the position still recovered.
gen::Layout order8_track() {
  const nlohmann::json paths = {{"format", "guidepath-paths/1"},
                                {"routes", {{{"id", "t8"}, {"start", {{"x", 0}, {"y", 0}, {"heading", 0}}}, {"segments", {{{"line", 5000}}}}}}}};
  gen::GenOptions o;
  o.order = 8;
  return gen::build_layout(gen::parse_path_spec(paths, "order8"), o);
}

TEST(ThesisExperiments, Order8TrackWithTwentyFourGlyphsInView) {
  const gen::Layout layout = order8_track();
  ASSERT_EQ(layout.order, 8);
  const render::Scene scene(layout);
  const Camera cam = read_camera(std::string(GUIDEPATH_SOURCE_DIR) + "/examples/cameras/cart.json");
  const decode::Decoder decoder(layout, std::nullopt);
  std::mt19937 rng(8);
  std::uniform_real_distribution<double> us(500, 4500), ul(-5, 5), uy(-3, 3);
  int fixes = 0;
  for (int k = 0; k < 20; ++k) {
    const render::TrackPose t{"t8", us(rng), ul(rng), cam.mount->height_mm, uy(rng), 90, 0};
    render::RenderOptions ro;
    ro.degrade.noise_sigma = 3;
    ro.degrade.blur_sigma_px = 0.7;
    const render::ViewGeometry view(cam, render::camera_pose_from_track(layout, ro.floor, t, "t"), ro.floor);
    const auto truth = render::view_truth(scene, view, "v");
    const decode::Fix f = decoder.decode(render::render_view(scene, view, ro));
    ASSERT_EQ(f.status, "fix") << f.reason;
    EXPECT_GE(f.symbols, 24);
    EXPECT_NEAR(f.s_mm, truth["s_mm"].get<double>(), 1.0);
    ++fixes;
  }
  EXPECT_EQ(fixes, 20);
}

TEST(ThesisExperiments, ObstacleAndAMissedGlyph) {
  const gen::Layout layout = order8_track();
  const Camera cam = read_camera(std::string(GUIDEPATH_SOURCE_DIR) + "/examples/cameras/cart.json");
  // The obstacle hides 5-6 cells in a row: the chains on either side are
  // joined only when the fill reads on through 8 empty cells (the default 5
  // leaves two halves of 15-20 glyphs, too few for the foreign-tape rule).
  decode::DecodeOptions dopt;
  dopt.fill_max_misses = 8;
  const decode::Decoder decoder(layout, std::nullopt, dopt);
  const double pitch = layout.tape.pitch_mm();
  int fixes = 0, wrong = 0;
  for (int k = 0; k < 12; ++k) {
    const double s = 800 + 290 * k;
    // The glyph under the principal point unreadable, and an obstacle over 15 % of the visible tape (with 30 %
    // the 17-20 glyphs left are too few for the foreign-tape rule of an order-8 sequence: no_fix, not a guess).
    render::Installation inst;
    render::InstallDefect d;
    d.type = "unreadable";
    d.route = "t8";
    d.index_from = d.index_to = static_cast<std::uint64_t>(std::lround((s - layout.routes[0].offset_mm) / pitch));
    d.damage = 1;
    inst.defects.push_back(d);
    const render::Scene scene(layout, render::lay_tape(layout, inst));
    render::RenderOptions ro;
    ro.degrade.noise_sigma = 3;
    ro.degrade.occlusion = 0.15;
    ro.degrade.seed = 40 + static_cast<std::uint64_t>(k);
    const render::TrackPose t{"t8", s, 0, cam.mount->height_mm, 0, 90, 0};
    const render::ViewGeometry view(cam, render::camera_pose_from_track(layout, ro.floor, t, "t"), ro.floor);
    const auto truth = render::view_truth(scene, view, "v");
    const decode::Fix f = decoder.decode(render::render_view(scene, view, ro));
    if (f.status != "fix") {
      std::printf("no_fix at s = %.0f: %s\n", s, f.reason.c_str());
      continue;
    }
    ++fixes;
    if (std::abs(f.s_mm - truth["s_mm"].get<double>()) > pitch / 2) ++wrong;
  }
  EXPECT_EQ(wrong, 0);
  EXPECT_GE(fixes, 11);
}

}  // namespace
}  // namespace guidepath::blackbox
