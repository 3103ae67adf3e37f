// `guidepath decode` (SPEC §4): images, folders, globs and videos in, one
// JSON object per frame out (JSON Lines), a summary line on stderr.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <mutex>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>
#include <thread>

#include "app/commands.h"
#include "app/inputs.h"
#include "app/work_queue.h"
#include "common/atomic_file.h"
#include "common/camera.h"
#include "common/error.h"
#include "decode/decoder.h"
#include "gen/layout.h"

namespace guidepath::app {

namespace {

namespace fs = std::filesystem;

const decode::DecodeOptions kDefaults;  // the defaults flags start from

struct DecodeFlags {
  std::vector<std::string> inputs;
  std::string layout, camera, debug;
  int threads = 1;
  bool quiet = false;
  bool same_camera = false;
  std::string pipeline = "default", thesis_pose = "auto";
  bool profile = false;
  int profile_patch = 2;
  bool outline_corners = false;
  bool outlines_as_seen = false;
  bool full_resolution = false, no_full_resolution_retry = false;
  bool no_blur_rule = false;
  bool no_lens_estimate = false;
  double foreign_limit = kDefaults.max_foreign_match;
  bool check_cell_grids = false, check_small_cell_grids = false, no_check_small_cell_grids = false;
  bool cross_check_far_cells = false, no_cross_check_far_cells = false;
  std::string near;  // ROUTE,S_MM,RADIUS_MM
};

// --near ROUTE,S_MM,RADIUS_MM: the prior every frame is decoded with.
decode::Decoder::Prior parse_near(const std::string& text, const gen::Layout& layout) {
  const auto bad = [&](const std::string& why) { throw_input_error("--near", why + " (got '" + text + "'; give ROUTE,S_MM,RADIUS_MM, e.g. main,2400,50)"); };
  std::vector<std::string> parts;
  std::size_t from = 0;
  for (std::size_t comma; (comma = text.find(',', from)) != std::string::npos; from = comma + 1) parts.push_back(text.substr(from, comma - from));
  parts.push_back(text.substr(from));
  if (parts.size() != 3) bad("needs three values");
  decode::Decoder::Prior prior;
  prior.route = parts[0];
  const gen::RouteLayout* route = nullptr;
  for (const auto& r : layout.routes)
    if (r.id == prior.route) route = &r;
  if (!route) bad("no route '" + prior.route + "' in the layout");
  auto number = [&](const std::string& v, const char* what) {
    std::size_t used = 0;
    double x = 0;
    try {
      x = std::stod(v, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != v.size() || v.empty() || !std::isfinite(x)) bad(std::string(what) + " is not a number");
    return x;
  };
  prior.s_mm = number(parts[1], "S_MM");
  prior.radius_mm = number(parts[2], "RADIUS_MM");
  const double length = route->geometry.length_mm();
  if (prior.s_mm < 0 || prior.s_mm > length) bad("S_MM must be within the route's 0 .. " + std::to_string(static_cast<long>(std::lround(length))) + " mm");
  if (!(prior.radius_mm > 0)) bad("RADIUS_MM must be positive");
  return prior;
}

}  // namespace

Command add_decode_command(CLI::App& parent) {
  auto f = std::make_shared<DecodeFlags>();
  CLI::App* sub = parent.add_subcommand("decode", "Camera images or video -> absolute track position, one JSON line per frame");
  sub->add_option("IMAGE", f->inputs, "Images, folders, glob patterns or videos")->required();
  sub->add_option("--layout", f->layout, "layout.json of the installed tape")->required();
  sub->add_option("--camera", f->camera, "Calibration (camera.json, OpenCV YAML/XML, ROS camera_info): undistorts before positioning");
  sub->add_option("--debug", f->debug,
                  "Folder for an overlay per frame (glyphs by bit, window, fix) and a picture of each stage before it (NAME.1_threshold.png, "
                  "2_components, 3_glyphs, 4_chains)");
  sub->add_option("--threads", f->threads, "Frames decoded in parallel (default 1)");
  sub->add_flag("-q,--quiet", f->quiet, "No summary line on stderr");
  sub->add_flag("--same-camera", f->same_camera,
                "Without --camera: all images come from one camera, so keep one running estimate of its focal length over them (videos always keep one each)");
  sub->add_flag("--profile", f->profile,
                "With --camera: the 3D profile of the visible track, each glyph's position in the frame of the floor under the camera "
                "(x forward, y left, z up), beside the flat-earth model's where the camera file gives a mount");
  sub->add_option("--profile-patch", f->profile_patch,
                  "Each profile point from the pose of its glyph and this many neighbours each side (default 2; 0: the glyph alone, as the thesis)")
      ->check(CLI::Range(0, 20));
  sub->add_option("--near", f->near,
                  "ROUTE,S_MM,RADIUS_MM: the position is known to lie there (odometry, the last fix): only positions within RADIUS_MM of "
                  "S_MM are candidates, so fewer glyphs give a fix at the same wrong-fix bound");
  sub->add_flag("--outline-corners", f->outline_corners,
                "Position and camera pose from the glyph outlines' corners, not refined to sub-pixel edges (saves about 0.25 ms on a forward view of "
                "40-odd glyphs; the calibrated forward camera's yaw is then several times worse)");
  sub->add_flag("--outlines-as-seen", f->outlines_as_seen,
                "Glyph outlines as seen: no common growth (ink spread in print, a sharp drawing's half pixel) estimated along the tape and "
                "taken off their corners; beside a straight tape such growth moves the position across");
  auto* full_res = sub->add_flag("--full-resolution", f->full_resolution,
                                 "Glyphs found at full resolution in every frame (by default frames of 1280x720 and more are searched at half "
                                 "resolution, and again at full where they show blobs of a small glyph's size but too few glyphs): for glyphs "
                                 "of under 3 px a module, at about four times the search's cost");
  sub->add_flag("--no-full-resolution-retry", f->no_full_resolution_retry,
                "No second search at full resolution in frames of 1280x720 and more that the half-resolution search leaves short of "
                "glyphs (a floor's noise at full resolution costs several ms a frame where the retry runs)")
      ->excludes(full_res);
  sub->add_flag("--no-blur-rule", f->no_blur_rule,
                "Cells read at their predicted place count as they read whatever the motion blur along the tape (by default one "
                "blurred over 3 of its modules, as measured on the glyphs' edges, counts as weak and over 4 is an erasure: such cells "
                "misread far more often than the wrong-fix bound assumes; the blur measured is in the output as motion_blur_px)");
  sub->add_flag("--no-lens-estimate", f->no_lens_estimate,
                "Without --camera: no radial lens distortion fitted from the tape (by default it is fitted with the position's "
                "homography, about the frame's centre, and taken off the corners where the fit tells it from none; the shift it puts "
                "on the frame's corner, as a fraction of its radius, is in the output as lens_shift)");
  sub->add_option("--foreign-limit", f->foreign_limit,
                  "The chance, at most, that a frame of a tape not in the layout (another sequence, a mixed-up layout file, a foreign strip) "
                  "gives a fix: the fewest glyphs a fix needs grow with the layout's length and shrink with this (default 1e-4: a head "
                  "over a 9,748-glyph layout needs 27 read; 1e-3 needs 24 and bounds a foreign tape's chance ten times higher: docs/DECISIONS.md, 'The foreign-tape limit: 1e-3 tried')")
      ->capture_default_str();
  auto* every_cell = sub->add_flag("--check-cell-grids", f->check_cell_grids,
                                   "The grid check of --no-check-small-cell-grids for cells of every size, not only those under 4 px a "
                                   "module (the acceptance rule's misread rates then hold on every oblique far field drawn from the SPEC "
                                   "alone, at some hard views' fixes; docs/DECISIONS.md)");
  // Each default-on check as two plain flags (CLI11's "--x,!--no-x" prints
  // the negation's value in the help, "{false}", as if it were the default).
  auto* no_small = sub->add_flag("--no-check-small-cell-grids", f->no_check_small_cell_grids,
                                 "Turns off the default grid check for small cells: a glyph under 4 px a module read at a cell its chain "
                                 "predicts counts as weak, and under 0.5 confidence as an erasure, where the grid leaves 2 or more of the "
                                 "modules both bits share on the wrong side of the middle (the far cells where views drawn from the SPEC "
                                 "misread; docs/DECISIONS.md)")
                       ->excludes(every_cell);
  sub->add_flag("--check-small-cell-grids", f->check_small_cell_grids, "That check, on by default (for scripts that name it)")->excludes(no_small);
  auto* no_cross = sub->add_flag("--no-cross-check-far-cells", f->no_cross_check_far_cells,
                                 "Turns off the default cross-check: each glyph under 4 px a module read unsurely at a cell its chain "
                                 "predicts is read again where the bent strip through the chain's 40 nearest glyphs puts it, the surer "
                                 "read kept, neither where they differ (fewer misreads in oblique far fields; docs/DECISIONS.md)");
  sub->add_flag("--cross-check-far-cells", f->cross_check_far_cells, "That cross-check, on by default (for scripts that name it)")->excludes(no_cross);
  sub->add_option("--pipeline", f->pipeline,
                  "default, or thesis: the thesis' nine steps (histogram-valley threshold, chain codes, split-and-merge, trusion parser, "
                  "tree search, geometric hashing, per-glyph 3D, neighbour ordering, Algorithm V.2) for comparison; its window has no "
                  "error check, so it can give wrong fixes")
      ->check(CLI::IsMember({"default", "thesis"}));
  sub->add_option("--thesis-pose", f->thesis_pose,
                  "With --pipeline thesis, each glyph's 3D position: auto (flat-earth with a camera mount, least squares with a camera, "
                  "else image positions), flat-earth, least-squares or image")
      ->check(CLI::IsMember({"auto", "flat-earth", "least-squares", "image"}));
  sub->footer(
      "Examples:\n"
      "  guidepath decode out/drive --layout out/wh/layout.json\n"
      "  guidepath decode 'frames/*.png' --layout layout.json --camera cam.yaml --debug out/dbg --threads 2\n"
      "  guidepath decode head.png --layout layout.json --near main,2400,8   (a head that sees few glyphs, its position known to 8 mm)\n"
      "Output (SPEC §4): {\"image\", \"status\": \"fix\"|\"no_fix\", \"reason\", \"route\", \"index\", \"s_mm\", \"lateral_mm\", ...}");
  return {sub, [f] {
            if (f->threads < 1 || f->threads > 64) throw_input_error("--threads", "must be 1..64");
            const gen::Layout layout = gen::read_layout(f->layout);
            std::optional<Camera> camera;
            if (!f->camera.empty()) camera = read_camera(f->camera);
            decode::DecodeOptions options;
            options.pipeline = f->pipeline;
            options.thesis.pose = f->thesis_pose;
            options.refine_corners = !f->outline_corners;
            options.correct_outline_dilation = !f->outlines_as_seen;
            if (f->full_resolution) options.detect_scale = 1;
            options.full_resolution_retry = !f->no_full_resolution_retry;
            if (f->no_blur_rule) options.blur_weak_modules = 0;
            if (f->no_lens_estimate) options.estimate_lens = false;
            if (!(f->foreign_limit > 0 && f->foreign_limit < 1)) throw_input_error("--foreign-limit", "must be in (0, 1), e.g. 1e-3 or 1e-4");
            options.max_foreign_match = f->foreign_limit;
            if (f->check_cell_grids) options.cell_max_shared_wrong_below_px = 1e9;  // every cell
            else if (f->no_check_small_cell_grids) options.cell_max_shared_wrong = -1;
            options.fill_cross_check = !f->no_cross_check_far_cells;
            options.profile = f->profile;
            options.debug = !f->debug.empty();
            options.profile_patch_glyphs = f->profile_patch;
            if (f->profile && !camera) throw_input_error("--profile", "needs --camera (the profile is metric 3D)");
            if (f->thesis_pose != "auto" && f->pipeline != "thesis") throw_input_error("--thesis-pose", "needs --pipeline thesis");
            if ((f->thesis_pose == "flat-earth" || f->thesis_pose == "least-squares") && !camera)
              throw_input_error("--thesis-pose", f->thesis_pose + " needs --camera");
            if (f->thesis_pose == "flat-earth" && !camera->mount)
              throw_input_error("--thesis-pose", "flat-earth needs a camera file with a mount (height_mm, pitch_deg): " + f->camera);
            std::optional<decode::Decoder::Prior> prior;
            if (!f->near.empty()) prior = parse_near(f->near, layout);
            const decode::Decoder decoder(layout, camera, options);
            if (!f->debug.empty()) ensure_directory(f->debug, "--debug");
            const auto files = expand_inputs(f->inputs);
            if (files.empty()) throw_input_error("IMAGE", "no images found in the given paths");
            struct Job {
              std::string name;
              cv::Mat image;
              std::string error;
              int stream = -1;  // frames of one camera (a video; all images with --same-camera): one running focal estimate
            };
            // Self-calibration across frames of one camera (self_calibrate.h): each frame's f
            // joins the running estimate, and frames are posed with it once it is surer than theirs.
            std::map<int, decode::FocalTracker> trackers;
            std::mutex tracker_mutex;
            auto running_focal = [&](int stream, const cv::Mat& img, decode::Fix& fix) {
              if (stream < 0 || camera) return;
              std::lock_guard<std::mutex> lock(tracker_mutex);
              decode::FocalTracker& tr = trackers[stream];
              if (fix.status == "fix" && fix.camera && fix.camera->focal_source == "frame") tr.add(fix.camera->focal_px, fix.camera->focal_sigma_px);
              if (tr.frames() < 3) return;
              const double own = fix.camera ? fix.camera->focal_sigma_px : 1e300;
              if (fix.status == "fix" && tr.sigma_px() < own) decoder.repose(fix, tr.f_px(), tr.sigma_px());
              decoder.reread_marker(img, fix, tr.f_px());
            };
            std::mutex out_mutex;
            std::atomic<int> fixes{0}, frames{0}, unreadable{0};
            auto emit = [&](const std::string& name, const cv::Mat& img, const std::string& err, int stream) {
              nlohmann::json j;
              decode::Fix fix;
              if (!err.empty()) {
                fix.reason = err;
                ++unreadable;
              } else {
                fix = prior ? decoder.decode_near(img, *prior) : decoder.decode(img);
                running_focal(stream, img, fix);
                if (!f->debug.empty()) {
                  std::string safe = name;
                  for (char& ch : safe)
                    if (ch == '/' || ch == '#' || ch == ' ') ch = '_';
                  // Each picture whole or not at all (a temporary name, then renamed);
                  // one that cannot be written is said on stderr, and decoding goes on.
                  auto write_png = [&](const fs::path& path, const cv::Mat& pic) {
                    try {
                      std::vector<unsigned char> png;
                      cv::imencode(".png", pic, png);
                      write_file_atomic(path, std::string(png.begin(), png.end()));
                    } catch (const std::exception& e) {
                      std::lock_guard<std::mutex> lock(out_mutex);
                      std::cerr << "guidepath decode: --debug: " << e.what() << "\n";
                    }
                  };
                  // Each stage's picture (DecodeOptions::debug), the last, "fix",
                  // as the overlay; a frame refused before any stage (too small)
                  // has none, and its overlay is drawn here.
                  int k = 0;
                  bool overlay = false;
                  for (const auto& [stage, pic] : fix.debug_images) {
                    overlay = overlay || stage == "fix";
                    write_png(fs::path(f->debug) / (safe + (stage == "fix" ? std::string(".debug") : "." + std::to_string(++k) + "_" + stage) + ".png"), pic);
                  }
                  if (!overlay) write_png(fs::path(f->debug) / (safe + ".debug.png"), decoder.debug_overlay(img, fix));
                  fix.debug_images.clear();
                }
              }
              ++frames;
              if (fix.status == "fix") ++fixes;
              const std::string line = fix.to_json(name).dump();
              std::lock_guard<std::mutex> lock(out_mutex);
              std::cout << line << "\n";
            };
            // The reader (this thread) hands frames to the workers through a
            // bounded queue: images are read by the workers, video frames
            // decoded here in order, never all held at once.
            WorkQueue<Job> queue(static_cast<std::size_t>(f->threads) * 4);
            auto worker = [&] {
              Job job;
              while (queue.pop(job)) {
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
                emit(job.name, job.image, job.error, job.stream);
              }
            };
            std::vector<std::thread> pool;
            for (int t = 0; t < f->threads; ++t) pool.emplace_back(worker);
            int videos = 0;
            for (const auto& file : files) {
              if (is_video(file)) {
                cv::VideoCapture cap(file);
                ++videos;
                if (!cap.isOpened()) {
                  queue.push({file, {}, "cannot open video", -1});
                  continue;
                }
                cv::Mat frame;
                for (int k = 0; cap.read(frame); ++k) {
                  queue.push({file + "#" + std::to_string(k), frame, "", videos});
                  frame = cv::Mat();  // the next frame into a fresh buffer: no copy
                }
              } else {
                queue.push({file, {}, "", f->same_camera ? 0 : -1});
              }
            }
            queue.close();
            for (auto& t : pool) t.join();
            if (!f->quiet)
              std::cerr << "decode: " << frames << " frames, " << fixes << " fixes, " << (frames - fixes) << " no_fix"
                        << (unreadable ? ", " + std::to_string(unreadable.load()) + " unreadable" : "") << "\n";
            return 0;
          }};
}

}  // namespace guidepath::app
