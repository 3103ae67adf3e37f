// `guidepath rect`: the dominant rectangle of each image (or its corners
// given) to focal length, aspect ratio and the camera's pose relative to
// it, by coupled line cameras (CLC.md), one JSON line per image.
#include <filesystem>
#include <iostream>
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "app/commands.h"
#include "app/inputs.h"
#include "common/atomic_file.h"
#include "common/camera.h"
#include "common/error.h"
#include "decode/rect_reader.h"

namespace guidepath::app {

namespace {

namespace fs = std::filesystem;

struct RectFlags {
  std::vector<std::string> inputs;
  std::string quad, camera, debug;
  decode::RectReadOptions o;
  bool no_lsd = false;
};

// "x0,y0,x1,y1,x2,y2,x3,y3" (pixels).
rect::Quad parse_quad(const std::string& s) {
  const std::vector<double> v = parse_numbers(s, "--quad", "give x0,y0,x1,y1,x2,y2,x3,y3 in pixels");
  if (v.size() != 8) throw_input_error("--quad", "expected 8 numbers x0,y0,...,x3,y3 (got " + std::to_string(v.size()) + ")");
  rect::Quad q;
  for (int i = 0; i < 4; ++i) q[static_cast<std::size_t>(i)] = cv::Vec2d(v[static_cast<std::size_t>(2 * i)], v[static_cast<std::size_t>(2 * i + 1)]);
  return q;
}

}  // namespace

Command add_rect_command(CLI::App& parent) {
  auto f = std::make_shared<RectFlags>();
  CLI::App* sub = parent.add_subcommand("rect", "One rectangle in an image -> focal length, aspect ratio and camera pose (coupled line cameras)");
  sub->add_option("IMAGE", f->inputs, "Images or folders")->required();
  sub->add_option("--quad", f->quad, "The corners x0,y0,x1,y1,x2,y2,x3,y3 (pixels, in order around the rectangle) instead of detecting them");
  sub->add_option("--width-mm", f->o.width_mm, "Length of side V0V1 in mm (of a detected rectangle: its longer side): positions in mm (default: half-diagonal = 1)");
  sub->add_option("--aspect", f->o.aspect, "Known aspect |V0V1|/|V1V2| (the pose by IPPE at the focal length found or given)");
  sub->add_option("--camera", f->camera, "Calibration file: the known-f path (no focal length estimated)");
  sub->add_option("--max-sigma-f", f->o.max_sigma_f, "Trust gate: predicted sigma of f at most this fraction of f (default 0.05)");
  sub->add_option("--corner-sigma", f->o.corner_sigma_px, "Corner noise assumed by the gate, px (default 0.5)");
  sub->add_option("--min-area", f->o.detect.min_area_fraction, "Smallest rectangle, as a fraction of the image (default 0.002)");
  sub->add_flag("--refine", f->o.refine_given, "Snap the --quad corners to the image's edges");
  sub->add_flag("--no-lsd", f->no_lsd, "Detect without LSD's line-segment support (faster, less selective)");
  sub->add_option("--debug", f->debug, "Folder for NAME.quad.png (the quad found) and NAME.rectified.png");
  sub->footer(
      "Examples:\n"
      "  guidepath rect photo.jpg --width-mm 600\n"
      "  guidepath rect photo.jpg --quad 212.1,586.3,721.9,774.1,840.3,435.1,371.1,319.8 --debug out/rect\n"
      "  guidepath rect frames/ --camera cam.yaml --width-mm 600 --aspect 1.5\n"
      "Output: {\"image\", \"status\": \"ok\"|\"no_rect\"|\"uncertain\"|\"unobservable\"|\"not_a_rectangle\", \"quad\", \"focal_px\",\n"
      "         \"focal_sigma_px\", \"aspect\", \"width\", \"height\", \"units\", \"camera\": {\"x\", \"y\", \"z\", \"distance\", \"tilt_deg\", ...}}\n"
      "Frames: pixels x right, y down, principal point at the image centre without --camera; the rectangle's frame\n"
      "has its origin at the centre, X along V0->V1, Y along V1->V2, Z = X x Y.");
  return {sub, [f] {
            f->o.detect.use_lsd = !f->no_lsd;
            std::optional<Camera> camera;
            if (!f->camera.empty()) camera = read_camera(f->camera);
            std::optional<rect::Quad> given;
            if (!f->quad.empty()) given = parse_quad(f->quad);
            const decode::RectReader reader(camera, f->o);
            if (!f->debug.empty()) ensure_directory(f->debug, "--debug");
            const auto files = expand_inputs(f->inputs);
            if (files.empty()) throw_input_error("IMAGE", "no images found in the given paths");
            int found = 0;
            for (const auto& file : files) {
              if (is_video(file)) throw_input_error(file, "rect reads images; extract the frames first (or use decode for videos)");
              std::error_code ec;
              if (!fs::exists(file, ec)) throw_input_error(file, "no such file or folder");
              cv::Mat img;
              try {
                img = cv::imread(file, cv::IMREAD_GRAYSCALE);
              } catch (const cv::Exception&) {
                img.release();
              }
              if (img.empty()) throw_input_error(file, "not a readable image (PNG, JPEG, TIFF, PGM...)");
              if (given) decode::check_given_quad(*given, img.size(), "--quad");
              if (camera && (camera->width != img.cols || camera->height != img.rows))
                throw_input_error(file, "the image is " + std::to_string(img.cols) + "x" + std::to_string(img.rows) + " but the camera file " + camera->source +
                                            " is for " + std::to_string(camera->width) + "x" + std::to_string(camera->height));
              const decode::RectResult r = reader.read(img, given);
              found += r.status == "ok";
              if (!f->debug.empty()) {
                const std::string stem = fs::path(file).stem().string();
                std::vector<unsigned char> buf;
                cv::imencode(".png", reader.overlay(img, r), buf);
                write_file_atomic(fs::path(f->debug) / (stem + ".quad.png"), std::string(buf.begin(), buf.end()));
                const cv::Mat rect_img = reader.rectified(img, r);
                if (!rect_img.empty()) {
                  cv::imencode(".png", rect_img, buf);
                  write_file_atomic(fs::path(f->debug) / (stem + ".rectified.png"), std::string(buf.begin(), buf.end()));
                }
              }
              std::cout << r.to_json(file).dump() << "\n";
            }
            std::cerr << "rect: " << files.size() << " images, " << found << " solved\n";
            return 0;
          }};
}

}  // namespace guidepath::app
