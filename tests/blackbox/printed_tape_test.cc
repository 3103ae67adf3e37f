// The tape as a user lays it: gen's tape.pdf rasterised by poppler's
// pdftoppm, each strip cut at its paper ends and laid on the floor where
// strips.csv and the installation sheet put it (labels, strip titles,
// arrows and cut marks included, none of which render draws), seen through
// the example cameras and decoded. Nothing of render's glyph drawing is
// used: the pixels are the PDF's. One view set laid exactly, one with every
// strip laid a little off by hand.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <sstream>

#include "common/camera.h"
#include "decode/decoder.h"
#include "gen/gen_outputs.h"
#include "gen/path_file.h"
#include "gen/tape_strips.h"
#include "render/track_pose.h"
#include "render/view_geometry.h"
#include "tests/gen/test_util.h"

namespace guidepath {
namespace {

using gen::testing::scratch;
using gen::testing::source_dir;
constexpr double kPi = 3.14159265358979323846;

// A strip as laid: where its paper is on the floor. A strip laid by hand
// sits off the plan by a small rigid motion (shift along and across its
// chord, a turn about its middle).
struct LaidStrip {
  gen::Strip plan;
  int pdf_page = 0;
  double along_mm = 0, across_mm = 0, turn_rad = 0;
  gen::Pose2 mid;  // the route at the strip's middle, which the hand turns it about
  double cos_chord = 1, sin_chord = 0, cos_turn = 1, sin_turn = 0;
};

class PrintedFloor {
 public:
  // dpi: the rasterisation's; floor_grey: the concrete around the strips.
  PrintedFloor(const gen::Layout& layout, const std::filesystem::path& dir, double dpi) : layout_(layout), dir_(dir), dpi_(dpi) {
    const gen::StripPlan plan = gen::plan_strips(layout, gen::parse_page(layout.page, "layout page"));
    std::ifstream csv(dir / "strips.csv");
    std::string line;
    std::getline(csv, line);
    while (std::getline(csv, line)) {
      std::stringstream ss(line);
      std::string field;
      std::vector<std::string> f;
      while (std::getline(ss, field, ',')) f.push_back(field);
      const int number = std::stoi(f.at(0));
      const gen::Strip& st = plan.strips.at(static_cast<std::size_t>(number - 1));
      EXPECT_EQ(st.number, number);
      EXPECT_EQ(st.route, 0) << "one route";
      strips_.push_back({st, std::stoi(f.back())});
    }
    std::sort(strips_.begin(), strips_.end(), [](const LaidStrip& a, const LaidStrip& b) { return a.plan.s_from_mm < b.plan.s_from_mm; });
    below_ = layout.tape.band_mm() / 2 + plan.margins.label_mm;
    above_ = layout.tape.band_mm() / 2 + plan.margins.title_mm;
    paper_half_width_ = std::max(below_, above_);
  }

  // Every strip laid off its planned place by up to these amounts, at random.
  void lay_by_hand(double shift_mm, double turn_deg, unsigned seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(-1, 1);
    hand_shift_ = 2 * shift_mm + half_strip_mm() * turn_deg * kPi / 180;
    for (LaidStrip& s : strips_) {
      s.along_mm = shift_mm * u(rng);
      s.across_mm = shift_mm * u(rng);
      s.turn_rad = turn_deg * kPi / 180 * u(rng);
      s.mid = route().pose_at(0.5 * (s.plan.s_from_mm + s.plan.s_to_mm));
      s.cos_chord = std::cos(s.plan.theta_rad), s.sin_chord = std::sin(s.plan.theta_rad);
      s.cos_turn = std::cos(-s.turn_rad), s.sin_turn = std::sin(-s.turn_rad);
    }
    by_hand_ = true;
  }

  // Half the longest strip's length along the route.
  double half_strip_mm() const {
    double h = 0;
    for (const LaidStrip& s : strips_) h = std::max(h, 0.5 * (s.plan.s_to_mm - s.plan.s_from_mm));
    return h;
  }

  // The camera's view: each pixel the mean of ss x ss samples of the laid
  // paper (or the floor's grey), the floor point of each sample from the
  // pixel grid's corners, interpolated (the camera's mapping is smooth).
  // Pixels whose corners all lie well off the paper are the floor's grey.
  cv::Mat view(const render::ViewGeometry& geo, int ss, double floor_grey) {
    const int W = geo.camera().width, H = geo.camera().height;
    cv::Mat fx(H + 1, W + 1, CV_64F), fy(H + 1, W + 1, CV_64F);
    for (int v = 0; v <= H; ++v)
      for (int u = 0; u <= W; ++u) {
        double hit[3] = {kOff, kOff, 0};
        if (!geo.floor_at_pixel(u - 0.5, v - 0.5, hit)) hit[0] = hit[1] = kOff;
        fx.at<double>(v, u) = hit[0];
        fy.at<double>(v, u) = hit[1];
      }
    cv::Mat out(H, W, CV_8U);
    for (int v = 0; v < H; ++v)
      for (int u = 0; u < W; ++u) {
        const double x0 = fx.at<double>(v, u), y0 = fy.at<double>(v, u), x1 = fx.at<double>(v + 1, u + 1), y1 = fy.at<double>(v + 1, u + 1);
        if (std::abs(x0) >= kOff || std::abs(x1) >= kOff) {
          out.at<unsigned char>(v, u) = cv::saturate_cast<unsigned char>(floor_grey);
          continue;
        }
        const double reach = std::hypot(x1 - x0, y1 - y0) + std::hypot(fx.at<double>(v, u + 1) - fx.at<double>(v + 1, u), fy.at<double>(v, u + 1) - fy.at<double>(v + 1, u));
        const gen::TrackPoint tp = route().project(0.5 * (x0 + x1), 0.5 * (y0 + y1));
        if (tp.distance_mm > paper_half_width_ + hand_shift_ + reach) {
          out.at<unsigned char>(v, u) = cv::saturate_cast<unsigned char>(floor_grey);
          continue;
        }
        double sum = 0;
        for (int j = 0; j < ss; ++j)
          for (int i = 0; i < ss; ++i) {
            const double a = (i + 0.5) / ss, b = (j + 0.5) / ss;
            auto lerp = [&](const cv::Mat& m) {
              return (1 - a) * (1 - b) * m.at<double>(v, u) + a * (1 - b) * m.at<double>(v, u + 1) + (1 - a) * b * m.at<double>(v + 1, u) +
                     a * b * m.at<double>(v + 1, u + 1);
            };
            sum += paper_at(lerp(fx), lerp(fy), floor_grey);
          }
        out.at<unsigned char>(v, u) = cv::saturate_cast<unsigned char>(sum / (ss * ss));
      }
    return out;
  }

 private:
  static constexpr double kOff = 1e12;

  const gen::RouteGeometry& route() const { return layout_.routes[0].geometry; }

  // The grey of the laid paper at a floor point, or floor_grey off it: the
  // strip planned where the point's projection on the route lies, moved as
  // it was laid.
  double paper_at(double x, double y, double floor_grey) {
    gen::TrackPoint tp = route().project(x, y);
    auto it = std::upper_bound(strips_.begin(), strips_.end(), tp.s_mm, [](double s, const LaidStrip& l) { return s < l.plan.s_to_mm; });
    if (it == strips_.end()) return floor_grey;
    const LaidStrip& s = *it;
    // Undo the hand's motion: about the strip's middle, in its chord frame.
    double px_mm = x, py_mm = y;
    if (by_hand_) {
      const gen::Pose2& mid = s.mid;
      const double c = s.cos_chord, sn = s.sin_chord;
      const double dx = x - mid.x_mm - (c * s.along_mm - sn * s.across_mm), dy = y - mid.y_mm - (sn * s.along_mm + c * s.across_mm);
      const double ct = s.cos_turn, st = s.sin_turn;
      px_mm = mid.x_mm + ct * dx - st * dy;
      py_mm = mid.y_mm + st * dx + ct * dy;
      tp = route().project(px_mm, py_mm);
    }
    // On this strip's paper: its stretch of the route, the band and the
    // margins for labels (right of travel) and title (left).
    if (tp.s_mm < s.plan.s_from_mm || tp.s_mm >= s.plan.s_to_mm || tp.lateral_mm < -below_ || tp.lateral_mm > above_) return floor_grey;
    double page_x, page_y;
    s.plan.to_page(px_mm, py_mm, page_x, page_y);
    const cv::Mat& page = page_image(s.pdf_page);
    const double k = dpi_ / 25.4;
    const double gx = page_x * k - 0.5, gy = page_y * k - 0.5;
    const int ix = static_cast<int>(std::floor(gx)), iy = static_cast<int>(std::floor(gy));
    if (ix < 0 || iy < 0 || ix + 1 >= page.cols || iy + 1 >= page.rows) return floor_grey;
    const double a = gx - ix, b = gy - iy;
    auto p = [&](int xx, int yy) { return static_cast<double>(page.at<unsigned char>(yy, xx)); };
    return (1 - a) * (1 - b) * p(ix, iy) + a * (1 - b) * p(ix + 1, iy) + (1 - a) * b * p(ix, iy + 1) + a * b * p(ix + 1, iy + 1);
  }

  const cv::Mat& page_image(int pdf_page) {
    auto it = pages_.find(pdf_page);
    if (it != pages_.end()) return it->second;
    const auto stem = dir_ / ("page" + std::to_string(pdf_page));
    const std::string cmd = "pdftoppm -r " + std::to_string(static_cast<int>(dpi_)) + " -gray -f " + std::to_string(pdf_page) + " -l " +
                            std::to_string(pdf_page) + " -singlefile " + (dir_ / "tape.pdf").string() + " " + stem.string();
    EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
    cv::Mat img = cv::imread(stem.string() + ".pgm", cv::IMREAD_GRAYSCALE);
    EXPECT_FALSE(img.empty()) << stem;
    return pages_.emplace(pdf_page, img).first->second;
  }

  const gen::Layout& layout_;
  std::filesystem::path dir_;
  double dpi_;
  std::vector<LaidStrip> strips_;
  std::map<int, cv::Mat> pages_;
  double below_ = 0, above_ = 0, paper_half_width_ = 0, hand_shift_ = 0;
  bool by_hand_ = false;
};

struct PrintedCase {
  const char* camera;   // examples/cameras/<camera>.json
  double module_mm;     // the tape gen prints
  double dpi;           // its rasterisation
  bool calibrated;      // the camera file given to the decoder
  double max_error_mm;  // s and lateral, laid exactly (the head's lens, k1 = -0.12,
                        // is fitted from the tape without its camera file:
                        // 0.039 mm at most, 0.27 mm with --no-lens-estimate)
  double yaw_deg;       // added to each pose's: the long image side along the tape
  int samples;          // per pixel and side
};

class PrintedTape : public ::testing::TestWithParam<PrintedCase> {};

// Poses on the loop's first straight (3 m), beside and across the tape and
// a little turned; the downward cameras also on and into the first bend
// (the forward camera looks 477 mm ahead, so it stays where the point it
// looks at is on the straight).
std::vector<render::TrackPose> poses(bool downward) {
  std::vector<render::TrackPose> p = {{"loop", 700, 0, 0, 0, 90, 0}, {"loop", 1500, 6, 0, 4, 90, 0}, {"loop", 2300, -5, 0, -3, 90, 0}};
  if (downward) p.insert(p.end(), {{"loop", 2990, 3, 0, 30, 90, 0}, {"loop", 3400, -4, 0, -20, 90, 0}});
  else p.push_back({"loop", 2450, 3, 0, 2, 90, 0});
  return p;
}

TEST_P(PrintedTape, ReadsWhereItIsLaid) {
  if (std::system("command -v pdftoppm > /dev/null") != 0) GTEST_SKIP() << "pdftoppm (poppler-utils) missing; scripts/setup.sh installs it";
  const PrintedCase& pc = GetParam();
  gen::GenOptions go;
  go.module_mm = pc.module_mm;
  const gen::Layout layout = gen::build_layout(gen::read_path_file(source_dir() + "/examples/loop.json"), go);
  const auto dir = scratch(std::string("printed_") + pc.camera);
  gen::GenOutputOptions oo;
  oo.svg = false;
  gen::write_gen_outputs(layout, oo, dir);
  const Camera cam = read_camera(source_dir() + "/examples/cameras/" + pc.camera + ".json");
  const decode::Decoder decoder(layout, pc.calibrated ? std::optional<Camera>(cam) : std::nullopt);
  for (const bool by_hand : {false, true}) {
    PrintedFloor floor(layout, dir, pc.dpi);
    // By hand: each strip up to 0.3 module off its place along and across
    // and turned up to 0.2 degree for 3 mm modules (less for smaller ones);
    // the fix follows the strips, the truth is the plan's.
    const double shift_mm = 0.3 * pc.module_mm, turn_deg = 0.2 * pc.module_mm / 3;
    if (by_hand) floor.lay_by_hand(shift_mm, turn_deg, 7);
    double max_s = 0, max_l = 0;
    const double limit = pc.max_error_mm + (by_hand ? std::sqrt(2.0) * shift_mm + floor.half_strip_mm() * turn_deg * kPi / 180 : 0);
    for (render::TrackPose pose : poses(cam.mount->pitch_deg > 80)) {
      pose.height_mm = cam.mount->height_mm;
      pose.pitch_deg = cam.mount->pitch_deg;
      pose.yaw_deg += pc.yaw_deg;
      const render::FloorShape flat;
      const render::ViewGeometry geo(cam, render::camera_pose_from_track(layout, flat, pose, "test"), flat);
      const cv::Mat img = floor.view(geo, pc.samples, 95);
      const decode::Fix fix = decoder.decode(img);
      const std::string what = std::string(pc.camera) + (by_hand ? " laid by hand" : " laid exactly") + " at s " + std::to_string(pose.s_mm) +
                               " lateral " + std::to_string(pose.lateral_mm);
      if (std::getenv("GUIDEPATH_PRINTED_VIEWS"))
        cv::imwrite(std::string(std::getenv("GUIDEPATH_PRINTED_VIEWS")) + "/" + pc.camera + (by_hand ? "_by_hand_" : "_") +
                        std::to_string(static_cast<int>(pose.s_mm)) + ".png",
                    img);
      ASSERT_EQ(fix.status, "fix") << what << ": " << fix.reason;
      double hit[3];
      ASSERT_TRUE(geo.floor_at_pixel(cam.cx, cam.cy, hit));
      const gen::TrackPoint truth = layout.routes[0].geometry.project(hit[0], hit[1]);
      EXPECT_EQ(fix.route, "loop") << what;
      max_s = std::max(max_s, std::abs(fix.s_mm - truth.s_mm));
      max_l = std::max(max_l, std::abs(fix.lateral_mm - truth.lateral_mm));
      EXPECT_NEAR(fix.s_mm, truth.s_mm, limit) << what;
      EXPECT_NEAR(fix.lateral_mm, truth.lateral_mm, limit) << what;
      EXPECT_NEAR(static_cast<double>(fix.index), std::floor((truth.s_mm - layout.routes[0].offset_mm) / layout.tape.pitch_mm() + 0.5), 1) << what;
    }
    std::printf("%s%s, %s: largest error s %.3f mm, lateral %.3f mm (limit %.3f)\n", pc.camera, pc.calibrated ? " with its camera file" : "",
                by_hand ? "laid by hand" : "laid exactly", max_s, max_l, limit);
  }
  std::filesystem::remove_all(dir);
}

INSTANTIATE_TEST_SUITE_P(ExampleCameras, PrintedTape,
                         ::testing::Values(PrintedCase{"forward", 3.0, 100, false, 0.4, 0, 3}, PrintedCase{"forward", 3.0, 100, true, 0.4, 0, 3},
                                           PrintedCase{"head", 0.5, 600, true, 0.05, 90, 2}, PrintedCase{"head", 0.5, 600, false, 0.06, 90, 2},
                                           PrintedCase{"cart", 3.0, 100, false, 0.15, 0, 2}),
                         [](const ::testing::TestParamInfo<PrintedCase>& p) { return std::string(p.param.camera) + (p.param.calibrated ? "_calibrated" : ""); });

}  // namespace
}  // namespace guidepath
