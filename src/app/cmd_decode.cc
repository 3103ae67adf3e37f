// `guidepath decode` (SPEC §4): images, folders, globs and videos in, one
// JSON object per frame out (JSON Lines), a summary line on stderr.
#include <algorithm>
#include <atomic>
#include <filesystem>
#include <glob.h>
#include <iostream>
#include <memory>
#include <mutex>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>
#include <thread>

#include "app/commands.h"
#include "common/atomic_file.h"
#include "common/camera.h"
#include "common/error.h"
#include "decode/decoder.h"
#include "gen/layout.h"

namespace guidepath::app {

namespace {

namespace fs = std::filesystem;

struct DecodeFlags {
  std::vector<std::string> inputs;
  std::string layout, camera, debug;
  int threads = 1;
  bool quiet = false;
};

bool is_video(const fs::path& p) {
  std::string e = p.extension().string();
  std::transform(e.begin(), e.end(), e.begin(), ::tolower);
  return e == ".avi" || e == ".mp4" || e == ".mkv" || e == ".mov";
}
bool is_image(const fs::path& p) {
  std::string e = p.extension().string();
  std::transform(e.begin(), e.end(), e.begin(), ::tolower);
  return e == ".png" || e == ".jpg" || e == ".jpeg" || e == ".pgm" || e == ".ppm" || e == ".bmp" || e == ".tif" || e == ".tiff";
}

// Expands folders (sorted, images and videos inside) and glob patterns.
std::vector<std::string> expand(const std::vector<std::string>& inputs) {
  std::vector<std::string> out;
  for (const auto& in : inputs) {
    std::error_code ec;
    if (fs::is_directory(in, ec)) {
      std::vector<std::string> files;
      for (const auto& e : fs::directory_iterator(in))
        if (e.is_regular_file() && (is_image(e.path()) || is_video(e.path()))) files.push_back(e.path().string());
      std::sort(files.begin(), files.end());
      out.insert(out.end(), files.begin(), files.end());
    } else if (in.find_first_of("*?[") != std::string::npos) {
      glob_t g;
      if (::glob(in.c_str(), 0, nullptr, &g) == 0)
        for (std::size_t k = 0; k < g.gl_pathc; ++k) out.emplace_back(g.gl_pathv[k]);
      globfree(&g);
    } else {
      out.push_back(in);
    }
  }
  return out;
}

}  // namespace

Command add_decode_command(CLI::App& parent) {
  auto f = std::make_shared<DecodeFlags>();
  CLI::App* sub = parent.add_subcommand("decode", "Camera images or video -> absolute track position, one JSON line per frame");
  sub->add_option("IMAGE", f->inputs, "Images, folders, glob patterns or videos")->required();
  sub->add_option("--layout", f->layout, "layout.json of the installed tape")->required();
  sub->add_option("--camera", f->camera, "Calibration (camera.json, OpenCV YAML/XML, ROS camera_info): undistorts before positioning");
  sub->add_option("--debug", f->debug, "Folder for an overlay per frame (glyphs by bit, window, fix)");
  sub->add_option("--threads", f->threads, "Frames decoded in parallel (default 1)");
  sub->add_flag("-q,--quiet", f->quiet, "No summary line on stderr");
  sub->footer(
      "Examples:\n"
      "  guidepath decode out/drive --layout out/wh/layout.json\n"
      "  guidepath decode 'frames/*.png' --layout layout.json --camera cam.yaml --debug out/dbg --threads 2\n"
      "Output (SPEC §4): {\"image\", \"status\": \"fix\"|\"no_fix\", \"reason\", \"route\", \"index\", \"s_mm\", \"lateral_mm\", ...}");
  return {sub, [f] {
            if (f->threads < 1 || f->threads > 64) throw_input_error("--threads", "must be 1..64");
            const gen::Layout layout = gen::read_layout(f->layout);
            std::optional<Camera> camera;
            if (!f->camera.empty()) camera = read_camera(f->camera);
            const decode::Decoder decoder(layout, camera);
            if (!f->debug.empty()) ensure_directory(f->debug, "--debug");
            const auto files = expand(f->inputs);
            if (files.empty()) throw_input_error("IMAGE", "no images found in the given paths");
            struct Job {
              std::string name;
              cv::Mat image;
              std::string error;
            };
            std::mutex out_mutex;
            std::atomic<int> fixes{0}, frames{0}, unreadable{0};
            auto emit = [&](const std::string& name, const cv::Mat& img, const std::string& err) {
              nlohmann::json j;
              decode::Fix fix;
              if (!err.empty()) {
                fix.reason = err;
                ++unreadable;
              } else {
                fix = decoder.decode(img);
                if (!f->debug.empty()) {
                  std::string safe = name;
                  for (char& ch : safe)
                    if (ch == '/' || ch == '#' || ch == ' ') ch = '_';
                  cv::imwrite((fs::path(f->debug) / (safe + ".debug.png")).string(), decoder.debug_overlay(img, fix));
                }
              }
              ++frames;
              if (fix.status == "fix") ++fixes;
              const std::string line = fix.to_json(name).dump();
              std::lock_guard<std::mutex> lock(out_mutex);
              std::cout << line << "\n";
            };
            // A simple pool over a list of jobs (images read by the workers).
            std::vector<Job> jobs;
            for (const auto& file : files) {
              if (is_video(file)) {
                cv::VideoCapture cap(file);
                if (!cap.isOpened()) {
                  jobs.push_back({file, {}, "cannot open video"});
                  continue;
                }
                cv::Mat frame;
                for (int k = 0; cap.read(frame); ++k) jobs.push_back({file + "#" + std::to_string(k), frame.clone(), ""});
              } else {
                jobs.push_back({file, {}, ""});
              }
            }
            std::atomic<std::size_t> next{0};
            auto worker = [&] {
              for (std::size_t k = next++; k < jobs.size(); k = next++) {
                Job& job = jobs[k];
                if (job.image.empty() && job.error.empty()) {
                  std::error_code ec;
                  if (!fs::exists(job.name, ec)) job.error = "no such file";
                  else {
                    try {
                      job.image = cv::imread(job.name, cv::IMREAD_UNCHANGED);
                    } catch (const cv::Exception&) {
                      job.image.release();
                    }
                    if (job.image.empty()) job.error = "not a readable image";
                  }
                }
                emit(job.name, job.image, job.error);
                job.image.release();
              }
            };
            std::vector<std::thread> pool;
            for (int t = 1; t < f->threads; ++t) pool.emplace_back(worker);
            worker();
            for (auto& t : pool) t.join();
            if (!f->quiet)
              std::cerr << "decode: " << frames << " frames, " << fixes << " fixes, " << (frames - fixes) << " no_fix"
                        << (unreadable ? ", " + std::to_string(unreadable.load()) + " unreadable" : "") << "\n";
            return 0;
          }};
}

}  // namespace guidepath::app
