#include "gen/layout.h"

#include <gtest/gtest.h>

#include <fstream>
#include <set>
#include <sstream>

#include "common/error.h"
#include "common/msequence.h"
#include "gen/gen_outputs.h"
#include "tests/gen/test_util.h"

namespace guidepath::gen {
namespace {

using testing::scratch;
using testing::source_dir;
using testing::spec_from;

struct Row {
  std::uint64_t index;
  int bit;
  std::string route;
  double s;
  int printed;
};

std::vector<Row> read_symbols(const std::filesystem::path& file) {
  std::ifstream in(file);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "index,bit,route,s_mm,x_mm,y_mm,heading_deg,printed");
  std::vector<Row> rows;
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    std::string f[8];
    for (auto& x : f) std::getline(ss, x, ',');
    rows.push_back({std::stoull(f[0]), std::stoi(f[1]), f[2], std::stod(f[3]), std::stoi(f[7])});
  }
  return rows;
}

class ExampleTest : public ::testing::TestWithParam<std::string> {};

// symbols.csv against the sequence; disjoint ranges; every in-route window
// of n glyphs unique over the plant.
TEST_P(ExampleTest, SymbolsMatchSequenceAndWindowsAreUnique) {
  const std::string file = source_dir() + "/examples/" + GetParam();
  const Layout layout = build_layout(read_path_file(file), GenOptions{});
  const auto dir = scratch("example_" + GetParam());
  GenOutputOptions oo;
  oo.pdf = false;
  write_gen_outputs(layout, oo, dir);
  const auto rows = read_symbols(dir / "symbols.csv");
  const MSequence seq(layout.polynomial);
  std::map<std::string, std::vector<Row>> by_route;
  for (const auto& r : rows) {
    ASSERT_EQ(r.bit, seq.bit_at(r.index)) << "index " << r.index;
    by_route[r.route].push_back(r);
  }
  ASSERT_EQ(by_route.size(), layout.routes.size());
  // Disjoint index ranges.
  std::vector<std::pair<std::uint64_t, std::uint64_t>> ranges;
  for (const auto& r : layout.routes) ranges.emplace_back(r.first_index, r.first_index + r.count);
  std::sort(ranges.begin(), ranges.end());
  for (std::size_t k = 1; k < ranges.size(); ++k) EXPECT_LE(ranges[k - 1].second, ranges[k].first);
  // Windows from the file's bits.
  const int n = layout.order;
  std::set<std::string> seen;
  std::size_t windows = 0;
  for (const auto& [id, rs] : by_route) {
    for (std::size_t k = 1; k < rs.size(); ++k) ASSERT_EQ(rs[k].index, rs[k - 1].index + 1);
    for (std::size_t k = 0; k + static_cast<std::size_t>(n) <= rs.size(); ++k) {
      std::string w;
      for (int j = 0; j < n; ++j) w += static_cast<char>('0' + rs[k + static_cast<std::size_t>(j)].bit);
      ASSERT_TRUE(seen.insert(w).second) << "window " << w << " repeats (route " << id << ")";
      ++windows;
    }
  }
  EXPECT_GT(windows, 300u);
  std::filesystem::remove_all(dir);
}

INSTANTIATE_TEST_SUITE_P(Examples, ExampleTest, ::testing::Values("loop.json", "warehouse.json"));

// At a declared crossing the first route's tape lies on top: it keeps every
// glyph, and the second route's glyphs under it are left out. The warehouse
// declares main first at its three crossings.
TEST(Layout, WarehouseCrossingsLeaveOutTheLowerTapesGlyphs) {
  const Layout layout = build_layout(read_path_file(source_dir() + "/examples/warehouse.json"), GenOptions{});
  std::map<std::string, const RouteLayout*> r;
  for (const auto& x : layout.routes) r[x.id] = &x;
  EXPECT_TRUE(r["main"]->omitted.empty());
  EXPECT_FALSE(r["aisle1"]->omitted.empty());
  EXPECT_FALSE(r["aisle2"]->omitted.empty());
  EXPECT_FALSE(r["branch"]->omitted.empty());
  EXPECT_TRUE(r["dock"]->omitted.empty());
  // aisle1 crosses main at right angles: its glyphs are left out exactly
  // where their square comes within half a band of main's centreline.
  int near = 0;
  for (const auto& g : layout_glyphs(layout)) {
    if (layout.routes[static_cast<std::size_t>(g.route)].id != "aisle1") continue;
    const TrackPoint m = r["main"]->geometry.project(g.pose.x_mm, g.pose.y_mm);
    if (m.distance_mm > 40) continue;
    ++near;
    EXPECT_EQ(g.printed, m.distance_mm >= 27 / 2.0 + 7.5) << "aisle1 glyph " << g.index << " at distance " << m.distance_mm;
  }
  EXPECT_GE(near, 3);
}

// The order of a crossing's routes says which tape is on top.
TEST(Layout, CrossingOrderSaysWhichTapeKeepsItsGlyphs) {
  for (const bool a_on_top : {true, false}) {
    const std::string crossing = a_on_top ? R"(["a", "b"])" : R"(["b", "a"])";
    const auto spec = spec_from(R"({"format": "guidepath-paths/1", "routes": [
        {"id": "a", "start": {"x": 0, "y": 0}, "segments": [{"line": 1200}]},
        {"id": "b", "start": {"x": 600, "y": -600, "heading": 90}, "segments": [{"line": 1200}]}],
        "crossings": [{"routes": )" + crossing + "}]}");
    const Layout l = build_layout(spec, GenOptions{});
    EXPECT_EQ(l.routes[0].omitted.empty(), a_on_top);
    EXPECT_EQ(l.routes[1].omitted.empty(), !a_on_top);
  }
}

TEST(Layout, OrderAutoAndExplicitRanges) {
  const auto spec = spec_from(R"({"format": "guidepath-paths/1", "routes": [
      {"id": "a", "start": {"x": 0, "y": 0}, "segments": [{"line": 2400}]},
      {"id": "b", "first_index": 10, "start": {"x": 0, "y": 100}, "segments": [{"line": 240}]},
      {"id": "c", "start": {"x": 0, "y": 200}, "count": 5, "segments": [{"line": 240}]}]})");
  const Layout l = build_layout(spec, GenOptions{});
  EXPECT_EQ(l.routes[0].count, 100u);
  EXPECT_EQ(l.routes[1].first_index, 10u);  // asked for
  EXPECT_EQ(l.routes[0].first_index, 20u);  // first free range that holds 100
  EXPECT_EQ(l.routes[2].first_index, 120u);  // next free one after a: file order is kept
  EXPECT_EQ(l.routes[2].count, 5u);
  EXPECT_EQ(l.order, 8);  // 120 indices: 127 * 0.75 < 120 <= 255 * 0.75
}

TEST(Layout, JsonRoundTrip) {
  const Layout a = build_layout(read_path_file(source_dir() + "/examples/warehouse.json"), GenOptions{});
  const Layout b = layout_from_json(layout_to_json(a), "layout.json");
  ASSERT_EQ(a.routes.size(), b.routes.size());
  EXPECT_EQ(a.polynomial, b.polynomial);
  for (std::size_t k = 0; k < a.routes.size(); ++k) {
    EXPECT_EQ(a.routes[k].first_index, b.routes[k].first_index);
    EXPECT_EQ(a.routes[k].omitted, b.routes[k].omitted);
    EXPECT_NEAR(a.routes[k].geometry.length_mm(), b.routes[k].geometry.length_mm(), 1e-9);
  }
  auto j = layout_to_json(a);
  j["format"] = "guidepath-layout/9";
  EXPECT_THROW(layout_from_json(j, "layout.json"), InputError);
}

// A layout written from SPEC §3 by another program: the fill as the SPEC's
// example abbreviates it, the polynomial as taps alone, the length rounded.
TEST(Layout, ReadsTheSpecsWaysOfWritingTheSequence) {
  const Layout a = build_layout(read_path_file(source_dir() + "/examples/warehouse.json"), GenOptions{});
  const nlohmann::json full = layout_to_json(a);
  for (const std::string fill : {"0...01", "0\u202601", "00...001", "000000000001"}) {
    auto j = full;
    j["sequence"]["fill"] = fill;
    EXPECT_EQ(layout_from_json(j, "layout.json").polynomial, a.polynomial) << fill;
  }
  for (const std::string fill : {"1...0", "0...11", "0... 01", "100000000000", "0000000000001", "0000...0000000001"}) {
    auto j = full;
    j["sequence"]["fill"] = fill;
    try {
      layout_from_json(j, "layout.json");
      ADD_FAILURE() << "accepted fill " << fill;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("layout.json: sequence.fill"), std::string::npos) << e.what();
    }
  }
  auto taps_only = full;
  taps_only["sequence"].erase("polynomial");
  EXPECT_EQ(layout_from_json(taps_only, "layout.json").polynomial, a.polynomial);
  auto rounded = full;
  rounded["routes"][0]["length_mm"] = std::round(a.routes[0].geometry.length_mm() * 10) / 10;
  EXPECT_NO_THROW(layout_from_json(rounded, "layout.json"));
  rounded["routes"][0]["length_mm"] = a.routes[0].geometry.length_mm() + 1;
  EXPECT_THROW(layout_from_json(rounded, "layout.json"), InputError);
}

// Each refusal names the place and the reason.
void expect_refusal(const std::string& json, const std::string& needle, GenOptions o = {}) {
  try {
    build_layout(spec_from(json), o);
    ADD_FAILURE() << "accepted: " << json;
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos);
  }
}

TEST(LayoutRefusals, RadiusTooSmall) {
  expect_refusal(R"({"format": "guidepath-paths/1", "routes": [{"id": "a", "start": {"x": 0, "y": 0},
      "segments": [{"line": 500}, {"arc": {"radius": 20, "angle": 90}}]}]})",
                 "test.json: routes[0].segments[1]: radius 20.0 mm is too small for the tape");
  // The same radius is fine with 1 mm modules.
  GenOptions o;
  o.module_mm = 1;
  EXPECT_NO_THROW(build_layout(spec_from(R"({"format": "guidepath-paths/1", "routes": [{"id": "a", "start": {"x": 0, "y": 0},
      "segments": [{"line": 500}, {"arc": {"radius": 20, "angle": 90}}]}]})"), o));
  // The limit comes from the geometry: a one-module gap on the inside.
  TapeSpec t;
  const double rmin = minimum_radius_mm(t);
  EXPECT_GT(rmin, 25);
  EXPECT_LT(rmin, 40);
}

TEST(LayoutRefusals, TangentKinks) {
  expect_refusal(R"({"format": "guidepath-paths/1", "routes": [{"id": "a", "start": {"x": 0, "y": 0},
      "segments": [{"line": 500}, {"line_to": [1000, 100]}]}]})",
                 "routes[0].segments[1]: tangent kink of 11.31 degrees");
  expect_refusal(R"({"format": "guidepath-paths/1", "routes": [{"id": "a", "start": {"x": 0, "y": 0},
      "segments": [{"line": 500}, {"arc_to": [1000, 500], "center": [600, 500]}]}]})",
                 "routes[0].segments[1]: arc_to end point is 400.000 mm from the centre");
  expect_refusal(R"({"format": "guidepath-paths/1", "routes": [{"id": "a", "start": {"x": 0, "y": 0},
      "segments": [{"line": 500}, {"arc_to": [600, -8.2762530298219], "center": [600, 600]}]}]})",
                 "routes[0].segments[1]: tangent kink of -9.46 degrees at the start of arc_to");
}

TEST(LayoutRefusals, SelfOverlap) {
  // A spiral-free self-crossing: out, a U-turn of radius 200 and back across.
  expect_refusal(R"({"format": "guidepath-paths/1", "routes": [{"id": "hook", "start": {"x": 0, "y": 0},
      "segments": [{"line": 1000}, {"arc": {"radius": 200, "angle": 270}}, {"line": 1000}]}]})",
                 "route 'hook' overlaps itself");
}

TEST(LayoutRefusals, UndeclaredOverlapBetweenRoutes) {
  const std::string two = R"({"format": "guidepath-paths/1", "routes": [
      {"id": "a", "start": {"x": 0, "y": 0}, "segments": [{"line": 1000}]},
      {"id": "b", "start": {"x": 500, "y": -500, "heading": 90}, "segments": [{"line": 1000}]}])";
  expect_refusal(two + "}", "routes 'a' (s = ");
  expect_refusal(two + "}", "declare a crossing");
  EXPECT_NO_THROW(build_layout(spec_from(two + R"(, "crossings": [{"routes": ["a", "b"]}]})"), GenOptions{}));
  // Parallel tapes closer than one band width.
  expect_refusal(R"({"format": "guidepath-paths/1", "routes": [
      {"id": "a", "start": {"x": 0, "y": 0}, "segments": [{"line": 1000}]},
      {"id": "b", "start": {"x": 0, "y": 20}, "segments": [{"line": 1000}]}]})",
                 "centrelines 20.0 mm apart, the tapes need 27.0 mm");
}

TEST(LayoutRefusals, MoreGlyphsThanTheSequenceHas) {
  GenOptions o;
  o.order = 5;  // 31 windows
  expect_refusal(R"({"format": "guidepath-paths/1", "routes": [{"id": "long", "start": {"x": 0, "y": 0},
      "segments": [{"line": 2400}]}]})",
                 "more glyphs than the sequence has left", o);
  expect_refusal(R"({"format": "guidepath-paths/1", "routes": [{"id": "a", "start": {"x": 0, "y": 0}, "count": 50,
      "segments": [{"line": 240}]}]})",
                 "routes[0].count: 50 glyphs need 1200.0 mm");
  expect_refusal(R"({"format": "guidepath-paths/1", "routes": [
      {"id": "a", "first_index": 0, "start": {"x": 0, "y": 0}, "segments": [{"line": 240}]},
      {"id": "b", "first_index": 5, "start": {"x": 0, "y": 100}, "segments": [{"line": 240}]}]})",
                 "routes[1].first_index: indices 5..14 overlap route 'a'");
}

TEST(LayoutRefusals, BadFiles) {
  try {
    parse_json_text("{\n  \"format\": \"guidepath-paths/1\",\n  \"routes\": [,]\n}", "plant.json");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("plant.json:3:14: invalid JSON", 0), 0u) << e.what();
  }
  // A number past the range of a double is the parser's other error (found
  // by fuzz_readers: it escaped as nlohmann's out_of_range).
  try {
    parse_json_text("{\n  \"format\": \"guidepath-paths/1\",\n  \"width\": 1037e3871290036\n}", "plant.json");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), "plant.json:3:12: invalid JSON: the number 1037e3871290036 is too large for a double; write a finite number");
  }
  expect_refusal(R"({"format": "guidepath-paths/2", "routes": []})", "is not one this version reads");
  expect_refusal(R"({"format": "guidepath-paths/1", "routes": [{"id": "a", "start": {"x": 0}, "segments": [{"line": 1}]}]})",
                 "routes[0].start.y: missing");
  expect_refusal(R"({"format": "guidepath-paths/1", "routes": [{"id": "a", "start": {"x": 0, "y": 0}, "segments": [{"spiral": 1}]}]})",
                 "routes[0].segments[0]: unknown segment");
  expect_refusal(R"({"format": "guidepath-paths/1", "routes": [{"id": "a", "start": {"x": 0, "y": 0}, "segments": [{"line": 100}]}],
      "crossings": [{"routes": ["a", "zz"]}]})",
                 "crossings[0].routes: no route with id 'zz'");
}

}  // namespace
}  // namespace guidepath::gen
