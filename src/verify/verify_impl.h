#pragma once
// Shared state of a Verifier (observe_cells.cc, find_defects.cc).
#include <unordered_map>

#include "gen/tape_strips.h"
#include "verify/verify.h"

namespace guidepath::verify {

struct Cell {
  int route = 0;
  std::uint64_t index = 0;
  int bit = 0;
  bool printed = true;
  gen::Pose2 pose;
  double s_mm = 0;
};

struct Verifier::Impl {
  gen::Layout layout;
  std::optional<Camera> camera;
  VerifyOptions options;
  std::unique_ptr<decode::Decoder> decoder;
  std::vector<Cell> cells;                      // every cell of every route
  std::vector<std::size_t> route_first;         // cells[route_first[r] + (index - first_index)]
  double grid_mm = 100;
  std::unordered_map<std::int64_t, std::vector<std::size_t>> grid;  // cell centres by floor square
  gen::StripPlan strips;
  const Cell& cell(int route, std::uint64_t index) const {
    return cells[route_first[static_cast<std::size_t>(route)] + (index - layout.routes[static_cast<std::size_t>(route)].first_index)];
  }
  // Floor corners of a cell, ordered as the decoder's glyph corners.
  std::array<cv::Point2d, 4> floor_corners(const Cell& c, double inflate_modules = 0) const;
  // Floor point -> raw image pixel through a frame's homography.
  bool pixel_of(const cv::Matx33d& image_from_floor, const cv::Point2d& floor, cv::Point2d& px) const;
};

}  // namespace guidepath::verify
