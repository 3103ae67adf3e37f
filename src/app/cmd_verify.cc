// `guidepath verify` (SPEC §4, issue 7): a drive's frames in, report.json and
// report.html out; exit 1 when defects were found, 0 when none.
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <filesystem>
#include <iostream>
#include <map>
#include <optional>
#include <set>
#include <mutex>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <thread>

#include "app/commands.h"
#include "app/inputs.h"
#include "app/work_queue.h"
#include "common/atomic_file.h"
#include "common/error.h"
#include "common/format.h"
#include "verify/verify.h"

namespace guidepath::app {

namespace {

namespace fs = std::filesystem;

struct VerifyFlags {
  std::vector<std::string> inputs;
  std::string layout, camera, out;
  int threads = 0;
  bool quiet = false;
  verify::VerifyOptions options;
};

struct Job {
  int frame = 0;
  std::string name;
  std::string file;  // read by the worker (images)
  cv::Mat image;     // decoded by the reader (videos)
  std::optional<decode::Decoder::Prior> prior;
};

}  // namespace

Command add_verify_command(CLI::App& parent) {
  auto f = std::make_shared<VerifyFlags>();
  CLI::App* sub = parent.add_subcommand("verify", "Prove that an installed track reads right: a drive's frames -> report.json + report.html");
  sub->add_option("INPUT", f->inputs, "Video(s), images, folders or glob patterns of the drive, in driving order")->required();
  sub->add_option("--layout", f->layout, "layout.json of the installed tape")->required();
  sub->add_option("--camera", f->camera, "Calibration (camera.json, OpenCV YAML/XML, ROS camera_info)");
  sub->add_option("-o,--out", f->out, "Folder for report.json and report.html")->required();
  sub->add_option("--threads", f->threads, "Frames in parallel (default: all cores)");
  sub->add_option("--page", f->options.page, "Page the tape was printed on, for strip numbers (default: the layout's)");
  sub->add_option("--shift-tolerance-mm", f->options.shift_tolerance_mm, "A strip displaced along the track by more than this is 'shifted' (default 2)");
  sub->add_option("--min-views", f->options.min_views, "Frames a cell must be seen in before it is judged (default 2)");
  sub->add_flag("-q,--quiet", f->quiet, "No progress or summary on stderr");
  sub->footer(
      "Exit code: 0 the track reads right where the drive saw it, 1 defects found, 2 bad input.\n"
      "Defect types: damaged, unreadable, reversed, swapped, foreign, missing, shifted (SPEC §4).\n"
      "Example:\n"
      "  guidepath simulate --layout out/warehouse/layout.json --camera examples/cameras/cart.json --install examples/install-faulty.json \\\n"
      "      --route main --from 1500 --to 5500 --speed 1500 -o out/faulty-drive\n"
      "  guidepath verify out/faulty-drive --layout out/warehouse/layout.json -o out/verify");
  return {sub, [f] {
            const unsigned hw = std::max(1u, std::thread::hardware_concurrency());
            const int threads = f->threads == 0 ? static_cast<int>(hw) : f->threads;
            if (threads < 1 || threads > 64) throw_input_error("--threads", "must be 1..64");
            f->options.check();
            const gen::Layout layout = gen::read_layout(f->layout);
            std::optional<Camera> camera;
            if (!f->camera.empty()) camera = read_camera(f->camera);
            const auto files = expand_inputs(f->inputs);
            if (files.empty()) throw_input_error("INPUT", "no images or videos found in " + f->inputs.front() + ": give the drive's video or frames");
            // Open every video before any work: an unreadable one is bad input.
            std::vector<std::unique_ptr<cv::VideoCapture>> videos(files.size());
            long total = 0;
            for (std::size_t k = 0; k < files.size(); ++k) {
              std::error_code ec;
              if (!fs::exists(files[k], ec)) throw_input_error(files[k], "no such file");
              if (is_video(files[k])) {
                videos[k] = std::make_unique<cv::VideoCapture>(files[k]);
                if (!videos[k]->isOpened()) throw_input_error(files[k], "cannot open this video (not a video, or a codec OpenCV lacks): give frames as images instead");
                total += std::max(0L, static_cast<long>(videos[k]->get(cv::CAP_PROP_FRAME_COUNT)));
              } else {
                ++total;
              }
            }
            const verify::Verifier verifier(layout, camera, f->options);
            ensure_directory(f->out, "-o");
            std::mutex mutex;
            constexpr std::size_t kKeepBytes = std::size_t(1) << 30;
            std::map<int, std::pair<std::string, cv::Mat>> kept;  // frame -> (name, image) without a fix
            std::size_t kept_bytes = 0;
            constexpr int kMaxThumbnails = 2000;  // about 0.5 GiB at 640x360
            int thumbs = 0;
            std::vector<verify::FrameResult> results;
            std::vector<std::string> unreadable;
            std::atomic<long> done{0};
            const bool tty = !f->quiet && ::isatty(STDERR_FILENO);
            const auto t0 = std::chrono::steady_clock::now();
            auto last = t0;
            long todo = total;
            std::string stage = "reading";
            auto progress = [&](bool final) {
              if (!tty) return;
              const auto now = std::chrono::steady_clock::now();
              if (!final && now - last < std::chrono::milliseconds(200)) return;
              last = now;
              const double el = std::chrono::duration<double>(now - t0).count();
              const long d = done.load();
              const double rate = el > 0 ? d / el : 0;
              const long n = std::max(todo, d);
              const int width = 30, filled = n ? static_cast<int>(width * std::min(d, n) / n) : 0;
              std::cerr << "\rverify " << stage << " [" << std::string(static_cast<std::size_t>(filled), '#') << std::string(static_cast<std::size_t>(width - filled), '.')
                        << "] " << d << "/" << n << " frames, " << fmt(rate, 0) << " frames/s, " << (rate > 0 ? fmt(std::max(0L, n - d) / rate, 0) : std::string("?"))
                        << " s left   " << (final ? "\n" : "") << std::flush;
            };
            // One pass over the inputs in driving order: `want` picks the
            // frames (and their priors); workers observe them in parallel.
            auto run_pass = [&](const std::map<int, decode::Decoder::Prior>* want) {
              WorkQueue<Job> queue(static_cast<std::size_t>(threads) * 4);
              std::vector<verify::FrameResult> out;
              auto worker = [&] {
                Job job;
                while (queue.pop(job)) {
                  if (job.image.empty()) {
                    try {
                      job.image = cv::imread(job.file, cv::IMREAD_GRAYSCALE);
                    } catch (const cv::Exception&) {
                      job.image.release();
                    }
                  }
                  if (job.image.channels() == 3) {
                    cv::Mat grey;
                    cv::cvtColor(job.image, grey, cv::COLOR_BGR2GRAY);  // once, not in each stage
                    job.image = grey;
                  }
                  verify::FrameResult r;
                  const bool ok = !job.image.empty();
                  if (ok) r = verifier.observe(job.frame, job.name, job.image, job.prior ? &*job.prior : nullptr);
                  ++done;
                  std::lock_guard<std::mutex> l(mutex);
                  // Frames without a fix are kept for the next pass (up to a
                  // memory cap) rather than decoded from the video again.
                  if (ok && !r.fix && kept_bytes + job.image.total() * job.image.elemSize() <= kKeepBytes) {
                    kept_bytes += job.image.total() * job.image.elemSize();
                    kept[job.frame] = {job.name, job.image};
                  }
                  // Thumbnails (for the report's pictures) up to a memory cap.
                  if (!r.thumbnail.empty()) {
                    if (thumbs >= kMaxThumbnails) r.thumbnail.release();
                    else ++thumbs;
                  }
                  if (!ok) {
                    if (!want) unreadable.push_back(job.name);
                    r.frame = job.frame;
                    r.name = job.name;
                    r.reason = "not a readable image";
                  }
                  out.push_back(std::move(r));
                  progress(false);
                }
              };
              std::vector<std::thread> pool;
              for (int t = 0; t < threads; ++t) pool.emplace_back(worker);
              // Frames kept from the last pass first, straight from memory.
              std::map<int, std::pair<std::string, cv::Mat>> from_memory;
              std::set<int> queued;
              if (want) {
                std::lock_guard<std::mutex> l(mutex);
                from_memory.swap(kept);
                kept_bytes = 0;
              }
              bool need_inputs = !want;
              if (want)
                for (const auto& [fr, p] : *want) {
                  const auto it = from_memory.find(fr);
                  if (it != from_memory.end()) {
                    queue.push({fr, it->second.first, "", it->second.second, p});
                    queued.insert(fr);
                  }
                  else need_inputs = true;
                }
              from_memory.clear();
              int frame = 0;
              auto wanted = [&](int fr) -> std::optional<std::optional<decode::Decoder::Prior>> {
                if (!want) return std::optional<decode::Decoder::Prior>();
                const auto it = want->find(fr);
                if (it == want->end() || queued.count(fr)) return std::nullopt;
                return std::optional<decode::Decoder::Prior>(it->second);
              };
              for (std::size_t k = 0; k < files.size() && need_inputs; ++k) {
                if (videos[k]) {
                  if (want) {
                    videos[k] = std::make_unique<cv::VideoCapture>(files[k]);  // from the start again
                    if (!videos[k]->isOpened()) throw_input_error(files[k], "cannot open this video a second time");
                  }
                  cv::Mat img;
                  for (int i = 0; videos[k]->grab(); ++i) {
                    const int fr = frame++;
                    const auto w = wanted(fr);
                    if (!w) continue;
                    // A fresh Mat per frame: retrieve() decodes into it, no copy.
                    img = cv::Mat();
                    if (!videos[k]->retrieve(img)) continue;
                    queue.push({fr, files[k] + "#" + std::to_string(i), "", img, *w});
                  }
                } else {
                  const int fr = frame++;
                  const auto w = wanted(fr);
                  if (w) queue.push({fr, files[k], files[k], {}, *w});
                }
              }
              queue.close();
              for (auto& t : pool) t.join();
              return out;
            };
            results = run_pass(nullptr);
            progress(true);
            // Frames without a fix, again, placed by the drive's continuity
            // (twice: a new fix can place its neighbours).
            for (int pass = 0; pass < 2; ++pass) {
              std::map<int, decode::Decoder::Prior> want;
              for (const auto& [fr, p] : verifier.priors(results)) want[fr] = p;
              if (want.empty()) break;
              done = 0;
              todo = static_cast<long>(want.size());
              stage = "placing";
              int gained = 0;
              std::map<int, std::size_t> pos;
              for (std::size_t k = 0; k < results.size(); ++k) pos[results[k].frame] = k;
              for (auto& r : run_pass(&want))
                if (r.fix) {
                  results[pos[r.frame]] = std::move(r);
                  ++gained;
                }
              progress(true);
              if (gained == 0) break;
            }
            if (results.empty()) throw_input_error(files.front(), "no frames could be read from the input");
            if (unreadable.size() == results.size()) throw_input_error(unreadable.front(), "none of the inputs is a readable image");
            const int fixes = static_cast<int>(std::count_if(results.begin(), results.end(), [](const verify::FrameResult& r) { return r.fix; }));
            if (fixes == 0)
              throw_input_error(f->layout, "no frame could be placed on this layout (" + std::to_string(results.size()) +
                                               " frames): is it the layout of the tape in the drive, and the camera the one that took it?");
            const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
            double median_decode_ms = 0, median_cells_ms = 0;
            {
              // Median time per frame (first pass): the decoder and the cell reading after it.
              std::vector<double> dm, om;
              for (const auto& r : results) {
                if (r.from_prior) continue;
                dm.push_back(r.decode_ms);
                om.push_back(r.observe_ms - r.decode_ms);
              }
              auto med = [](std::vector<double> v) {
                if (v.empty()) return 0.0;
                std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
                return v[v.size() / 2];
              };
              median_decode_ms = med(dm);
              median_cells_ms = med(om);
            }
            const verify::Report rep = verifier.report(std::move(results));
            nlohmann::json j = verify::report_json(rep, layout);
            j["summary"]["unreadable_frames"] = unreadable.size();
            j["summary"]["seconds"] = seconds;
            j["summary"]["frames_per_second"] = seconds > 0 ? rep.frames / seconds : 0.0;
            j["summary"]["threads"] = threads;
            j["summary"]["median_decode_ms"] = median_decode_ms;
            j["summary"]["median_cells_ms"] = median_cells_ms;
            FileBatch batch(f->out);
            batch.add("report.json", j.dump(1) + "\n");
            batch.add("report.html", verify::report_html(rep, layout));
            batch.commit();
            if (!f->quiet) {
              for (const auto& u : unreadable) std::cerr << "verify: " << u << ": not a readable image (skipped)\n";
              std::cerr << "verify: " << rep.frames << " frames (" << rep.frames_with_fix << " with a fix) in " << fmt(seconds, 3) << " s, "
                        << j["summary"]["covered"].get<std::uint64_t>() << "/" << j["summary"]["glyphs"].get<std::uint64_t>() << " glyphs covered, "
                        << rep.defects.size() << " defects; wrote " << (fs::path(f->out) / "report.json").string() << " and report.html\n";
              for (const auto& d : rep.defects)
                std::cerr << "  " << d.type << ": route " << layout.routes[static_cast<std::size_t>(d.route)].id << " indices " << d.index_from << "-" << d.index_to
                          << ", strip " << d.strip << ": " << d.detail << "\n";
            }
            return rep.good() ? 0 : 1;
          }};
}

}  // namespace guidepath::app
