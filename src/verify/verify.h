#pragma once
// verify (issue 7): a drive along an installed track, frame by frame, and
// what it shows about every glyph cell of the layout: read as the layout
// says, misread, turned, unreadable, or no tape there; and from that the
// defects, each with route, index range, arc-length range, strip and the
// frames that show it. Stretches no frame saw are "not covered", never good.
//
// Per frame (observe_cells.cc): the decoder's fix gives the image -> floor
// homography; it is refitted by RANSAC on the corners of the glyphs that
// sit on their layout cells, so displaced glyphs (a shifted or foreign
// strip) do not bend it; every layout cell then projects into the image and
// is read there (Decoder::read_cell), and each detected glyph's offset along
// the track from its cell is measured. Over the drive (find_defects.cc): the
// majority per cell, then strip by strip: missing, reversed, shifted,
// swapped or foreign, and runs of damaged or unreadable cells.
#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "common/camera.h"
#include "decode/decoder.h"
#include "gen/layout.h"

namespace guidepath::verify {

struct VerifyOptions {
  double shift_tolerance_mm = 2;   // a strip displaced along the track by more than this is `shifted`
  double min_tape_contrast = 15;   // band margin brighter than the floor beside it by this: tape is there
  int min_views = 2;               // a cell is judged a defect only when seen in this many frames
  std::string page;                // strips as cut for this page (default: the layout's)
  int max_frames_listed = 20;      // frames listed per defect
  void check() const;
};

enum class CellCode : std::uint8_t { ok = 0, misread, turned, unreadable, no_tape };
const char* cell_code_name(CellCode c);

struct CellObservation {
  int route = 0;
  std::uint64_t index = 0;
  CellCode code = CellCode::ok;
  int bit = -1;  // the bit read (ok, misread), else -1
};

struct ShiftObservation {
  int route = 0;
  std::uint64_t index = 0;
  double delta_mm = 0;  // glyph centre minus its cell centre, along the track
};

struct FrameResult {
  int frame = 0;
  std::string name;
  bool fix = false;
  std::string reason;  // no_fix reason
  bool from_prior = false;  // placed with the drive's continuity (second pass)
  int route = -1;
  double s_mm = 0;     // the principal point's arc length, when fixed
  std::vector<CellObservation> cells;
  std::vector<ShiftObservation> shifts;
  cv::Matx33d floor_from_image = cv::Matx33d::eye();  // refitted; pixels undistorted when a camera is given
  double decode_ms = 0, observe_ms = 0;  // the decoder's time, and the cell reading after it
  cv::Mat thumbnail;   // kept only when some cell did not read right
  double thumb_scale = 1;
};

struct Defect {
  std::string type;  // damaged | unreadable | reversed | swapped | foreign | missing | shifted
  int route = 0;
  std::uint64_t index_from = 0, index_to = 0;  // inclusive
  double s_from_mm = 0, s_to_mm = 0;
  int strip = 0;
  std::vector<int> frames;  // frame numbers
  double shift_mm = 0;      // shifted
  int other_strip = 0;      // swapped: the other strip; foreign: where its glyphs belong (0: unknown)
  std::string detail;       // one line for people
  int thumbnail_frame = -1;
};

struct RouteCoverage {
  std::string id;
  std::uint64_t glyphs = 0, covered = 0, read_ok = 0;
  std::vector<std::pair<std::uint64_t, std::uint64_t>> not_covered;  // inclusive index ranges
  std::vector<std::uint8_t> state;  // per cell: 0 not covered, 1 good, 2 defect, 3 left out by the layout
};

struct Report {
  int frames = 0, frames_with_fix = 0;
  std::vector<std::string> frame_names;
  std::vector<RouteCoverage> routes;
  std::vector<Defect> defects;
  std::vector<std::string> thumbnails_png;  // per defect (may be empty)
  bool good() const { return defects.empty(); }
};

class Verifier {
 public:
  Verifier(const gen::Layout& layout, std::optional<Camera> camera, VerifyOptions options = {});
  ~Verifier();
  Verifier(const Verifier&) = delete;
  Verifier& operator=(const Verifier&) = delete;
  // One frame; thread-safe. With a prior, the decoder only considers
  // positions near it (decode_near).
  FrameResult observe(int frame, const std::string& name, const cv::Mat& image, const decode::Decoder::Prior* prior = nullptr) const;
  // Second pass: for every frame without a fix, where the drive's fixed
  // frames before and after it (same route) put its principal point.
  std::vector<std::pair<int, decode::Decoder::Prior>> priors(const std::vector<FrameResult>& frames) const;
  // Every frame's results (any order) to the report.
  Report report(std::vector<FrameResult> frames) const;
  const gen::Layout& layout() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

nlohmann::json report_json(const Report& report, const gen::Layout& layout);
// Self-contained HTML: plant map coloured by what was read, the defect
// table with a thumbnail of a frame showing each, the summary figures.
std::string report_html(const Report& report, const gen::Layout& layout);

}  // namespace guidepath::verify
