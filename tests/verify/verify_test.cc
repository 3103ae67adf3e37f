// verify's pieces: the tape as laid (installation defects), per-frame cell
// observations on rendered views, the defect finder and its priors.
#include "verify/verify.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>

#include "common/error.h"
#include "render/installation.h"
#include "render/render_view.h"
#include "render/track_pose.h"
#include "tests/gen/test_util.h"

namespace guidepath::verify {
namespace {

const gen::Layout& warehouse() {
  static const gen::Layout l = gen::build_layout(gen::read_path_file(gen::testing::source_dir() + "/examples/warehouse.json"), gen::GenOptions{});
  return l;
}

// ctest runs each test as its own process, several at once: the file is
// named for the test that writes it (two tests sharing one name raced, and
// one read the other's half-written file).
std::string write_temp(const std::string& name, const std::string& text) {
  const auto p = std::filesystem::temp_directory_path() / (std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) + "_" + name);
  std::ofstream(p) << text;
  return p.string();
}

render::Installation install(const std::string& defects) {
  return render::read_installation(write_temp("gp_install_test.json", "{\"format\": \"guidepath-install/1\", \"defects\": [" + defects + "]}"), warehouse());
}

const gen::Glyph* find(const render::LaidTape& t, int route, std::uint64_t index) {
  for (const auto& g : t.glyphs)
    if (g.route == route && g.index == index) return &g;
  return nullptr;
}

TEST(Installation, ReversedStripTurnsItsGlyphsEndForEnd) {
  const auto& L = warehouse();
  const auto strips = render::layout_strips(L);
  const gen::Strip& s = strips.strips[4];  // strip 5
  const auto laid = render::lay_tape(L, install(R"({"type": "reversed", "strip": 5})"));
  const auto plain = render::lay_tape(L, {});
  ASSERT_EQ(laid.glyphs.size(), plain.glyphs.size());
  const gen::Glyph* first = find(laid, s.route, s.first);
  const gen::Glyph* last_orig = find(plain, s.route, s.last);
  ASSERT_TRUE(first && last_orig);
  // The first glyph now lies where the last one was, turned by 180 degrees.
  EXPECT_NEAR(first->pose.x_mm, last_orig->pose.x_mm, 1e-9);
  EXPECT_NEAR(first->pose.y_mm, last_orig->pose.y_mm, 1e-9);
  EXPECT_NEAR(std::remainder(first->pose.heading_rad - last_orig->pose.heading_rad - std::numbers::pi, 2 * std::numbers::pi), 0, 1e-9);
}

TEST(Installation, SwappedMissingShiftedAndDamaged) {
  const auto& L = warehouse();
  const auto strips = render::layout_strips(L);
  const gen::Strip &a = strips.strips[11], &b = strips.strips[26], &m = strips.strips[19], &sh = strips.strips[30];
  const auto laid = render::lay_tape(L, install(R"({"type": "swapped", "strip": 12, "with": 27}, {"type": "missing", "strip": 20},
      {"type": "shifted", "strip": 31, "shift_mm": 4}, {"type": "damaged", "route": "main", "index_from": 95, "damage": 0.7})"));
  const auto plain = render::lay_tape(L, {});
  // Strip 12's first glyph lies at strip 27's first cell and the other way round.
  EXPECT_NEAR(find(laid, a.route, a.first)->pose.x_mm, find(plain, b.route, b.first)->pose.x_mm, 1e-9);
  EXPECT_NEAR(find(laid, b.route, b.first)->pose.x_mm, find(plain, a.route, a.first)->pose.x_mm, 1e-9);
  // Strip 20 is gone, with its tape.
  for (std::uint64_t i = m.first; i <= m.last; ++i) EXPECT_EQ(find(laid, m.route, i), nullptr);
  ASSERT_EQ(laid.gaps.size(), 1u);
  EXPECT_DOUBLE_EQ(laid.gaps[0].s_from_mm, m.s_from_mm);
  // Strip 31 sits 4 mm further along (a straight: x grows with s).
  EXPECT_NEAR(find(laid, sh.route, sh.first)->pose.x_mm - find(plain, sh.route, sh.first)->pose.x_mm, 4, 1e-9);
  for (std::size_t k = 0; k < laid.glyphs.size(); ++k)
    EXPECT_EQ(laid.damage[k], laid.glyphs[k].route == 0 && laid.glyphs[k].index == 95 ? 0.7 : 0.0);
}

TEST(Installation, BadFilesAreRefusedWithTheEntry) {
  EXPECT_THROW(install(R"({"type": "reversed", "strip": 0})"), InputError);
  EXPECT_THROW(install(R"({"type": "swapped", "strip": 3, "with": 3})"), InputError);
  EXPECT_THROW(install(R"({"type": "shifted", "strip": 3})"), InputError);
  EXPECT_THROW(install(R"({"type": "damaged", "route": "nowhere", "index_from": 3})"), InputError);
  try {
    install(R"({"type": "reversed", "strip": 3}, {"type": "bent"})");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("defects[1]"), std::string::npos) << e.what();
  }
}

Camera cart() { return read_camera(gen::testing::source_dir() + "/examples/cameras/cart.json"); }

cv::Mat view_at(const render::Scene& scene, double s_mm) {
  const auto& L = scene.layout();
  render::RenderOptions ro;
  ro.supersample = 1;
  const Camera cam = cart();
  const render::ViewGeometry view(cam, render::camera_pose_from_track(L, {}, render::TrackPose{"main", s_mm, 0, 400, 0, 90, 0}, "t"), {});
  return render::render_view(scene, view, ro);
}

// One frame over a reversed strip: its cells read turned or misread, the
// others right; over the correct tape every cell reads right.
TEST(Verifier, ObservesTurnedCellsOfAReversedStrip) {
  const auto& L = warehouse();
  const Verifier v(L, std::nullopt);
  const render::Scene bad(L, render::lay_tape(L, install(R"({"type": "reversed", "strip": 5})")));
  const render::Scene good(L);
  // Strip 5 spans s = 1056..1320; the view centred 300 mm past it still shows it.
  const FrameResult fb = v.observe(0, "bad", view_at(bad, 1500));
  const FrameResult fg = v.observe(0, "good", view_at(good, 1500));
  ASSERT_TRUE(fb.fix) << fb.reason;
  ASSERT_TRUE(fg.fix) << fg.reason;
  int turned = 0, wrong_outside = 0, ok_good = 0;
  for (const auto& o : fb.cells) {
    const bool in5 = o.index >= 44 && o.index <= 54;
    if (in5 && o.code == CellCode::turned) ++turned;
    if (!in5 && o.code != CellCode::ok) ++wrong_outside;
  }
  for (const auto& o : fg.cells) ok_good += o.code == CellCode::ok;
  EXPECT_GE(turned, 2);
  EXPECT_EQ(wrong_outside, 0);
  EXPECT_EQ(ok_good, static_cast<int>(fg.cells.size()));
  EXPECT_GE(fg.cells.size(), 20u);
}

// A view holding a foreign strip: without a prior, too many glyphs disagree
// for the acceptance rule; with the drive's prior the same frame is placed
// right, and a prior far from the truth gives no fix at all.
TEST(DecodeNear, APriorPlacesAFrameTheFullRuleRefuses) {
  const auto& L = warehouse();
  const render::Scene scene(L, render::lay_tape(L, install(R"({"type": "foreign", "strip": 35, "from_strip": 50})")));
  const double s_mm = 9480;  // strip 35 spans 8976..9240 mm: its last cells at the view's edge
  const cv::Mat img = view_at(scene, s_mm);
  const decode::Decoder d(L, std::nullopt);
  const decode::Fix plain = d.decode(img);
  EXPECT_EQ(plain.status, "no_fix") << "s = " << plain.s_mm;
  const decode::Fix near = d.decode_near(img, {"main", s_mm - 10, 60});
  ASSERT_EQ(near.status, "fix") << near.reason;
  EXPECT_NEAR(near.s_mm, s_mm, 2);
  EXPECT_GT(near.corrected, 0);
  EXPECT_LE(near.wrong_fix_bound, 1e-9);
  EXPECT_EQ(d.decode_near(img, {"main", 8000, 60}).status, "no_fix");
  EXPECT_EQ(d.decode_near(img, {"nowhere", s_mm, 60}).status, "no_fix");
}

TEST(Verifier, PriorsInterpolateBetweenFixes) {
  const Verifier v(warehouse(), std::nullopt);
  std::vector<FrameResult> f(5);
  for (int k = 0; k < 5; ++k) f[static_cast<std::size_t>(k)].frame = k;
  f[0].fix = f[4].fix = true;
  f[0].route = f[4].route = 0;
  f[0].s_mm = 1000;
  f[4].s_mm = 1200;
  const auto p = v.priors(f);
  ASSERT_EQ(p.size(), 3u);
  EXPECT_EQ(p[1].first, 2);
  EXPECT_EQ(p[1].second.route, "main");
  EXPECT_NEAR(p[1].second.s_mm, 1100, 1e-9);
  // Tightest next to a fix, widest half way.
  EXPECT_LT(p[0].second.radius_mm, p[1].second.radius_mm);
  EXPECT_NEAR(p[0].second.radius_mm, p[2].second.radius_mm, 1e-9);
  EXPECT_LT(p[1].second.radius_mm, 100);
}

}  // namespace
}  // namespace guidepath::verify
