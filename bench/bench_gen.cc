// gen benchmarks (issue 3): a 10 km network at 24 mm pitch (~417,000
// glyphs) -> layout, symbols.csv and milestones; tape.pdf for 1 km.
//   ./build/bench/bench_gen --benchmark_counters_tabular=true
#include <benchmark/benchmark.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <unistd.h>

#include "common/json_file.h"
#include "gen/layout.h"
#include "gen/milestones.h"
#include "gen/symbols_csv.h"
#include "gen/tape_pdf.h"
#include "gen/tape_strips.h"

namespace {

using namespace guidepath::gen;

// `routes` serpentine routes of 1 km each (straights and 180-degree arcs),
// 2 m apart.
PathSpec network(int routes, double route_length_mm) {
  nlohmann::json j = {{"format", "guidepath-paths/1"}, {"routes", nlohmann::json::array()}};
  for (int r = 0; r < routes; ++r) {
    const double R = 400;
    const double arc = 3.14159265358979 * R;
    const double straight = (route_length_mm - 2 * arc) / 2;
    std::string id = "r";
    id += std::to_string(r);
    j["routes"].push_back({{"id", id},
                           {"start", {{"x", 0}, {"y", r * 2000.0}, {"heading", 0}}},
                           {"segments",
                            {{{"line", straight}}, {{"arc", {{"radius", R}, {"angle", 180}}}}, {{"line", straight}},
                             {{"arc", {{"radius", R}, {"angle", -180}}}}}}});
  }
  // The serpentines' loops: lay them out so that neighbours do not touch.
  for (int r = 0; r < routes; ++r) j["routes"][r]["start"]["y"] = r * 2000.0;
  return parse_path_spec(j, "bench.json");
}

void BM_Gen10km_LayoutSymbolsMilestones(benchmark::State& state) {
  const PathSpec spec = network(10, 1'000'000);
  std::size_t glyphs = 0, bytes = 0;
  for (auto _ : state) {
    const Layout layout = build_layout(spec, GenOptions{});
    const auto g = layout_glyphs(layout);
    const std::string csv = symbols_csv(layout, g);
    const std::string lj = layout_to_json(layout).dump(1);
    const MilestoneTable t = make_milestones(layout, 64);
    const std::string mc = milestones_csv(t), mj = milestones_json(t, layout), mh = milestones_c_header(t, layout);
    glyphs = g.size();
    bytes = csv.size() + lj.size() + mc.size() + mj.size() + mh.size();
    benchmark::DoNotOptimize(bytes);
  }
  state.counters["glyphs"] = static_cast<double>(glyphs);
  state.counters["output_MB"] = static_cast<double>(bytes) / 1e6;
}
BENCHMARK(BM_Gen10km_LayoutSymbolsMilestones)->Unit(benchmark::kSecond)->Iterations(3);

void BM_TapePdf1km(benchmark::State& state) {
  const PathSpec spec = network(1, 1'000'000);
  const Layout layout = build_layout(spec, GenOptions{});
  const auto g = layout_glyphs(layout);
  const StripPlan plan = plan_strips(layout, parse_page("a4", "--page"));
  std::string name = "bench_tape_";
  name += std::to_string(::getpid());
  name += ".pdf";
  const std::string path = (std::filesystem::temp_directory_path() / name).string();
  TapePdfInfo info;
  for (auto _ : state) info = write_tape_pdf(layout, g, plan, path);
  state.counters["glyphs"] = static_cast<double>(g.size());
  state.counters["pages"] = info.pages;
  state.counters["pdf_MB"] = static_cast<double>(std::filesystem::file_size(path)) / 1e6;
  state.counters["bytes_per_glyph"] = static_cast<double>(std::filesystem::file_size(path)) / static_cast<double>(g.size());
  std::filesystem::remove(path);
}
BENCHMARK(BM_TapePdf1km)->Unit(benchmark::kSecond)->Iterations(2);

}  // namespace

BENCHMARK_MAIN();
