#include "render/simulate.h"

#include <cmath>
#include <numbers>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>
#include <random>

#include "common/atomic_file.h"
#include "common/error.h"
#include "render/truth.h"

namespace guidepath::render {


void DriveOptions::check() const {
  if (!(speed_mm_s > 0 && speed_mm_s < 20000)) throw_input_error("--speed", "speed must be in (0, 20000) mm/s");
  if (!(fps > 0 && fps <= 1000)) throw_input_error("--fps", "frame rate must be in (0, 1000]");
  if (!(exposure_ms >= 0 && exposure_ms <= 1000 / fps)) throw_input_error("--exposure-ms", "exposure must be between 0 and one frame time");
  if (!(lateral_period_mm > 0 && yaw_period_mm > 0 && rock_period_s > 0)) throw_input_error("--wander", "periods must be positive");
  if (max_frames < 1) throw_input_error("--frames", "must be at least 1");
}

std::vector<DriveFrame> plan_drive(const gen::Layout& layout, const Camera& camera, const FloorShape& floor, const DriveOptions& o) {
  o.check();
  const std::string route = o.route.empty() ? layout.routes.front().id : o.route;
  const auto& r = layout.routes[static_cast<std::size_t>(route_index(layout, route, "--route"))];
  const double from = o.from_mm >= 0 ? o.from_mm : 0, to = o.to_mm >= 0 ? o.to_mm : r.geometry.length_mm();
  if (!(from < to) || to > r.geometry.length_mm() + 1e-6)
    throw_input_error("--from/--to", "the range " + std::to_string(from) + ".." + std::to_string(to) + " mm is not on route '" + route + "' (0.." +
                                         std::to_string(r.geometry.length_mm()) + ")");
  const CameraMount mount = camera.mount.value_or(CameraMount{0, 90, 0});
  const double height = o.height_mm > 0 ? o.height_mm : mount.height_mm;
  if (!(height > 0)) throw_input_error("--height", "give the camera height (the camera file has no mount)");
  const double pitch = o.pitch_deg != 0 ? o.pitch_deg : mount.pitch_deg, roll = o.roll_deg != 0 ? o.roll_deg : mount.roll_deg;
  std::mt19937_64 rng(o.seed);
  std::uniform_real_distribution<double> U(0, 2 * std::numbers::pi);
  const double ph_lat = U(rng), ph_yaw = U(rng), ph_p = U(rng), ph_r = U(rng);
  std::vector<DriveFrame> frames;
  for (int f = 0; f < o.max_frames; ++f) {
    const double t = f / o.fps;
    const double s = from + o.speed_mm_s * t;
    if (s > to) break;
    DriveFrame df;
    df.t_s = t;
    df.track.route = route;
    df.track.s_mm = s;
    df.track.lateral_mm = o.lateral_mm + o.lateral_wander_mm * std::sin(2 * std::numbers::pi * s / o.lateral_period_mm + ph_lat);
    df.track.yaw_deg = o.yaw_deg + o.yaw_wander_deg * std::sin(2 * std::numbers::pi * s / o.yaw_period_mm + ph_yaw);
    df.track.pitch_deg = pitch + o.rock_pitch_deg * std::sin(2 * std::numbers::pi * t / o.rock_period_s + ph_p);
    df.track.roll_deg = roll + o.rock_roll_deg * std::sin(2 * std::numbers::pi * t / (o.rock_period_s * 1.37) + ph_r);
    df.track.height_mm = height;
    df.pose = camera_pose_from_track(layout, floor, df.track, "--route");
    // Motion blur: where the principal point's floor point moves during the exposure.
    const ViewGeometry view(camera, df.pose, floor);
    double hit[3];
    if (o.exposure_ms > 0 && view.floor_at_pixel(camera.cx, camera.cy, hit)) {
      const gen::Pose2 p = r.geometry.pose_at(s);
      const double d = o.speed_mm_s * o.exposure_ms / 1000;
      double u0, v0, u1, v1;
      // The camera moves forward by d: the floor moves back by d in its view.
      if (view.pixel_of_floor(hit[0], hit[1], u0, v0) &&
          view.pixel_of_floor(hit[0] - d * std::cos(p.heading_rad), hit[1] - d * std::sin(p.heading_rad), u1, v1)) {
        df.motion_blur_px = std::hypot(u1 - u0, v1 - v0);
        df.motion_blur_deg = std::atan2(v1 - v0, u1 - u0) * 180 / std::numbers::pi;
      }
    }
    frames.push_back(df);
  }
  return frames;
}

namespace {
// The folder the frames (or the video) and truth.jsonl go to, created.
std::filesystem::path output_dir(const std::filesystem::path& out, bool video) {
  const std::filesystem::path dir = video ? (out.has_parent_path() ? out.parent_path() : std::filesystem::path(".")) : out;
  ensure_directory(dir, "-o");
  return dir;
}
bool is_video_name(const std::filesystem::path& out) { return out.extension() == ".avi" || out.extension() == ".mp4"; }
}  // namespace

FrameWriter::FrameWriter(const std::string& out, cv::Size size, double fps)
    : out_(out), video_(is_video_name(out_)), batch_(output_dir(out_, video_)) {
  if (video_) {
    const std::string tmp = batch_.temp_path(out_.filename().string()).string();  // keeps the extension OpenCV needs
    const int fourcc = out_.extension() == ".avi" ? cv::VideoWriter::fourcc('M', 'J', 'P', 'G') : cv::VideoWriter::fourcc('m', 'p', '4', 'v');
    if (!writer_.open(tmp, fourcc, fps, size, false))
      throw_input_error(out, "OpenCV cannot write this video here; use a .avi name or a folder for PNG frames");
  }
}

std::string FrameWriter::add(const cv::Mat& grey) {
  const int k = n_++;
  if (video_) {
    writer_.write(grey);
    return out_.filename().string() + "#" + std::to_string(k);
  }
  char name[64];
  std::snprintf(name, sizeof name, "frame_%06d.png", k);
  std::vector<unsigned char> buf;
  cv::imencode(".png", grey, buf);
  batch_.add(name, std::string(buf.begin(), buf.end()));
  return name;
}

void FrameWriter::finish(const std::string& truth_jsonl) {
  if (video_) writer_.release();
  batch_.add("truth.jsonl", truth_jsonl);
  batch_.commit();
}

int run_simulation(const Scene& scene, const Camera& camera, const RenderOptions& render, const DriveOptions& drive, const std::string& out,
                   const std::function<void(int, int)>& progress) {
  const auto frames = plan_drive(scene.layout(), camera, render.floor, drive);
  FrameWriter writer(out, cv::Size(camera.width, camera.height), drive.fps);
  std::string truth;
  for (const DriveFrame& f : frames) {
    const int n = writer.frames();
    RenderOptions ro = render;
    ro.degrade.seed = render.degrade.seed * 1000003ULL + static_cast<std::uint64_t>(n);
    ro.degrade.motion_blur_px = std::max(render.degrade.motion_blur_px, f.motion_blur_px);
    if (f.motion_blur_px > render.degrade.motion_blur_px) ro.degrade.motion_blur_deg = f.motion_blur_deg;
    const ViewGeometry view(camera, f.pose, render.floor);
    const std::string image_name = writer.add(render_view(scene, view, ro));
    nlohmann::json t = view_truth(scene, view, image_name);
    t["frame"] = n;
    t["t_s"] = f.t_s;
    truth += t.dump() + "\n";
    if (progress) progress(n + 1, static_cast<int>(frames.size()));
  }
  writer.finish(truth);
  return writer.frames();
}

}  // namespace guidepath::render
