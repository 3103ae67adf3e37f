// Side by side (issue 5): our tape and decoder against tapes of fiducial
// markers read by AprilTag 3 (tag36h11, decimate 2 and 1, one thread) and
// OpenCV's ArUco (DICT_4X4_1000), on the same camera poses and conditions:
// one marker per glyph cell (tag id = glyph index modulo the family size),
// 80 % of the pitch wide with a white gap, on the same code band. Frames
// read: ours, a correct fix; markers, at least one marker decoded at its
// true place and none elsewhere. Time: detection on the grey frame, one thread;
// each suite's frames are rendered first, then each reader runs over them all.
// Usage: tag_compare [frames=100] [filter]   (TAG_COMPARE_VIEWS=DIR saves each suite's first view of the three tapes)
#include <algorithm>
#include <apriltag/apriltag.h>
#include <apriltag/tag36h11.h>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <opencv2/aruco.hpp>
#include <opencv2/imgcodecs.hpp>
#include <random>
#include <string>
#include <vector>

#include "common/json_file.h"
#include "decode/decoder.h"
#include "gen/path_file.h"
#include "render/render_view.h"
#include "render/track_pose.h"
#include "render/truth.h"
#include "tests/blackbox/suite.h"

using namespace guidepath;
using clk = std::chrono::steady_clock;

namespace {

double ms_since(clk::time_point t) { return std::chrono::duration<double, std::milli>(clk::now() - t).count(); }

struct Reader {
  std::string name;
  int frames = 0, read = 0, wrong = 0;
  std::vector<double> ms;
};

// Marker detections (id, image centre) against the truth: correct where a
// glyph cell with that id projects within half a marker of the centre.
struct Detection {
  int id;
  cv::Point2d centre;
};
void score(const std::vector<Detection>& dets, int family, const render::Scene& scene, const render::ViewGeometry& view, double marker_mm, Reader& r) {
  int good = 0, bad = 0;
  for (const Detection& d : dets) {
    bool ok = false;
    for (const gen::Glyph& g : scene.glyphs()) {
      if (static_cast<int>(g.index % static_cast<std::uint64_t>(family)) != d.id) continue;
      double u, v, u2, v2;
      if (!view.pixel_of_floor(g.pose.x_mm, g.pose.y_mm, u, v)) continue;
      if (!view.pixel_of_floor(g.pose.x_mm + marker_mm / 2, g.pose.y_mm, u2, v2)) continue;
      const double half_px = std::max(3.0, std::hypot(u2 - u, v2 - v));
      if (std::hypot(u - d.centre.x, v - d.centre.y) < half_px) ok = true;
    }
    (ok ? good : bad)++;
  }
  ++r.frames;
  if (good > 0 && bad == 0) ++r.read;
  if (bad > 0) ++r.wrong;
}

render::GlyphArt apriltag_art(apriltag_family_t* fam, double pitch_mm) {
  render::GlyphArt a;
  a.cells = fam->width_at_border;
  a.cell_mm = 0.8 * pitch_mm / a.cells;
  const int off = (static_cast<int>(fam->total_width) - a.cells) / 2;
  std::map<int, std::vector<std::vector<bool>>> cache;
  a.ink = [fam, off, cells = a.cells](const gen::Glyph& g) {
    const int id = static_cast<int>(g.index % fam->ncodes);
    image_u8_t* im = apriltag_to_image(fam, id);
    std::vector<std::vector<bool>> ink(static_cast<std::size_t>(cells), std::vector<bool>(static_cast<std::size_t>(cells)));
    for (int y = 0; y < cells; ++y)
      for (int x = 0; x < cells; ++x) ink[static_cast<std::size_t>(y)][static_cast<std::size_t>(x)] = im->buf[(y + off) * im->stride + x + off] < 128;
    image_u8_destroy(im);
    return ink;
  };
  return a;
}

render::GlyphArt aruco_art(const cv::Ptr<cv::aruco::Dictionary>& dict, double pitch_mm) {
  render::GlyphArt a;
  a.cells = dict->markerSize + 2;
  a.cell_mm = 0.8 * pitch_mm / a.cells;
  a.ink = [dict, cells = a.cells](const gen::Glyph& g) {
    cv::Mat m;
    cv::aruco::drawMarker(dict, static_cast<int>(g.index % static_cast<std::uint64_t>(dict->bytesList.rows)), cells, m, 1);
    std::vector<std::vector<bool>> ink(static_cast<std::size_t>(cells), std::vector<bool>(static_cast<std::size_t>(cells)));
    for (int y = 0; y < cells; ++y)
      for (int x = 0; x < cells; ++x) ink[static_cast<std::size_t>(y)][static_cast<std::size_t>(x)] = m.at<unsigned char>(y, x) < 128;
    return ink;
  };
  return a;
}

}  // namespace

int main(int argc, char** argv) {
  cv::setNumThreads(1);  // one thread for every reader: ours, ArUco's (OpenCV's pool) and AprilTag's (nthreads below)
  const int frames = argc > 1 ? std::atoi(argv[1]) : 100;
  const std::string filter = argc > 2 ? argv[2] : "";
  const std::string root = GUIDEPATH_SOURCE_DIR;
  const nlohmann::json j = read_json_file(root + "/tests/blackbox/conditions.json");
  apriltag_family_t* fam = tag36h11_create();
  const cv::Ptr<cv::aruco::Dictionary> dict = cv::aruco::getPredefinedDictionary(cv::aruco::DICT_4X4_1000);
  const cv::Ptr<cv::aruco::DetectorParameters> aruco_params = cv::aruco::DetectorParameters::create();
  std::printf("| suite | reader | frames | read | wrong | median ms | mean ms |\n|---|---|---|---|---|---|---|\n");
  for (const auto& s : j["suites"]) {
    const std::string name = s["name"];
    if (name.rfind("down400", 0) == 0) continue;  // the two example cameras
    if (!filter.empty() && name.find(filter) == std::string::npos) continue;
    const std::string cam_key = s["camera"];
    const Camera cam = read_camera(root + "/" + j["cameras"][cam_key].get<std::string>());
    gen::GenOptions go;
    go.module_mm = j["layouts"][s["layout"].get<std::string>()].value("module_mm", 3.0);
    const gen::Layout layout = gen::build_layout(gen::read_path_file(root + "/" + j["layouts"][s["layout"].get<std::string>()]["paths"].get<std::string>()), go);
    const render::Scene ours(layout);
    render::Scene tags(layout), arucos(layout);
    const double pitch = layout.tape.pitch_mm();
    tags.set_glyph_art(apriltag_art(fam, pitch));
    arucos.set_glyph_art(aruco_art(dict, pitch));
    const render::RenderOptions ro = blackbox::condition(j["conditions"].at(s["condition"].get<std::string>()));
    const decode::Decoder decoder(layout, std::nullopt);
    apriltag_detector_t* td2 = apriltag_detector_create();
    apriltag_detector_add_family(td2, fam);
    td2->quad_decimate = 2;
    td2->nthreads = 1;
    apriltag_detector_t* td1 = apriltag_detector_create();
    apriltag_detector_add_family(td1, fam);
    td1->quad_decimate = 1;
    td1->nthreads = 1;
    Reader r_ours, r_at2, r_at1, r_aruco;
    r_ours.name = "guidepath (E/H tape)";
    r_at2.name = "AprilTag 3 tag36h11, decimate 2";
    r_at1.name = "AprilTag 3 tag36h11, decimate 1";
    r_aruco.name = "OpenCV ArUco 4x4_1000";
    std::mt19937 rng(2026u ^ static_cast<unsigned>(std::hash<std::string>{}(name)));
    const auto& route = layout.routes.front();
    const double L = route.geometry.length_mm();
    std::uniform_real_distribution<double> us(0.05 * L, 0.95 * L), uy(s["yaw"][0].get<double>(), s["yaw"][1].get<double>()),
        ul(s["lateral"][0].get<double>(), s["lateral"][1].get<double>());
    // Every frame of the suite is rendered first, the three tapes' views of
    // each pose; then each reader runs over all of them in turn, as on a
    // vehicle: its code and tables warm from the frame before, each frame
    // new in memory. (Rendering between the readers' calls left each of
    // them cold: our head clean median 0.81 ms that way, 0.56 ms run twice
    // on the same frame; AprilTag's 2.20 and 2.02 ms; docs/DECISIONS.md.)
    struct Frame {
      render::ViewGeometry view;
      cv::Mat eh, tag, aruco;
      nlohmann::json truth;
    };
    std::vector<Frame> suite_frames;
    suite_frames.reserve(static_cast<std::size_t>(frames));
    const char* save = std::getenv("TAG_COMPARE_VIEWS");  // a folder for the first view of each suite
    std::string stem = name;
    std::replace(stem.begin(), stem.end(), '/', '_');
    for (int k = 0; k < frames; ++k) {
      const render::TrackPose t{route.id, us(rng), ul(rng), cam.mount->height_mm, uy(rng), cam.mount->pitch_deg, 0};
      const render::ViewGeometry view(cam, render::camera_pose_from_track(layout, ro.floor, t, name), ro.floor);
      render::RenderOptions o = ro;
      o.degrade.seed = rng();
      Frame f{view, render::render_view(ours, view, o), render::render_view(tags, view, o), render::render_view(arucos, view, o), render::view_truth(ours, view, "v")};
      if (save && k == 0) {
        cv::imwrite(std::string(save) + "/" + stem + "_eh.png", f.eh);
        cv::imwrite(std::string(save) + "/" + stem + "_apriltag.png", f.tag);
        cv::imwrite(std::string(save) + "/" + stem + "_aruco.png", f.aruco);
      }
      suite_frames.push_back(std::move(f));
    }
    // Ours.
    for (const Frame& fr : suite_frames) {
      const auto t0 = clk::now();
      const decode::Fix f = decoder.decode(fr.eh);
      r_ours.ms.push_back(ms_since(t0));
      ++r_ours.frames;
      if (f.status == "fix") {
        const double dxy = std::hypot(f.x_mm - fr.truth.value("x_mm", 1e9), f.y_mm - fr.truth.value("y_mm", 1e9));
        if (dxy <= pitch / 2) ++r_ours.read;
        else ++r_ours.wrong;
      }
    }
    // AprilTag, each decimation over all frames of the tag tape.
    for (auto [td, r] : {std::pair{td2, &r_at2}, std::pair{td1, &r_at1}})
      for (const Frame& fr : suite_frames) {
        image_u8_t im{fr.tag.cols, fr.tag.rows, static_cast<int32_t>(fr.tag.step), fr.tag.data};
        const auto t0 = clk::now();
        zarray_t* dets = apriltag_detector_detect(td, &im);
        r->ms.push_back(ms_since(t0));
        std::vector<Detection> ds;
        for (int i = 0; i < zarray_size(dets); ++i) {
          apriltag_detection_t* d;
          zarray_get(dets, i, &d);
          ds.push_back({d->id, cv::Point2d(d->c[0], d->c[1])});
        }
        apriltag_detections_destroy(dets);
        score(ds, static_cast<int>(fam->ncodes), tags, fr.view, 0.8 * pitch, *r);
      }
    // ArUco.
    for (const Frame& fr : suite_frames) {
      std::vector<std::vector<cv::Point2f>> corners;
      std::vector<int> ids;
      const auto t0 = clk::now();
      cv::aruco::detectMarkers(fr.aruco, dict, corners, ids, aruco_params);
      r_aruco.ms.push_back(ms_since(t0));
      std::vector<Detection> ds;
      for (std::size_t i = 0; i < ids.size(); ++i) {
        cv::Point2d c(0, 0);
        for (const auto& p : corners[i]) c += cv::Point2d(p) * 0.25;
        ds.push_back({ids[i], c});
      }
      score(ds, dict->bytesList.rows, arucos, fr.view, 0.8 * pitch, r_aruco);
    }
    for (Reader* r : {&r_ours, &r_at2, &r_at1, &r_aruco}) {
      std::vector<double> v = r->ms;
      std::sort(v.begin(), v.end());
      double mean = 0;
      for (double x : v) mean += x / static_cast<double>(v.size());
      std::printf("| %s | %s | %d | %.1f %% | %d | %.2f | %.2f |\n", name.c_str(), r->name.c_str(), r->frames, 100.0 * r->read / std::max(1, r->frames), r->wrong,
                  v.empty() ? 0.0 : v[v.size() / 2], mean);
    }
    std::fflush(stdout);
    apriltag_detector_destroy(td1);
    apriltag_detector_destroy(td2);
  }
  tag36h11_destroy(fam);
  return 0;
}
