// Decoder speed (issue 5): one rendered view decoded repeatedly, at 640x480,
// 1280x720 and 1920x1080 (a downward camera 400 mm over the loop, the same
// field of view at each size), one thread; the default pipeline (third
// argument 0) and the thesis' (1), with the time of every stage.
//   ./build/bench/bench_decode
#include <benchmark/benchmark.h>
#include <opencv2/imgproc.hpp>

#include <map>
#include <optional>

#include "common/camera.h"
#include "common/json_file.h"
#include "decode/decoder.h"
#include "decode/stages.h"
#include "gen/layout.h"
#include "render/render_view.h"
#include "render/track_pose.h"

namespace {

using namespace guidepath;

// The timed loop: the frame decoded once per iteration; counters fix_rate
// (fixes, or with_pose: fixes that carry the camera's pose) and each stage's
// mean time (Fix::stage_ms) as <stage>_ms.
void decode_repeatedly(benchmark::State& state, const decode::Decoder& decoder, const cv::Mat& img, bool with_pose) {
  int fixes = 0;
  std::map<std::string, double> stages;
  for (auto _ : state) {
    const decode::Fix f = decoder.decode(img);
    fixes += f.status == "fix" && (!with_pose || f.camera.has_value());
    for (const auto& [name, ms] : f.stage_ms) stages[name] += ms;
  }
  state.counters["fix_rate"] = static_cast<double>(fixes) / static_cast<double>(state.iterations());
  for (const auto& [name, ms] : stages) state.counters[name + "_ms"] = ms / static_cast<double>(state.iterations());
}

// Floor clutter and the black-box suites' moderate degradations
// (tests/blackbox/conditions.json), without its shadow band.
void clutter_and_moderate(render::RenderOptions& ro) {
  ro.clutter = true;
  ro.degrade.blur_sigma_px = 0.8;
  ro.degrade.noise_sigma = 4;
  ro.degrade.gradient = 0.3;
  ro.degrade.jpeg_quality = 80;
}

void BM_Decode(benchmark::State& state) {
  static const gen::Layout layout = gen::build_layout(gen::read_path_file(GUIDEPATH_SOURCE_DIR "/examples/loop.json"), gen::GenOptions{});
  const int w = static_cast<int>(state.range(0)), h = static_cast<int>(state.range(1));
  Camera cam;
  cam.width = w;
  cam.height = h;
  cam.fx = cam.fy = 900.0 * w / 1280;
  cam.cx = (w - 1) / 2.0;
  cam.cy = (h - 1) / 2.0;
  const render::Scene scene(layout);
  render::RenderOptions ro;
  ro.supersample = 2;
  const render::ViewGeometry view(cam, render::camera_pose_from_track(layout, {}, render::TrackPose{"loop", 1500.3, 2, 400, 90, 90, 0}, "b"), {});
  const cv::Mat img = render::render_view(scene, view, ro).clone();
  decode::DecodeOptions opt;
  opt.pipeline = state.range(2) ? "thesis" : "default";
  const decode::Decoder decoder(layout, std::nullopt, opt);
  decode_repeatedly(state, decoder, img, false);
}
BENCHMARK(BM_Decode)
    ->Args({640, 480, 0})
    ->Args({1280, 720, 0})
    ->Args({1920, 1080, 0})
    ->Args({640, 480, 1})
    ->Args({1280, 720, 1})
    ->Args({1920, 1080, 1})
    ->Unit(benchmark::kMillisecond);

// The verify camera (bench/cart_landscape.json: 1280x720, 400 mm up, 32
// glyphs in view) over the warehouse example with floor clutter and the
// moderate degradations, as verify's frames are.
void BM_DecodeCartModerate(benchmark::State& state) {
  static const gen::Layout layout = gen::build_layout(gen::read_path_file(GUIDEPATH_SOURCE_DIR "/examples/warehouse.json"), gen::GenOptions{});
  const Camera cam = read_camera(GUIDEPATH_SOURCE_DIR "/bench/cart_landscape.json");
  const render::Scene scene(layout);
  render::RenderOptions ro;
  ro.supersample = 2;
  clutter_and_moderate(ro);
  const render::ViewGeometry view(cam, render::camera_pose_from_track(layout, {}, render::TrackPose{"main", 3000, 3, 400, 90, 90, 0}, "b"), {});
  const cv::Mat img = render::render_view(scene, view, ro).clone();
  const decode::Decoder decoder(layout, std::nullopt);
  decode_repeatedly(state, decoder, img, false);
}
BENCHMARK(BM_DecodeCartModerate)->Unit(benchmark::kMillisecond);

// Stage 1's components on a forward moderate view (clutter, noise): the
// frame at half size, thresholded as detect_glyphs does, labelled by
// label_components (argument 0) or cv::connectedComponents (1: its labels
// only; the boxes took a second pass over them). Items: components.
void BM_LabelComponents(benchmark::State& state) {
  static const gen::Layout layout = gen::build_layout(gen::read_path_file(GUIDEPATH_SOURCE_DIR "/examples/warehouse.json"), gen::GenOptions{});
  const Camera cam = read_camera(GUIDEPATH_SOURCE_DIR "/examples/cameras/forward.json");
  const render::Scene scene(layout);
  render::RenderOptions ro;
  clutter_and_moderate(ro);
  const render::ViewGeometry view(cam, render::camera_pose_from_track(layout, {}, render::TrackPose{"main", 3000, 3, 400, 2, 40, 0}, "b"), {});
  cv::Mat grey = render::render_view(scene, view, ro), small, bin, labels;
  if (grey.channels() == 3) cv::cvtColor(grey, grey, cv::COLOR_BGR2GRAY);
  cv::resize(grey, small, cv::Size(grey.cols / 2, grey.rows / 2), 0, 0, cv::INTER_AREA);
  decode::mean_threshold_inv(small, bin, (std::min(grey.cols, grey.rows) / 10 | 1) / 2 | 1, decode::DecodeOptions{}.threshold_offset);
  std::vector<decode::ComponentBox> boxes;
  int n = 0;
  for (auto _ : state) {
    n = state.range(0) ? cv::connectedComponents(bin, labels, 8, CV_32S) : decode::label_components(bin, labels, boxes);
    benchmark::DoNotOptimize(labels.data);
  }
  state.counters["components"] = n;
}
BENCHMARK(BM_LabelComponents)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

// The forward example camera (examples/cameras/forward.json: 1280x720, f 900,
// 400 mm up, pitched 40 degrees) over the warehouse example, clean, 40-odd
// glyphs near and far: without its camera file (argument 0: self-calibrated)
// and with it (1: the camera's pose); both refine the fix's corners
// (refine_corners_ms).
void BM_DecodeForward(benchmark::State& state) {
  static const gen::Layout layout = gen::build_layout(gen::read_path_file(GUIDEPATH_SOURCE_DIR "/examples/warehouse.json"), gen::GenOptions{});
  const Camera cam = read_camera(GUIDEPATH_SOURCE_DIR "/examples/cameras/forward.json");
  const render::Scene scene(layout);
  render::RenderOptions ro;
  const render::ViewGeometry view(cam, render::camera_pose_from_track(layout, {}, render::TrackPose{"main", 3000, 3, 400, 2, 40, 0}, "b"), {});
  const cv::Mat img = render::render_view(scene, view, ro).clone();
  const decode::Decoder decoder(layout, state.range(0) ? std::optional<Camera>(cam) : std::nullopt);
  decode_repeatedly(state, decoder, img, true);  // fix_rate: fixes that carry the camera's pose
}
BENCHMARK(BM_DecodeForward)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

// The downward head (examples/cameras/head.json: 1280x720, f 1065, 100 mm
// up, barrel distortion) over the warehouse example printed at 0.5 mm
// modules, as the black-box suite head/warehouse_05mm renders it: the
// issue's 1 ms head target. Argument: the condition (0 clean, 1 moderate).
void decode_head(benchmark::State& state, const decode::DecodeOptions& options) {
  static const gen::Layout layout = [] {
    gen::GenOptions g;
    g.module_mm = 0.5;
    return gen::build_layout(gen::read_path_file(GUIDEPATH_SOURCE_DIR "/examples/warehouse.json"), g);
  }();
  const Camera cam = read_camera(GUIDEPATH_SOURCE_DIR "/examples/cameras/head.json");
  const render::Scene scene(layout);
  render::RenderOptions ro;
  ro.supersample = 2;
  if (state.range(0)) clutter_and_moderate(ro);
  const render::ViewGeometry view(cam, render::camera_pose_from_track(layout, {}, render::TrackPose{"main", 3000.2, 1, 100, 91, 90, 0}, "b"), {});
  const cv::Mat img = render::render_view(scene, view, ro).clone();
  const decode::Decoder decoder(layout, std::nullopt, options);
  decode_repeatedly(state, decoder, img, false);
}
void BM_DecodeHead(benchmark::State& state) { decode_head(state, decode::DecodeOptions{}); }
BENCHMARK(BM_DecodeHead)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

// The same with every block of the frame thresholded
// (DecodeOptions::flat_block_contrast = 0), the flat ones too: what
// leaving them out saves, in the same run.
void BM_DecodeHeadAllBlocks(benchmark::State& state) {
  decode::DecodeOptions o;
  o.flat_block_contrast = 0;
  decode_head(state, o);
}
BENCHMARK(BM_DecodeHeadAllBlocks)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

}  // namespace

// One thread: OpenCV's own thread pool off, as in guidepath (which runs
// frames in parallel instead).
int main(int argc, char** argv) {
  cv::setNumThreads(1);
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
