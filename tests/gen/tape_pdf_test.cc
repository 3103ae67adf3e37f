// tape.pdf is 1:1 and carries the right glyphs: rasterise a page with
// poppler's pdftoppm at 600 dpi, measure the module and read the bits back.
#include <gtest/gtest.h>

#include <fstream>
#include <vector>

#include "gen/gen_outputs.h"
#include "gen/tape_strips.h"
#include "tests/gen/test_util.h"

namespace guidepath::gen {
namespace {

using testing::scratch;
using testing::source_dir;

struct Gray {
  int w = 0, h = 0;
  std::vector<unsigned char> px;
  bool dark(int x, int y) const { return px[static_cast<std::size_t>(y) * static_cast<std::size_t>(w) + static_cast<std::size_t>(x)] < 128; }
};

Gray read_pgm(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  Gray g;
  std::string magic;
  int maxv;
  in >> magic >> g.w >> g.h >> maxv;
  in.get();
  g.px.resize(static_cast<std::size_t>(g.w) * static_cast<std::size_t>(g.h));
  in.read(reinterpret_cast<char*>(g.px.data()), static_cast<std::streamsize>(g.px.size()));
  EXPECT_EQ(magic, "P5");
  return g;
}

struct Blob {
  int x0, y0, x1, y1;
};

std::vector<Blob> blobs(const Gray& g) {
  std::vector<char> seen(g.px.size(), 0);
  std::vector<Blob> out;
  std::vector<std::pair<int, int>> stack;
  for (int y = 0; y < g.h; ++y)
    for (int x = 0; x < g.w; ++x) {
      const std::size_t i = static_cast<std::size_t>(y) * static_cast<std::size_t>(g.w) + static_cast<std::size_t>(x);
      if (seen[i] || !g.dark(x, y)) continue;
      Blob b{x, y, x, y};
      stack.push_back({x, y});
      seen[i] = 1;
      while (!stack.empty()) {
        const auto [cx, cy] = stack.back();
        stack.pop_back();
        b.x0 = std::min(b.x0, cx);
        b.x1 = std::max(b.x1, cx);
        b.y0 = std::min(b.y0, cy);
        b.y1 = std::max(b.y1, cy);
        const int nx[4] = {cx + 1, cx - 1, cx, cx}, ny[4] = {cy, cy, cy + 1, cy - 1};
        for (int k = 0; k < 4; ++k) {
          if (nx[k] < 0 || ny[k] < 0 || nx[k] >= g.w || ny[k] >= g.h) continue;
          const std::size_t j = static_cast<std::size_t>(ny[k]) * static_cast<std::size_t>(g.w) + static_cast<std::size_t>(nx[k]);
          if (!seen[j] && g.dark(nx[k], ny[k])) {
            seen[j] = 1;
            stack.push_back({nx[k], ny[k]});
          }
        }
      }
      out.push_back(b);
    }
  return out;
}

TEST(TapePdf, IsOneToOneAndReadsBack) {
  if (std::system("command -v pdftoppm > /dev/null") != 0) GTEST_SKIP() << "pdftoppm (poppler-utils) missing; scripts/setup.sh installs it";
  const Layout layout = build_layout(read_path_file(source_dir() + "/examples/loop.json"), GenOptions{});
  const auto dir = scratch("pdf");
  write_gen_outputs(layout, GenOutputOptions{}, dir);
  const StripPlan plan = plan_strips(layout, parse_page("a4", "--page"));
  // Page 1 is the installation sheet, page 2 the strip list, page 3 the
  // first strips (the loop starts with a 3 m straight).
  const std::string cmd = "pdftoppm -r 600 -gray -f 3 -l 3 -singlefile " + (dir / "tape.pdf").string() + " " + (dir / "page").string();
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  const Gray g = read_pgm(dir / "page.pgm");
  EXPECT_NEAR(g.w, 297 / 25.4 * 600, 2);  // A4 landscape at 600 dpi
  std::vector<Blob> glyphs;
  for (const Blob& b : blobs(g)) {
    const int w = b.x1 - b.x0 + 1, h = b.y1 - b.y0 + 1;
    if (w > 300 && w < 420 && h > 300 && h < 420) glyphs.push_back(b);
  }
  // Strips of page 0, in order: their glyphs, top to bottom, left to right.
  std::vector<int> expect_bits;
  const auto all = layout_glyphs(layout);
  for (const Strip& st : plan.strips)
    if (st.page == 0)
      for (std::uint64_t i = st.first; i <= st.last; ++i) expect_bits.push_back(all[i].bit);
  ASSERT_EQ(glyphs.size(), expect_bits.size());
  std::sort(glyphs.begin(), glyphs.end(), [](const Blob& a, const Blob& b) {
    if (std::abs(a.y0 - b.y0) > 100) return a.y0 < b.y0;
    return a.x0 < b.x0;
  });
  double sum_module = 0;
  for (std::size_t k = 0; k < glyphs.size(); ++k) {
    const Blob& b = glyphs[k];
    const double module_px = 0.5 * ((b.x1 - b.x0 + 1) + (b.y1 - b.y0 + 1)) / 5.0;
    const double module_mm = module_px / 600.0 * 25.4;
    EXPECT_NEAR(module_mm, 3.00, 0.03) << "glyph " << k;
    sum_module += module_mm;
    // E (1): row 1 col 4 blank, row 0 col 2 inked. H (0): the opposite.
    auto inked = [&](int row, int col) {
      return g.dark(static_cast<int>(b.x0 + (col + 0.5) * module_px), static_cast<int>(b.y0 + (row + 0.5) * module_px));
    };
    const int bit = (!inked(1, 4) && inked(0, 2)) ? 1 : (inked(1, 4) && !inked(0, 2)) ? 0 : -1;
    ASSERT_EQ(bit, expect_bits[k]) << "glyph " << k;
  }
  RecordProperty("module_mm_mean", std::to_string(sum_module / static_cast<double>(glyphs.size())));
  std::filesystem::remove_all(dir);
}

// strips.csv's page column is the PDF page the strip is printed on (after
// the installation sheet and the strip list), as pdftotext finds its label.
TEST(TapePdf, StripsCsvNamesThePdfPageOfEachStrip) {
  if (std::system("command -v pdftotext > /dev/null") != 0) GTEST_SKIP() << "pdftotext (poppler-utils) missing; scripts/setup.sh installs it";
  const Layout layout = build_layout(read_path_file(source_dir() + "/examples/warehouse.json"), GenOptions{});
  const auto dir = scratch("pdfpages");
  write_gen_outputs(layout, GenOutputOptions{}, dir);
  std::ifstream csv(dir / "strips.csv");
  std::string line;
  std::getline(csv, line);
  int checked = 0;
  for (int row = 0; std::getline(csv, line); ++row) {
    if (row % 25) continue;  // every 25th strip
    const std::string strip = line.substr(0, line.find(','));
    const std::string page = line.substr(line.rfind(',') + 1);
    const auto txt = dir / "page.txt";
    const std::string cmd = "pdftotext -f " + page + " -l " + page + " " + (dir / "tape.pdf").string() + " " + txt.string();
    ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
    std::ifstream in(txt);
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    EXPECT_NE(text.find("strip " + strip + "/"), std::string::npos) << "strip " << strip << " not on page " << page;
    ++checked;
  }
  EXPECT_GE(checked, 5);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace guidepath::gen
