#include "gen/milestones.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <random>
#include <sstream>

#include "common/msequence.h"
#include "common/primitive.h"
#include "common/window_index.h"
#include "gen/gen_outputs.h"
#include "tests/gen/test_util.h"

namespace guidepath::gen {
namespace {

using testing::scratch;
using testing::source_dir;
using testing::spec_from;

// Compiles milestones.h with a small driver (cc -std=c99 -Wall -Wextra
// -Werror), feeds it windows and returns its answers "index route".
std::vector<std::string> run_header(const std::filesystem::path& dir, const std::vector<Window>& windows) {
  {
    std::ofstream d(dir / "driver.c");
    d << "#include <stdio.h>\n#include \"milestones.h\"\n"
         "int main(void) {\n  unsigned long w;\n"
         "  while (scanf(\"%lx\", &w) == 1) {\n    double s = 0.0;\n"
         "    const int64_t i = gp_index_of((uint32_t)w);\n"
         "    const int r = i < 0 ? -1 : gp_route_of(i, &s);\n"
         "    printf(\"%lld %d %.3f\\n\", (long long)i, r, s);\n  }\n  return 0;\n}\n";
  }
  const std::string cc = "cc -std=c99 -pedantic -Wall -Wextra -Werror -O2 -o " + (dir / "driver").string() + " " + (dir / "driver.c").string() +
                         " 2> " + (dir / "cc.log").string();
  EXPECT_EQ(std::system(cc.c_str()), 0) << "compile failed, see " << (dir / "cc.log");
  {
    std::ofstream in(dir / "windows.txt");
    for (Window w : windows) in << std::hex << w << "\n";
  }
  const std::string run = (dir / "driver").string() + " < " + (dir / "windows.txt").string() + " > " + (dir / "answers.txt").string();
  EXPECT_EQ(std::system(run.c_str()), 0);
  std::ifstream out(dir / "answers.txt");
  std::vector<std::string> lines;
  std::string line;
  while (std::getline(out, line)) lines.push_back(line);
  return lines;
}

std::string expected_line(const Layout& layout, const MilestoneTable& table, Window w) {
  const auto i = table.index_of(w, layout.sequence());
  char buf[128];
  if (!i) return "-1 -1 0.000";
  for (std::size_t r = 0; r < layout.routes.size(); ++r) {
    if (layout.routes[r].holds(*i)) {
      std::snprintf(buf, sizeof buf, "%llu %zu %.3f", static_cast<unsigned long long>(*i), r, layout.routes[r].s_of(*i, layout.tape.pitch_mm()));
      return buf;
    }
  }
  std::snprintf(buf, sizeof buf, "%llu -1 0.000", static_cast<unsigned long long>(*i));
  return buf;
}

TEST(MilestoneHeader, Order12EveryWindowOfTheWarehouse) {
  const Layout layout = build_layout(read_path_file(source_dir() + "/examples/warehouse.json"), GenOptions{});
  ASSERT_EQ(layout.order, 12);
  const auto dir = scratch("header12");
  write_milestone_files(layout, 64, dir);
  const MilestoneTable table = make_milestones(layout, 64);
  const MSequence& seq = layout.sequence();
  // Every window of the sequence: the route windows must give their index,
  // the rest whatever the library says (-1 where no milestone covers them).
  std::vector<Window> windows;
  for (std::uint64_t i = 0; i < seq.period(); ++i) windows.push_back(seq.window_at(i));
  windows.push_back(0);
  const auto got = run_header(dir, windows);
  ASSERT_EQ(got.size(), windows.size());
  std::size_t in_route = 0;
  for (std::size_t k = 0; k < windows.size(); ++k) {
    ASSERT_EQ(got[k], expected_line(layout, table, windows[k])) << "window " << std::hex << windows[k];
    for (const auto& r : layout.routes)
      if (k < seq.period() && r.holds(k)) {
        ++in_route;
        ASSERT_EQ(table.index_of(windows[k], seq).value_or(~0ULL), k);
      }
  }
  EXPECT_EQ(in_route, 1623u);
  std::filesystem::remove_all(dir);
}

TEST(MilestoneHeader, Order20RandomWindows) {
  GenOptions o;
  o.order = 20;
  const Layout layout = build_layout(spec_from(R"({"format": "guidepath-paths/1", "routes": [
      {"id": "a", "start": {"x": 0, "y": 0}, "segments": [{"line": 100000}]},
      {"id": "b", "first_index": 500000, "start": {"x": 0, "y": 1000}, "segments": [{"line": 50000}]}]})"),
                                     o);
  const auto dir = scratch("header20");
  write_milestone_files(layout, 64, dir);
  const MilestoneTable table = make_milestones(layout, 64);
  const MSequence& seq = layout.sequence();
  const auto dlog = make_indexer(seq, IndexMethod::dlog);
  std::mt19937_64 rng(20);
  std::vector<Window> windows;
  std::vector<std::uint64_t> truth;
  for (int k = 0; k < 100000; ++k) {
    std::uint64_t i;
    if (k % 2 == 0) {
      const auto& r = layout.routes[static_cast<std::size_t>(rng() % 2)];
      i = r.first_index + rng() % r.count;
    } else {
      i = rng() % seq.period();
    }
    windows.push_back(seq.window_at(i));
    truth.push_back(i);
  }
  const auto got = run_header(dir, windows);
  ASSERT_EQ(got.size(), windows.size());
  for (std::size_t k = 0; k < windows.size(); ++k) {
    ASSERT_EQ(got[k], expected_line(layout, table, windows[k]));
    if (k % 2 == 0) {
      ASSERT_EQ(std::stoull(got[k]), dlog->index_of(windows[k]));
    }
  }
  std::filesystem::remove_all(dir);
}

TEST(Milestones, CsvListsEveryTthWindow) {
  const Layout layout = build_layout(read_path_file(source_dir() + "/examples/loop.json"), GenOptions{});
  const MilestoneTable t = make_milestones(layout, 16);
  const std::string csv = milestones_csv(t);
  EXPECT_EQ(csv.rfind("window_hex,index\n0x001,0\n", 0), 0u);
  for (const auto& [w, i] : t.by_index) {
    EXPECT_EQ(i % 16, 0u);
    EXPECT_EQ(w, layout.sequence().window_at(i));
  }
  EXPECT_EQ(t.by_index.size(), (380 + 15) / 16);
}

}  // namespace
}  // namespace guidepath::gen
