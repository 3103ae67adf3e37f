// Renderer benchmark (issue 4): one 1280x720 view, forward camera and
// downward reading head, clean and with every degradation on.
//   ./build/bench/bench_render
#include <benchmark/benchmark.h>

#include "common/json_file.h"
#include "gen/layout.h"
#include "render/render_view.h"
#include "render/track_pose.h"

namespace {

using namespace guidepath;

const gen::Layout& layout() {
  static const gen::Layout l = gen::build_layout(gen::read_path_file(GUIDEPATH_SOURCE_DIR "/examples/warehouse.json"), gen::GenOptions{});
  return l;
}

void run(benchmark::State& state, const char* camera_file, bool degraded) {
  const Camera cam = read_camera(std::string(GUIDEPATH_SOURCE_DIR "/examples/cameras/") + camera_file);
  const render::Scene scene(layout());
  render::RenderOptions o;
  if (degraded) {
    o.clutter = true;
    auto& d = o.degrade;
    d.blur_sigma_px = 1;
    d.motion_blur_px = 4;
    d.noise_sigma = 4;
    d.gain = 1.1;
    d.gamma = 1.2;
    d.vignetting = 0.3;
    d.gradient = 0.3;
    d.shadow_bands = 2;
    d.specular = 60;
    d.jpeg_quality = 80;
    d.occlusion = 0.2;
    d.dirt = 1;
    d.damage = 0.05;
    d.wear = 0.3;
  }
  render::TrackPose t{"main", 3000, 0, cam.mount->height_mm, 0, cam.mount->pitch_deg, 0};
  const render::ViewGeometry view(cam, render::camera_pose_from_track(layout(), o.floor, t, "bench"), o.floor);
  render::render_view(scene, view, o);  // warm the per-camera ray cache
  for (auto _ : state) benchmark::DoNotOptimize(render::render_view(scene, view, o).data);
}

void BM_RenderForward(benchmark::State& s) { run(s, "forward.json", false); }
void BM_RenderForwardDegraded(benchmark::State& s) { run(s, "forward.json", true); }
void BM_RenderHead(benchmark::State& s) { run(s, "head.json", false); }
void BM_RenderHeadDegraded(benchmark::State& s) { run(s, "head.json", true); }
BENCHMARK(BM_RenderForward)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RenderForwardDegraded)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RenderHead)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RenderHeadDegraded)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
