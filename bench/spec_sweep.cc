// Random views of tapes drawn from the SPEC alone (tests/blackbox/spec_drawing.h),
// decoded from a layout file of SPEC §3's keys: what a reader that never saw
// gen or render would hit. Each view draws an order 5-16 tape (the SPEC
// default polynomial or another primitive one), a line or a line and an
// arc, a downward or an oblique pinhole camera (five frame sizes, lens and
// camera file at random), either polarity, a floor grey 0-255, smooth or
// aliased drawing, and then contrast, brightness, gamma, vignetting,
// noise, blur and JPEG. Counted: fixes, the views that show enough glyphs
// (fully in the frame at 2.5 px a module or more, at least max(2n + 6, 28))
// and which of them fix, wrong fixes (index off by more than one or s or
// lateral off by more than half a pitch), the track angle and the camera
// block (nadir, height, yaw, pitch, roll, the whole turn, and the error over
// the block's predicted sigmas) of the fixes not wrong, glyphs misread
// against the printed bit (all, and those read at confidence 0.75 or more), and then
// by the acceptance rule's class (acceptance_class) against the misread
// rate the rule assumes of that class, split by how the glyph was read.
//
//   spec_sweep N [--seed S] [--floor G] [--module-px P] [--clean]
//              [--motion-blur M] [--no-split] [--no-retry]
//              [--no-refine] [--no-pose] [--no-nominal] [--no-dilation] [--no-full-res-retry] [--no-flat-blocks] [--no-straddle-check] [--flat-corner-bias]
//              [--cell-max-shared-wrong K] [--cell-check-below-px PX] [--cross-check|--no-cross-check]
//              [--blur-weak M] [--blur-erase M] [--no-refine-for-blur] [--cell-blur-max M]
//              [--lens-without-file] [--no-lens]
//              [--foreign-limit P] [--foreign-layout polynomial|stretch|order]
//              [--list [--save DIR]]
//
// --clean: no photometric degradation; --motion-blur M: a linear blur of M
// modules along the tape's image direction; --no-split / --no-retry: the
// decoder without DecodeOptions::split_dark_regions / retry_window_scale;
// --no-refine: without DecodeOptions::refine_when_extrapolated; --no-pose:
// without DecodeOptions::position_from_pose (views with a camera file);
// --no-nominal: without DecodeOptions::position_from_nominal_pose (views
// without one); --no-dilation: without
// DecodeOptions::correct_outline_dilation; --no-full-res-retry: without
// DecodeOptions::full_resolution_retry; --no-flat-blocks:
// DecodeOptions::flat_block_contrast = 0; --no-straddle-check: without
// DecodeOptions::fill_straddle_check; --flat-corner-bias: without
// DecodeOptions::corner_bias_by_blur; --cell-max-shared-wrong K:
// DecodeOptions::cell_max_shared_wrong (-1: no such rule; default 1);
// --cell-check-below-px PX: DecodeOptions::cell_max_shared_wrong_below_px
// (default 4; 1e9: every cell); --cross-check /
// --no-cross-check: DecodeOptions::fill_cross_check on (the default) / off;
// --blur-weak M / --blur-erase M: DecodeOptions::blur_weak_modules /
// blur_erase_modules (default 3 / 4; --blur-weak 0: no blur rule);
// --no-refine-for-blur: without DecodeOptions::refine_for_blur;
// --cell-blur-max M: DecodeOptions::position_cell_max_blur_modules (default
// 2; 0: no such limit); --lens-without-file: the views drawn through a
// lens (a quarter) decoded without their camera file (by default they get it);
// --no-lens: without DecodeOptions::estimate_lens;
// --foreign-limit P: DecodeOptions::max_foreign_match (default 1e-4);
// --foreign-layout: each view decoded from the layout of a foreign tape
// (the acceptance rule's (c)), so that every fix is wrong: `polynomial`
// another primitive polynomial of the same order, `stretch` the same
// sequence's index range moved past the tape's (views whose period leaves
// no such range are skipped), `order` the SPEC default polynomial of the
// next order (of order 15 for order-16 tapes; skipped where the tape's
// indices do not fit).
// --list: a line for each view that should fix and does not, each wrong or
// inaccurate (> 0.1 pitch) fix, each camera block off by more than 5 % of
// the height or 2 degrees and each view with misreads; --save DIR
// writes each listed view there as view_K.png with its layout view_K.json
// (decode it with `guidepath decode DIR/view_K.png --layout DIR/view_K.json`,
// adding `--camera DIR/view_K.camera.json` where the sweep gave the decoder
// the camera file).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <opencv2/imgcodecs.hpp>
#include <map>
#include <optional>
#include <random>
#include <string>

#include "common/camera.h"
#include "common/primitive.h"
#include "common/window_profile.h"
#include "decode/decoder.h"
#include "decode/stages.h"
#include "gen/layout.h"
#include "tests/blackbox/spec_drawing.h"

using namespace guidepath::spec_drawing;

namespace {

// The floor point a camera sees at a pixel: project() inverted by Newton's
// method from the principal point's floor point (numerical Jacobian).
cv::Point2d floor_seen_at(const SpecCamera& cam, const cv::Point2d& pixel) {
  cv::Point2d q = cam.principal_floor();
  for (int it = 0; it < 30; ++it) {
    const cv::Point2d p = cam.project(q), e = pixel - p;
    if (std::hypot(e.x, e.y) < 1e-9) break;
    const double h = 1e-3 * std::max(1.0, cam.h_mm / 100);
    const cv::Point2d dx = (cam.project(q + cv::Point2d(h, 0)) - p) / h, dy = (cam.project(q + cv::Point2d(0, h)) - p) / h;
    const double det = dx.x * dy.y - dy.x * dx.y;
    if (std::abs(det) < 1e-300) break;
    q += cv::Point2d((e.x * dy.y - dy.x * e.y) / det, (dx.x * e.y - e.x * dx.y) / det);
  }
  return q;
}

struct Args {
  int views = 1000;
  unsigned seed = 1;
  int floor = -1;
  double module_px = -1, motion_blur = 0;
  int cell_max_shared_wrong = guidepath::decode::DecodeOptions{}.cell_max_shared_wrong;
  double cell_check_below_px = guidepath::decode::DecodeOptions{}.cell_max_shared_wrong_below_px;
  double blur_weak = guidepath::decode::DecodeOptions{}.blur_weak_modules, blur_erase = guidepath::decode::DecodeOptions{}.blur_erase_modules;
  double cell_blur_max = guidepath::decode::DecodeOptions{}.position_cell_max_blur_modules;
  bool no_refine_for_blur = false, lens_without_file = false, no_lens = false;
  double foreign_limit = -1;  // --foreign-limit (-1: the decoder's default)
  std::string foreign_layout;  // "", polynomial, stretch or order
  bool clean = false, no_split = false, no_retry = false, no_refine = false, no_pose = false, no_nominal = false, no_dilation = false, no_full_res_retry = false, no_flat_blocks = false, no_straddle_check = false, flat_corner_bias = false, list = false;
  bool cross_check = guidepath::decode::DecodeOptions{}.fill_cross_check;
  std::string save;
};

Args parse(int argc, char** argv) {
  Args a;
  auto value = [&](int& i) {
    if (i + 1 >= argc) {
      std::fprintf(stderr, "spec_sweep: %s needs a value\n", argv[i]);
      std::exit(2);
    }
    return std::string(argv[++i]);
  };
  for (int i = 1; i < argc; ++i) {
    const std::string f = argv[i];
    if (f == "--seed") a.seed = static_cast<unsigned>(std::stoul(value(i)));
    else if (f == "--floor") a.floor = std::stoi(value(i));
    else if (f == "--module-px") a.module_px = std::stod(value(i));
    else if (f == "--motion-blur") a.motion_blur = std::stod(value(i));
    else if (f == "--clean") a.clean = true;
    else if (f == "--no-split") a.no_split = true;
    else if (f == "--no-retry") a.no_retry = true;
    else if (f == "--no-refine") a.no_refine = true;
    else if (f == "--no-pose") a.no_pose = true;
    else if (f == "--no-nominal") a.no_nominal = true;
    else if (f == "--no-dilation") a.no_dilation = true;
    else if (f == "--no-full-res-retry") a.no_full_res_retry = true;
    else if (f == "--no-flat-blocks") a.no_flat_blocks = true;
    else if (f == "--no-straddle-check") a.no_straddle_check = true;
    else if (f == "--flat-corner-bias") a.flat_corner_bias = true;
    else if (f == "--cell-max-shared-wrong") a.cell_max_shared_wrong = std::stoi(value(i));
    else if (f == "--cell-check-below-px") a.cell_check_below_px = std::stod(value(i));
    else if (f == "--blur-weak") a.blur_weak = std::stod(value(i));
    else if (f == "--blur-erase") a.blur_erase = std::stod(value(i));
    else if (f == "--cell-blur-max") a.cell_blur_max = std::stod(value(i));
    else if (f == "--no-refine-for-blur") a.no_refine_for_blur = true;
    else if (f == "--lens-without-file") a.lens_without_file = true;
    else if (f == "--no-lens") a.no_lens = true;
    else if (f == "--foreign-limit") a.foreign_limit = std::stod(value(i));
    else if (f == "--foreign-layout") {
      a.foreign_layout = value(i);
      if (a.foreign_layout != "polynomial" && a.foreign_layout != "stretch" && a.foreign_layout != "order") {
        std::fprintf(stderr, "spec_sweep: --foreign-layout takes polynomial, stretch or order, not %s\n", a.foreign_layout.c_str());
        std::exit(2);
      }
    }
    else if (f == "--cross-check") a.cross_check = true;
    else if (f == "--no-cross-check") a.cross_check = false;
    else if (f == "--list") a.list = true;
    else if (f == "--save") a.save = value(i);
    else if (!f.empty() && f[0] != '-') a.views = std::stoi(f);
    else {
      std::fprintf(stderr, "spec_sweep: unknown option %s (see the comment at the top of bench/spec_sweep.cc)\n", f.c_str());
      std::exit(2);
    }
  }
  return a;
}

}  // namespace

int main(int argc, char** argv) {
  cv::setNumThreads(1);
  const Args args = parse(argc, argv);
  guidepath::decode::DecodeOptions options;
  if (args.no_split) options.split_dark_regions = false;
  if (args.no_retry) options.retry_window_scale = 0;
  if (args.no_refine) options.refine_when_extrapolated = false;
  if (args.no_pose) options.position_from_pose = false;
  if (args.no_nominal) options.position_from_nominal_pose = false;
  if (args.no_dilation) options.correct_outline_dilation = false;
  if (args.no_full_res_retry) options.full_resolution_retry = false;
  if (args.no_flat_blocks) options.flat_block_contrast = 0;
  if (args.no_straddle_check) options.fill_straddle_check = false;
  if (args.flat_corner_bias) options.corner_bias_by_blur = false;
  options.cell_max_shared_wrong = args.cell_max_shared_wrong;
  options.cell_max_shared_wrong_below_px = args.cell_check_below_px;
  options.blur_weak_modules = args.blur_weak;
  options.blur_erase_modules = args.blur_erase;
  options.position_cell_max_blur_modules = args.cell_blur_max;
  options.refine_for_blur = !args.no_refine_for_blur;
  options.estimate_lens = !args.no_lens;
  options.fill_cross_check = args.cross_check;
  if (args.foreign_limit != -1) options.max_foreign_match = args.foreign_limit;
  try {
    options.check();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "spec_sweep: %s\n", e.what());
    return 2;
  }
  // [acceptance class][detected, read at a cell by its samples at
  // fill_match_below_px a module or more, under it, by its pixels]
  long class_reads[4][4] = {}, class_misreads[4][4] = {};
  long decoded = 0;  // views decoded (--foreign-layout skips some)
  // Views showing the glyphs the acceptance rule needs for a fix (plan's
  // count: rule (b) for sure reads over the polynomial's period, rule (c)
  // over the tape's glyphs), and of them fixed; (b) by polynomial, cached.
  long rule_enough = 0, rule_enough_fixed = 0;
  std::map<std::uint64_t, int> wrong_fix_reads;
  long fixes = 0, enough = 0, enough_fixed = 0, wrong = 0, inaccurate = 0, reads = 0, misreads = 0, sure_reads = 0, sure_misreads = 0;
  double sum_es2 = 0, sum_el2 = 0;  // squared s and lateral errors of the fixes not wrong, in pitches
  long accurate_n = 0;
  // SPEC §4's other outputs of the fixes not wrong, against the truth:
  // track_angle_deg, and the camera block by its source ([0] the camera
  // file, [1] self-calibrated).
  struct CameraErrors {
    long n = 0, off = 0;  // blocks, and those off by more than 5 % of the height or 2 degrees
    // With sigmas: blocks whose rotation or nadir error exceeds three of
    // its predicted sigmas, and of those off, how many said so (a sigma
    // over a third of the limit the block broke).
    long with_sigma = 0, beyond_3sigma = 0, off_flagged = 0;
    std::vector<double> turn_ratio, nadir_ratio;  // error over predicted sigma
    double nadir2 = 0, height2 = 0, yaw2 = 0, pitch2 = 0, roll2 = 0, turn2 = 0;
    double nadir_max = 0, height_max = 0, yaw_max = 0, pitch_max = 0, roll_max = 0, turn_max = 0;
  } cam_err[2];
  long angle_n = 0, angle_off = 0;
  double angle2 = 0, angle_max = 0;
  for (int view = 0; view < args.views; ++view) {
    std::mt19937 rng(args.seed * 100003u + static_cast<unsigned>(view));
    auto U = [&](double a, double b) { return std::uniform_real_distribution<double>(a, b)(rng); };
    auto I = [&](int a, int b) { return std::uniform_int_distribution<int>(a, b)(rng); };
    // The tape.
    const int order = I(5, 16);
    std::uint64_t mask = guidepath::default_polynomial(order);
    if (I(0, 3) == 0) {
      int skip = I(0, 20);
      guidepath::for_each_primitive(order, [&](std::uint64_t p) {
        mask = p;
        return skip-- > 0;
      });
    }
    std::vector<int> taps;
    for (int k = order; k >= 0; --k)
      if ((mask >> k) & 1) taps.push_back(k);
    // The camera: its frame, downward or oblique, and the module size from
    // the pixels a module should take at the principal point.
    const std::array<std::pair<int, int>, 5> sizes{{{640, 480}, {1280, 720}, {1920, 1080}, {800, 600}, {1024, 768}}};
    const auto [W, H] = sizes[static_cast<std::size_t>(I(0, 4))];
    const bool down = I(0, 1) == 0;
    const double f = U(0.6, 1.3) * W;
    const double h = down ? U(60, 500) : U(200, 1200);
    const double pitch_deg = down ? U(84, 90) : U(25, 70);
    const double range = down ? h : h / std::sin(pitch_deg * kPi / 180);
    double mpx = U(2.5, down ? 14 : 10);
    if (args.module_px > 0) mpx = args.module_px;
    const double module = std::max(0.3, std::round(mpx * range / f * 20) / 20);
    const double pt = 8 * module;
    const std::uint64_t period = (1ull << order) - 1;
    const double len = std::min(std::min<double>(static_cast<double>(period - 2), 3000) * pt, U(40, 400) * pt);
    SpecRoute route{U(-500, 500), U(-500, 500), U(0, 360), len, 0, 0};
    if (I(0, 2) == 0) {
      route.radius_mm = std::max(3 * pt, U(10, 80) * pt);
      route.arc_deg = (I(0, 1) ? 1 : -1) * U(20, 180);
      route.line_mm = len * U(0.2, 0.8);
    }
    SpecTape tape{order, mask, taps, module, I(0, 4) == 0, 0, pt / 2, route};
    if (I(0, 2) == 0) tape.offset_mm = U(0.5, 3) * pt;
    if (tape.count() + 2 > period) continue;
    tape.first_index = static_cast<std::uint64_t>(I(0, static_cast<int>(std::min<std::uint64_t>(period - tape.count() - 1, 1u << 20))));
    // Over the tape at s (oblique: standing back so the principal point looks there).
    const double cs = U(0.1, 0.9) * route.length();
    double heading;
    const cv::Point2d at = route.at(cs, &heading);
    const double yaw = heading + (down ? U(0, 360) : U(-20, 20)) * kPi / 180;
    const double lateral = U(-4.5, 4.5) * module, back = down ? 0 : h / std::tan(pitch_deg * kPi / 180);
    const cv::Point2d foot = at + lateral * cv::Point2d(-std::sin(heading), std::cos(heading)) - back * cv::Point2d(std::cos(yaw), std::sin(yaw));
    SpecCamera cam{W, H, f, foot.x, foot.y, h, yaw * 180 / kPi, pitch_deg};
    cam.roll_deg = down ? 0 : U(-8, 8);
    const bool lens = I(0, 3) == 0;
    if (lens) {
      cam.dist = {U(-0.3, 0.1), U(0, 0.08), U(-0.002, 0.002), U(-0.002, 0.002), 0};
      cam.cx = (W - 1) / 2.0 + U(-20, 20);
      cam.cy = (H - 1) / 2.0 + U(-20, 20);
    }
    Drawing how{I(0, 255), I(0, 3) != 0};
    if (args.floor >= 0) how.floor_grey = args.floor;
    cv::Mat img = spec_view(tape, cam, how);
    // The photometric chain.
    double contrast = U(0.35, 1.0), bright = U(-40, 40), gamma = U(0.6, 1.6), noise = U(0, 7), blur = U(0, 1.3), vignette = U(0, 0.5);
    int jpeg = I(0, 2) == 0 ? I(30, 95) : 0;
    if (args.clean) contrast = 1, bright = 0, gamma = 1, noise = 0, blur = 0, vignette = 0, jpeg = 0;
    cv::Mat fimg;
    img.convertTo(fimg, CV_32F, 1 / 255.0);
    if (blur > 0.2) cv::GaussianBlur(fimg, fimg, {0, 0}, blur);
    if (args.motion_blur > 0) {
      const double L = args.motion_blur * mpx;
      double th;
      const cv::Point2d a0 = route.at(cs, &th);
      const cv::Point2d pa = cam.project(a0), pb = cam.project(a0 + cv::Point2d(std::cos(th), std::sin(th)));
      const double ang = std::atan2(pb.y - pa.y, pb.x - pa.x);
      const int K = static_cast<int>(std::ceil(L)) | 1;
      cv::Mat k = cv::Mat::zeros(K + 2, K + 2, CV_32F);
      const cv::Point2d c0((K + 1) / 2.0, (K + 1) / 2.0), d(std::cos(ang) * L / 2, std::sin(ang) * L / 2);
      cv::line(k, c0 - d, c0 + d, cv::Scalar(1), 1, cv::LINE_AA);
      k /= cv::sum(k)[0];
      cv::filter2D(fimg, fimg, -1, k);
    }
    cv::pow(fimg, gamma, fimg);
    for (int y = 0; y < H; ++y) {
      float* p = fimg.ptr<float>(y);
      for (int x = 0; x < W; ++x) {
        const double r2 = (std::pow((x - W / 2.0) / (W / 2.0), 2) + std::pow((y - H / 2.0) / (H / 2.0), 2)) / 2;
        p[x] = static_cast<float>(p[x] * (1 - vignette * r2));
      }
    }
    fimg = fimg * (255 * contrast) + (128 * (1 - contrast) + bright);
    cv::Mat nz(H, W, CV_32F);
    cv::theRNG().state = rng();
    cv::randn(nz, 0, noise);
    fimg += nz;
    fimg.convertTo(img, CV_8U);
    if (jpeg) {
      std::vector<uchar> buf;
      cv::imencode(".jpg", img, buf, {cv::IMWRITE_JPEG_QUALITY, jpeg});
      img = cv::imdecode(buf, cv::IMREAD_GRAYSCALE);
    }
    // Glyphs in view: all four corners in the frame, 2.5 px a module or more.
    const std::vector<int> bits = spec_sequence(tape.order, tape.mask, tape.first_index + tape.count());
    const std::vector<cv::Point2d> centres = glyph_centres_in_image(tape, cam);
    int visible = 0;
    for (std::uint64_t k = 0; k < tape.count(); ++k) {
      double gh;
      const cv::Point2d c = route.at(tape.offset_mm + static_cast<double>(k) * pt, &gh);
      const cv::Point2d al(std::cos(gh), std::sin(gh)), le(-std::sin(gh), std::cos(gh));
      std::array<cv::Point2d, 4> q;
      bool in = true;
      for (int j = 0; j < 4 && in; ++j) {
        const cv::Point2d fp = c + ((j == 0 || j == 3) ? -2.5 : 2.5) * module * al + (j < 2 ? 2.5 : -2.5) * module * le;
        if (!cam.sees(fp)) in = false;
        q[static_cast<std::size_t>(j)] = cam.project(fp);
        if (q[static_cast<std::size_t>(j)].x < 2 || q[static_cast<std::size_t>(j)].y < 2 || q[static_cast<std::size_t>(j)].x > W - 3 ||
            q[static_cast<std::size_t>(j)].y > H - 3)
          in = false;
      }
      double side = 1e9;
      for (int j = 0; in && j < 4; ++j) side = std::min(side, cv::norm(q[static_cast<std::size_t>(j)] - q[static_cast<std::size_t>((j + 1) % 4)]));
      if (in && side / 5 >= 2.5) ++visible;
    }
    // Decode from the SPEC-keys layout, with the camera file where the lens needs it (or at random).
    // --foreign-layout: the layout the decoder is given is another tape's.
    SpecTape decoded_tape = tape;
    auto set_polynomial = [&](int n, std::uint64_t p) {
      decoded_tape.order = n;
      decoded_tape.mask = p;
      decoded_tape.taps.clear();
      for (int k = n; k >= 0; --k)
        if ((p >> k) & 1) decoded_tape.taps.push_back(k);
    };
    if (args.foreign_layout == "polynomial") {
      std::uint64_t other = 0;
      guidepath::for_each_primitive(order, [&](std::uint64_t p) {
        other = p;
        return p == mask;  // on to the next while it is the tape's own
      });
      set_polynomial(order, other);
    } else if (args.foreign_layout == "stretch") {
      const std::uint64_t c = tape.count();
      if (tape.first_index + 2 * c + 7 <= period) decoded_tape.first_index = tape.first_index + c + 7;
      else if (tape.first_index >= c + 7) decoded_tape.first_index = tape.first_index - c - 7;
      else continue;
    } else if (args.foreign_layout == "order") {
      const int other = order < 16 ? order + 1 : order - 1;
      set_polynomial(other, guidepath::default_polynomial(other));
      if (tape.first_index + tape.count() > (std::uint64_t{1} << other) - 1) continue;
    }
    const guidepath::gen::Layout layout = guidepath::gen::layout_from_json(spec_layout(decoded_tape), "spec_layout.json");
    ++decoded;
    const bool with_file = (lens || I(0, 3) == 0) && !(lens && args.lens_without_file);
    const guidepath::decode::Decoder decoder(layout, with_file ? std::optional<guidepath::Camera>(cam.file()) : std::nullopt, options);
    const guidepath::decode::Fix fix = decoder.decode(img);
    int view_misreads = 0;
    for (const auto& g : fix.glyphs) {
      if (g.confidence < options.min_confidence) continue;
      double best;
      const std::size_t nearest = nearest_glyph(centres, g.centre, &best);
      if (best >= 2 * g.module_px) continue;
      const bool bad = bits[tape.first_index + nearest] != g.bit;
      ++reads;
      misreads += bad;
      view_misreads += bad;
      if (g.confidence >= options.sure_confidence) ++sure_reads, sure_misreads += bad;
      // By the acceptance rule's class and how the glyph was read.
      const int cls = guidepath::decode::acceptance_class(g, options);
      const int how_read = g.matched ? 3 : g.sampled ? (g.module_px < options.fill_match_below_px ? 2 : 1) : 0;
      ++class_reads[cls][how_read];
      class_misreads[cls][how_read] += bad;
    }
    // Without the camera file the decoder takes the frame's centre for the
    // principal point (SPEC §4); a lens's own principal point is elsewhere.
    const cv::Point2d truth = route.track(with_file ? cam.principal_floor() : floor_seen_at(cam, {(W - 1) / 2.0, (H - 1) / 2.0}));
    const bool should = visible >= std::max(2 * order + 6, 28) && std::abs(truth.y) < 4 * pt;
    enough += should;
    auto b_it = wrong_fix_reads.find(mask);
    if (b_it == wrong_fix_reads.end())
      b_it = wrong_fix_reads.emplace(mask, guidepath::wrong_fix_min_reads(guidepath::MSequence(mask), options.assumed_sure_glyph_error, options.max_wrong_fix)).first;
    const int rule_needed = std::max(b_it->second, guidepath::foreign_min_reads(static_cast<double>(tape.count()), options.max_foreign_match));
    const bool rule_should = visible >= rule_needed && std::abs(truth.y) < 4 * pt;
    rule_enough += rule_should;
    const long index = static_cast<long>(tape.first_index) + static_cast<long>(std::floor((truth.x - tape.offset_mm) / pt + 0.5));
    char what[320];
    std::snprintf(what, sizeof what, "order %d mask 0x%llx %dx%d %s h %.0f pitch %.0f f %.0f module %.2f mm (%.1f px) arc %.0f %s floor %d %s %s%s view %d",
                  order, static_cast<unsigned long long>(mask), W, H, down ? "down" : "oblique", h, pitch_deg, f, module, mpx, route.arc_deg,
                  tape.light_on_dark ? "light-on-dark" : "dark-on-light", how.floor_grey, how.smooth ? "smooth" : "aliased", lens ? "lens " : "",
                  with_file ? "file" : "", view);
    bool camera_off = false;  // the camera block off by more than 5 % of the height or 2 degrees
    if (fix.status == "fix") {
      ++fixes;
      enough_fixed += should;
      rule_enough_fixed += rule_should;
      const double es = fix.s_mm - truth.x, el = fix.lateral_mm - truth.y;
      const bool is_wrong = std::abs(static_cast<long>(fix.index) - index) > 1 || std::abs(es) > pt / 2 || std::abs(el) > pt / 2;
      const bool is_inaccurate = !is_wrong && (std::abs(es) > 0.1 * pt || std::abs(el) > 0.1 * pt);
      wrong += is_wrong;
      inaccurate += is_inaccurate;
      if (!is_wrong) {
        sum_es2 += (es / pt) * (es / pt);
        sum_el2 += (el / pt) * (el / pt);
        ++accurate_n;
        // The track angle: the track frame's s axis at the principal
        // point's floor point as the image shows it (SPEC §4: atan2(-dy, dx)).
        const cv::Point2d seen = with_file ? cam.principal_floor() : floor_seen_at(cam, {(W - 1) / 2.0, (H - 1) / 2.0});
        double hs;
        route.at(truth.x, &hs);
        const cv::Point2d pa = cam.project(seen), pb = cam.project(seen + cv::Point2d(std::cos(hs), std::sin(hs)));
        const double ea = std::abs(std::remainder(fix.track_angle_deg - std::atan2(-(pb.y - pa.y), pb.x - pa.x) * 180 / kPi, 360.0));
        ++angle_n;
        angle2 += ea * ea;
        angle_max = std::max(angle_max, ea);
        angle_off += ea > 1;
        if (fix.camera) {
          // The camera's nadir in track coordinates, its height, and its
          // angles relative to the track frame at the nadir.
          const cv::Point2d nadir = route.track(cv::Point2d(cam.x, cam.y));
          double hn;
          route.at(nadir.x, &hn);
          const double e_nadir = std::hypot(fix.camera->s_mm - nadir.x, fix.camera->lateral_mm - nadir.y) / h;
          const double e_height = std::abs(fix.camera->height_mm - h) / h;
          const double e_yaw = std::abs(std::remainder(fix.camera->yaw_deg - (cam.yaw_deg - hn * 180 / kPi), 360.0));
          const double e_pitch = std::abs(fix.camera->pitch_deg - pitch_deg), e_roll = std::abs(std::remainder(fix.camera->roll_deg - cam.roll_deg, 360.0));
          // The rotation between the camera the angles describe and the
          // true one, which near nadir stays small where yaw and roll trade
          // (the angles' decomposition, not the pose, is ill-conditioned
          // there); within kNadirConeDeg SPEC §4's yaw is the image's up
          // direction and roll the x axis's tilt, which this camera model
          // does not take, so those views are left out of it.
          double e_turn = 0;
          const bool turn_compared = fix.camera->pitch_deg < 90 - guidepath::kNadirConeDeg;
          if (turn_compared) {
            SpecCamera est = cam;
            est.yaw_deg = fix.camera->yaw_deg + hn * 180 / kPi;
            est.pitch_deg = fix.camera->pitch_deg;
            est.roll_deg = fix.camera->roll_deg;
            auto axes = [](const SpecCamera& k) {  // rows: the camera's x, y and z axes, as project() turns them
              const cv::Vec3d z = k.axis(), x0 = k.right(), y0 = z.cross(x0);
              const double cr = std::cos(rad(k.roll_deg)), sr = std::sin(rad(k.roll_deg));
              const cv::Vec3d x = cr * x0 + sr * y0, y = -sr * x0 + cr * y0;
              return cv::Matx33d(x[0], x[1], x[2], y[0], y[1], y[2], z[0], z[1], z[2]);
            };
            const cv::Matx33d D = axes(est) * axes(cam).t();
            e_turn = std::acos(std::clamp((cv::trace(D) - 1) / 2, -1.0, 1.0)) * 180 / kPi;
          }
          CameraErrors& c = cam_err[fix.camera->self_calibrated ? 1 : 0];
          ++c.n;
          c.nadir2 += e_nadir * e_nadir, c.height2 += e_height * e_height, c.yaw2 += e_yaw * e_yaw, c.pitch2 += e_pitch * e_pitch, c.roll2 += e_roll * e_roll;
          c.nadir_max = std::max(c.nadir_max, e_nadir), c.height_max = std::max(c.height_max, e_height), c.yaw_max = std::max(c.yaw_max, e_yaw);
          c.pitch_max = std::max(c.pitch_max, e_pitch), c.roll_max = std::max(c.roll_max, e_roll);
          c.turn2 += e_turn * e_turn, c.turn_max = std::max(c.turn_max, e_turn);  // 0 within kNadirConeDeg (the RMS over all blocks)
          const bool off = e_nadir > 0.05 || e_height > 0.05 || e_yaw > 2 || e_pitch > 2 || e_roll > 2;
          c.off += off;
          camera_off = off;
          if (fix.camera->rotation_sigma_deg >= 0) {
            ++c.with_sigma;
            const double nadir_mm = e_nadir * h;
            // The nadir's sigma is along its least-held floor direction, the
            // rotation's about its least-held axis: bounds of each error's
            // spread in any direction.
            c.beyond_3sigma += e_turn > 3 * fix.camera->rotation_sigma_deg || nadir_mm > 3 * fix.camera->nadir_sigma_mm;
            if (turn_compared) c.turn_ratio.push_back(e_turn / std::max(1e-9, fix.camera->rotation_sigma_deg));
            c.nadir_ratio.push_back(nadir_mm / std::max(1e-9, fix.camera->nadir_sigma_mm));
            c.off_flagged += off && (fix.camera->rotation_sigma_deg > 2.0 / 3 || fix.camera->nadir_sigma_mm > 0.05 * h / 3);
          }
          if (args.list && off)
            std::printf("camera off: rotation %.2f deg (sigma %.2f); nadir %.3f h (sigma %.3f h), height %+.3f h, yaw %+.2f, pitch %+.2f, roll %+.2f deg (%s) | %s\n",
                        e_turn, fix.camera->rotation_sigma_deg, e_nadir, fix.camera->nadir_sigma_mm / h,
                        (fix.camera->height_mm - h) / h, std::remainder(fix.camera->yaw_deg - (cam.yaw_deg - hn * 180 / kPi), 360.0),
                        fix.camera->pitch_deg - pitch_deg, std::remainder(fix.camera->roll_deg - cam.roll_deg, 360.0),
                        fix.camera->self_calibrated ? "self-calibrated" : "camera file", what);
        }
      }
      if (args.list && (is_wrong || is_inaccurate))
        std::printf("%s: index %llu (truth %ld), s %+.2f mm, lateral %+.2f mm | %s\n", is_wrong ? "WRONG" : "inaccurate", static_cast<unsigned long long>(fix.index),
                    index, es, el, what);
    } else if (args.list && rule_should && !should) {
      std::printf("no fix (%d glyphs in view, %d needed): %s | %s\n", visible, rule_needed, fix.reason.substr(0, 120).c_str(), what);
    } else if (args.list && should) {
      std::printf("no fix (%d glyphs in view): %s | %s\n", visible, fix.reason.substr(0, 120).c_str(), what);
    }
    if (args.list && view_misreads) std::printf("misread %d glyphs | %s\n", view_misreads, what);
    const bool listed = view_misreads || camera_off || (fix.status == "fix" ? std::abs(static_cast<long>(fix.index) - index) > 1 || std::abs(fix.s_mm - truth.x) > 0.1 * pt ||
                                                                     std::abs(fix.lateral_mm - truth.y) > 0.1 * pt
                                                                 : should);
    if (args.list && listed && !args.save.empty()) {
      const std::string stem = args.save + "/view_" + std::to_string(view);
      cv::imwrite(stem + ".png", img);
      if (FILE* out = std::fopen((stem + ".json").c_str(), "w")) {
        std::fputs(spec_layout(tape).dump(2).c_str(), out);
        std::fclose(out);
      }
      if (with_file)
        if (FILE* out = std::fopen((stem + ".camera.json").c_str(), "w")) {
          std::fputs(guidepath::camera_to_json(cam.file()).c_str(), out);
          std::fclose(out);
        }
    }
  }
  std::printf("| views | fixes | showing enough glyphs | of them fixed | showing the glyphs the rule needs | of them fixed | wrong | inaccurate (> 0.1 pitch) | RMS s, lateral (pitch) | misread / read | at confidence >= 0.75 |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|\n");
  const double n_acc = static_cast<double>(std::max(1L, accurate_n));
  std::printf("| %d | %ld | %ld | %ld | %ld | %ld | %ld | %ld | %.4f, %.4f | %ld / %ld | %ld / %ld |\n", args.views, fixes, enough, enough_fixed, rule_enough,
              rule_enough_fixed, wrong, inaccurate, std::sqrt(sum_es2 / n_acc), std::sqrt(sum_el2 / n_acc), misreads, reads, sure_misreads, sure_reads);
  // The rest of SPEC §4's fix against the truth.
  std::printf("\nTrack angle of the %ld fixes not wrong: RMS %.3f deg, largest %.3f deg, %ld off by more than 1 deg.\n", angle_n,
              std::sqrt(angle2 / static_cast<double>(std::max(1L, angle_n))), angle_max, angle_off);
  std::printf("\n| camera block | fixes with it | nadir RMS / largest (of the height) | height RMS / largest (of the height) | yaw RMS / largest (deg) | pitch RMS / largest (deg) | roll RMS / largest (deg) | rotation RMS / largest (deg) | off by more than 5 %% or 2 deg |\n|---|---|---|---|---|---|---|---|---|\n");
  for (int k = 0; k < 2; ++k) {
    const CameraErrors& c = cam_err[k];
    const double m = static_cast<double>(std::max(1L, c.n));
    std::printf("| %s | %ld | %.4f / %.4f | %.4f / %.4f | %.3f / %.3f | %.3f / %.3f | %.3f / %.3f | %.3f / %.3f | %ld |\n", k ? "self-calibrated" : "camera file", c.n,
                std::sqrt(c.nadir2 / m), c.nadir_max, std::sqrt(c.height2 / m), c.height_max, std::sqrt(c.yaw2 / m), c.yaw_max, std::sqrt(c.pitch2 / m),
                c.pitch_max, std::sqrt(c.roll2 / m), c.roll_max, std::sqrt(c.turn2 / m), c.turn_max, c.off);
  }
  auto quantile = [](std::vector<double> v, double q) {
    if (v.empty()) return 0.0;
    std::sort(v.begin(), v.end());
    return v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1))];
  };
  for (int k = 0; k < 2; ++k) {
    const CameraErrors& c = cam_err[k];
    if (!c.with_sigma) continue;
    std::printf("\n%s: error over predicted sigma: rotation median %.2f, 90 %% %.2f, 99 %% %.2f; nadir median %.2f, 90 %% %.2f, 99 %% %.2f. "
                "%ld of %ld blocks off by more than 3 of their sigmas (rotation_sigma_deg or nadir_sigma_mm); of the %ld off, %ld had a sigma over a third of the limit they broke.\n",
                k ? "Self-calibrated" : "Camera file", quantile(c.turn_ratio, 0.5), quantile(c.turn_ratio, 0.9), quantile(c.turn_ratio, 0.99),
                quantile(c.nadir_ratio, 0.5), quantile(c.nadir_ratio, 0.9), quantile(c.nadir_ratio, 0.99), c.beyond_3sigma, c.with_sigma, c.off, c.off_flagged);
  }
  if (!args.foreign_layout.empty())
    std::printf("\nForeign layout (%s): %ld views decoded from another tape's layout, %ld fixes (each a wrong one), at max_foreign_match %g.\n",
                args.foreign_layout.c_str(), decoded, fixes, options.max_foreign_match);
  // Each class's misreads against the rate the acceptance rule assumes of
  // it (its wrong-fix bound holds only where they stay under it).
  std::printf("\n| acceptance class (assumed misread rate) | detected | at a cell, by its samples, %g px a module or more | by its samples, under %g px | at a cell, by its pixels | all |\n|---|---|---|---|---|---|\n",
              options.fill_match_below_px, options.fill_match_below_px);
  const char* names[4] = {"ordinary", "sure", "weak", "past a scratch or cut"};
  const double assumed[4] = {options.assumed_glyph_error, options.assumed_sure_glyph_error, options.assumed_weak_glyph_error, options.assumed_masked_glyph_error};
  for (const int c : {1, 0, 2, 3}) {
    std::printf("| %s (%.0e) |", names[c], assumed[c]);
    long all = 0, all_bad = 0;
    for (int h = 0; h < 4; ++h) {
      all += class_reads[c][h];
      all_bad += class_misreads[c][h];
      if (class_reads[c][h] == 0) std::printf(" - |");
      else std::printf(" %ld / %ld (%.1e) |", class_misreads[c][h], class_reads[c][h], static_cast<double>(class_misreads[c][h]) / class_reads[c][h]);
    }
    if (all == 0) std::printf(" - |\n");
    else std::printf(" %ld / %ld (%.1e) |\n", all_bad, all, static_cast<double>(all_bad) / all);
  }
  return wrong > 0 ? 1 : 0;
}
