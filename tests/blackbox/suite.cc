#include "tests/blackbox/suite.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <numbers>
#include <opencv2/imgcodecs.hpp>
#include <random>

#include "common/atomic_file.h"
#include "common/json_file.h"
#include "decode/decoder.h"
#include "render/track_pose.h"
#include "render/truth.h"

namespace guidepath::blackbox {

render::RenderOptions condition(const nlohmann::json& c) {
  render::RenderOptions o;
  o.supersample = 2;
  o.clutter = c.value("clutter", false);
  auto& d = o.degrade;
  d.blur_sigma_px = c.value("blur", 0.0);
  d.noise_sigma = c.value("noise", 0.0);
  d.gradient = c.value("gradient", 0.0);
  d.shadow_bands = c.value("shadows", 0);
  d.specular = c.value("specular", 0.0);
  d.jpeg_quality = c.value("jpeg", 0);
  d.dirt = c.value("dirt", 0.0);
  d.damage = c.value("damage", 0.0);
  d.wear = c.value("wear", 0.0);
  d.occlusion = c.value("occlusion", 0.0);
  return o;
}

namespace {

// Each confident glyph read against the printed glyph whose centre projects
// nearest to it (within a module), the glyphs the image border cuts
// included.
void count_glyph_errors(const render::Scene& scene, const render::ViewGeometry& view, const decode::Fix& f, double min_confidence, SuiteResult& r) {
  const cv::Rect2d box = render::footprint_box(view, scene.layout().tape.pitch_mm());
  std::vector<std::pair<cv::Point2d, int>> printed;
  for (int gi : scene.glyphs_in(box.x, box.y, box.x + box.width, box.y + box.height)) {
    const gen::Glyph& g = scene.glyphs()[static_cast<std::size_t>(gi)];
    if (!g.printed) continue;
    double u, v;
    if (view.pixel_of_floor(g.pose.x_mm, g.pose.y_mm, u, v)) printed.emplace_back(cv::Point2d(u, v), g.bit);
  }
  for (const auto& g : f.glyphs) {
    if (g.confidence < min_confidence) continue;
    int bit = -1;
    double best = g.module_px;
    for (const auto& [p, b] : printed)
      if (cv::norm(p - g.centre) < best) {
        best = cv::norm(p - g.centre);
        bit = b;
      }
    if (bit < 0) continue;  // clutter
    if (g.matched) {
      const int z = std::clamp(static_cast<int>(std::log2(std::max(1.0, g.statistic))), 0, 15);
      ++r.matched_reads[z];
      r.matched_errors[z] += g.bit != bit;
    }
    const int bin = g.matched ? (g.statistic < 1024 ? 0 : g.statistic < 4096 ? 1 : 2) : g.confidence < 0.5 ? 0 : g.confidence < 0.75 ? 1 : 2;
    const int source = g.matched ? 4 : g.sampled && g.clipped ? 3 : g.masked ? 2 : g.sampled ? 1 : 0;
    ++r.glyph_reads[source][bin];
    r.glyph_errors[source][bin] += g.bit != bit;
  }
}

}  // namespace

std::vector<SuiteResult> run_suites(const std::string& root, int frames, unsigned seed, const std::string& filter,
                                    const decode::DecodeOptions& options, bool calibrated) {
  const std::string file = root + "/tests/blackbox/conditions.json";
  const nlohmann::json j = read_json_file(file);
  expect_format(j, "guidepath-blackbox/1", file);
  std::map<std::string, Camera> cameras;
  for (auto it = j["cameras"].begin(); it != j["cameras"].end(); ++it) {
    if (it->is_string()) cameras[it.key()] = read_camera(root + "/" + it->get<std::string>());
    else {
      const std::string tmp = (std::filesystem::temp_directory_path() / ("bb_camera_" + it.key() + ".json")).string();
      write_file_atomic(tmp, it->dump());
      cameras[it.key()] = read_camera(tmp);
    }
  }
  std::map<std::string, std::unique_ptr<gen::Layout>> layouts;
  for (auto it = j["layouts"].begin(); it != j["layouts"].end(); ++it) {
    gen::GenOptions o;
    o.module_mm = it->value("module_mm", 3.0);
    layouts[it.key()] = std::make_unique<gen::Layout>(gen::build_layout(gen::read_path_file(root + "/" + (*it)["paths"].get<std::string>()), o));
  }
  std::vector<SuiteResult> out;
  for (const auto& s : j["suites"]) {
    SuiteResult r;
    r.name = s["name"];
    if (!filter.empty() && r.name.find(filter) == std::string::npos) continue;
    r.min_read_rate = s.value("min_read_rate", 0.0);
    const Camera& cam = cameras.at(s["camera"]);
    const gen::Layout& layout = *layouts.at(s["layout"]);
    const render::Scene scene(layout);
    render::RenderOptions ro = condition(j["conditions"].at(s["condition"].get<std::string>()));
    const decode::Decoder decoder(layout, calibrated ? std::optional<Camera>(cam) : std::nullopt, options);
    std::mt19937 rng(seed ^ std::hash<std::string>{}(r.name));
    const auto& route = layout.routes.front();
    const double L = route.geometry.length_mm();
    std::uniform_real_distribution<double> us(0.05 * L, 0.95 * L), uy(s["yaw"][0].get<double>(), s["yaw"][1].get<double>()),
        ul(s["lateral"][0].get<double>(), s["lateral"][1].get<double>());
    const int n = frames > 0 ? frames : s.value("ci_frames", 20);
    std::vector<double> times;
    // GUIDEPATH_SUITE_STAGES=1: each stage's median time over the suite's
    // frames where it ran, on stderr (where a frame's time goes).
    std::map<std::string, std::vector<double>> stage_times;
    const bool stages = std::getenv("GUIDEPATH_SUITE_STAGES") != nullptr;
    double s2 = 0, l2 = 0;
    for (int k = 0; k < n; ++k) {
      const render::TrackPose t{route.id, us(rng), ul(rng), cam.mount->height_mm, uy(rng), cam.mount->pitch_deg, 0};
      const render::ViewGeometry view(cam, render::camera_pose_from_track(layout, ro.floor, t, r.name), ro.floor);
      render::RenderOptions o = ro;
      o.degrade.seed = rng();
      const cv::Mat img = render::render_view(scene, view, o);
      const auto truth = render::view_truth(scene, view, "v");
      const decode::Fix f = decoder.decode(img);
      ++r.frames;
      times.push_back(f.time_ms);
      if (stages)
        for (const auto& [stage, ms] : f.stage_ms) stage_times[stage].push_back(ms);
      count_glyph_errors(scene, view, f, decode::DecodeOptions{}.min_confidence, r);
      if (f.status != "fix") {
        // GUIDEPATH_SUITE_DUMP=DIR: each no_fix frame written there, with a
        // line on stderr (its pose, glyphs in view and read, the reason).
        if (const char* dir = std::getenv("GUIDEPATH_SUITE_DUMP")) {
          int read = 0;
          for (const auto& g : f.glyphs) read += g.confidence >= decode::DecodeOptions{}.min_confidence;
          std::string stem = r.name + "_" + std::to_string(k);
          std::replace(stem.begin(), stem.end(), '/', '_');
          const std::string file = std::string(dir) + "/" + stem + ".png";
          cv::imwrite(file, img);
          std::fprintf(stderr, "%s: route %s s=%.1f lateral=%.1f yaw=%.2f, %zu glyphs in view, %d read: %s (to render it again: s %.17g lateral %.17g yaw %.17g seed %llu)\n",
                       file.c_str(), t.route.c_str(), t.s_mm, t.lateral_mm, t.yaw_deg, render::visible_glyphs(scene, view).glyphs.size(), read, f.reason.c_str(), t.s_mm,
                       t.lateral_mm, t.yaw_deg, static_cast<unsigned long long>(o.degrade.seed));
        }
        ++r.reasons[f.reason.substr(0, 48)];
        continue;
      }
      ++r.fixes;
      const double ds = f.s_mm - truth.value("s_mm", 1e9), dl = f.lateral_mm - truth.value("lateral_mm", 1e9);
      // Wrong: a floor position more than half a pitch from the truth's. A
      // right position given on another tape than the nearest (at branches,
      // where the nearest tape's glyphs are left out) is counted apart.
      const double dxy = std::hypot(f.x_mm - truth.value("x_mm", 1e9), f.y_mm - truth.value("y_mm", 1e9));
      if (dxy <= layout.tape.pitch_mm() / 2 && f.route != truth.value("route", std::string())) {
        ++r.other_tape;
        continue;
      }
      if (truth.value("status", "") != "fix" || dxy > layout.tape.pitch_mm() / 2 || std::abs(ds) > layout.tape.pitch_mm() / 2) {
        ++r.wrong;
        r.reasons["WRONG " + truth.value("status", std::string()) + " " + truth.value("reason", std::string()) + " " + f.route + " s=" + std::to_string(f.s_mm) + " lat=" + std::to_string(f.lateral_mm) + " truth " +
                    truth.value("route", std::string("?")) + " s=" + std::to_string(truth.value("s_mm", 0.0)) + " x=" + std::to_string(f.x_mm) +
                    " tx=" + std::to_string(truth.value("x_mm", 0.0)) + " y=" + std::to_string(f.y_mm) + " ty=" + std::to_string(truth.value("y_mm", 0.0)) + " window=" + f.window + " k=" + std::to_string(f.symbols) + " errors=" + std::to_string(f.corrected) + " sigma=" + std::to_string(f.position_sigma_mm) +
                    " pose route=" + t.route + ",s=" + std::to_string(t.s_mm) + ",lateral=" + std::to_string(t.lateral_mm) + ",yaw=" + std::to_string(t.yaw_deg) + " seed=" + std::to_string(o.degrade.seed)] += 1;
        continue;
      }
      s2 += ds * ds;
      l2 += dl * dl;
      // GUIDEPATH_SUITE_LIST_OFF=MM: a line on stderr for each right fix
      // off the truth by more than MM (s or lateral), with the guard's
      // figures (which fixes make a suite's RMS).
      if (const char* off = std::getenv("GUIDEPATH_SUITE_LIST_OFF"); off && std::max(std::abs(ds), std::abs(dl)) > std::atof(off))
        std::fprintf(stderr, "%s %d: off by s %+.2f lateral %+.2f mm, guard bias %.2f sigma %.2f mm (s %.17g lateral %.17g yaw %.17g seed %llu)\n", r.name.c_str(), k, ds,
                     dl, f.position_bias_mm, f.position_sigma_mm, t.s_mm, t.lateral_mm, t.yaw_deg, static_cast<unsigned long long>(o.degrade.seed));
    }
    const int ok = r.fixes - r.wrong - r.other_tape;
    if (ok > 0) {
      r.rms_s_mm = std::sqrt(s2 / ok);
      r.rms_lateral_mm = std::sqrt(l2 / ok);
    }
    std::sort(times.begin(), times.end());
    if (!times.empty()) r.median_ms = times[times.size() / 2];
    if (stages) {
      std::fprintf(stderr, "%s stage medians (ms):", r.name.c_str());
      for (auto& [stage, v] : stage_times) {
        std::sort(v.begin(), v.end());
        std::fprintf(stderr, " %s %.3f", stage.c_str(), v[v.size() / 2]);
      }
      std::fprintf(stderr, " | frame %.3f\n", r.median_ms);
    }
    out.push_back(r);
  }
  return out;
}

CameraPoseResult run_camera_pose_suite(const std::string& root, const std::string& camera_file, const std::string& condition_name, double yaw_deg,
                                       int frames, unsigned seed, bool calibrated) {
  const std::string file = root + "/tests/blackbox/conditions.json";
  const nlohmann::json j = read_json_file(file);
  const Camera cam = read_camera(root + "/" + camera_file);
  const gen::Layout layout = gen::build_layout(gen::read_path_file(root + "/examples/warehouse.json"), gen::GenOptions{});
  const render::Scene scene(layout);
  const render::RenderOptions ro = condition(j["conditions"].at(condition_name));
  const decode::Decoder decoder(layout, calibrated ? std::optional<Camera>(cam) : std::nullopt);
  CameraPoseResult r;
  r.name = camera_file + " " + condition_name + " yaw " + std::to_string(static_cast<int>(yaw_deg)) + (calibrated ? " calibrated" : " self-calibrated");
  std::mt19937 rng(seed);
  const auto& route = layout.routes.front();
  const double L = route.geometry.length_mm();
  std::uniform_real_distribution<double> us(0.05 * L, 0.95 * L), ul(-10, 10);
  std::vector<double> times;
  for (int k = 0; k < frames; ++k) {
    // The vehicle offset so that a yawed camera's principal point still
    // looks at the tape (the decoder does not extrapolate a position far off it).
    const double ahead = cam.mount->height_mm / std::tan(cam.mount->pitch_deg * std::numbers::pi / 180);
    const double lateral = -ahead * std::sin(yaw_deg * std::numbers::pi / 180) + ul(rng);
    const render::TrackPose t{route.id, us(rng), lateral, cam.mount->height_mm, yaw_deg, cam.mount->pitch_deg, 0};
    const render::ViewGeometry view(cam, render::camera_pose_from_track(layout, ro.floor, t, r.name), ro.floor);
    render::RenderOptions o = ro;
    o.degrade.seed = rng();
    const cv::Mat img = render::render_view(scene, view, o);
    const auto truth = render::view_truth(scene, view, "v");
    const decode::Fix f = decoder.decode(img);
    ++r.frames;
    times.push_back(f.time_ms);
    if (f.status != "fix") continue;
    ++r.fixes;
    if (f.flat_earth) {
      const auto& tc = truth["camera"];
      r.flat_nadir_mm.push_back(std::hypot(f.flat_earth->x_mm - tc["x_mm"].get<double>(), f.flat_earth->y_mm - tc["y_mm"].get<double>()));
      r.flat_yaw_err_deg.push_back(std::abs(gen::wrap_deg(f.flat_earth->yaw_deg - tc["yaw_deg"].get<double>())));
    }
    if (!f.camera) continue;
    ++r.with_camera;
    const auto& tc = truth["camera"];
    r.focal_err.push_back(std::abs(f.camera->focal_px - cam.fx) / cam.fx);
    r.focal_signed.push_back((f.camera->focal_px - cam.fx) / cam.fx);
    r.height_err.push_back(std::abs(f.camera->height_mm - tc["height_mm"].get<double>()) / tc["height_mm"].get<double>());
    r.nadir_mm.push_back(std::hypot(f.camera->x_mm - tc["x_mm"].get<double>(), f.camera->y_mm - tc["y_mm"].get<double>()));
    r.yaw_err_deg.push_back(std::abs(gen::wrap_deg(f.camera->yaw_deg - tc["yaw_deg"].get<double>())));
    r.pitch_err_deg.push_back(std::abs(f.camera->pitch_deg - tc["pitch_deg"].get<double>()));
    if (f.camera->focal_sigma_px > 0) r.focal_sigma.push_back(f.camera->focal_sigma_px / f.camera->focal_px);
  }
  std::sort(times.begin(), times.end());
  r.median_ms = times.empty() ? 0 : times[times.size() / 2];
  return r;
}

}  // namespace guidepath::blackbox
