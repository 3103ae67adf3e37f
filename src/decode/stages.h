#pragma once
// The default pipeline's stages, one per file:
//   glyph_detect.cc  adaptive threshold, components, glyph quads, 5x5 module
//                    sampling through each glyph's homography
//   tape_chain.cc    ordering glyphs along the tape (gaps allowed)
//   chain_fill.cc    reading missed glyphs where the chain predicts them
//   window_match.cc  all-k window decoding with erasures and the acceptance rule
//   chain_join.cc    pieces of one tape joined across gaps, one budget per frame
//   corner_refine.cc the fix's glyph corners to sub-pixel edges (for the pose)
//   pose_refine.cc   the calibrated camera's pose, weighted
//   lens_estimate.cc without a camera file, the lens's radial distortion from the tape
//   decoder.cc       the entry point and the position from all glyph corners
#include <array>
#include <cmath>
#include <cstdint>
#include <map>
#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <vector>

#include "common/msequence.h"
#include "common/templates.h"
#include "common/window_index.h"
#include "common/window_profile.h"
#include "decode/decoder.h"

namespace guidepath::decode {

// cv::adaptiveThreshold(src, bin, 255, ADAPTIVE_THRESH_MEAN_C,
// THRESH_BINARY_INV, win, offset), pixel for pixel, at a third of its cost
// (glyph_detect.cc); win odd. With `active` (contrast_blocks' grid of
// block x block pixel blocks), each block row is thresholded from its
// first active block to its last only, the rest of it is 0.
void mean_threshold_inv(const cv::Mat& src, cv::Mat& bin, int win, double offset, const cv::Mat* active = nullptr, int block = 0);
// The same from src already padded by win / 2 (BORDER_REPLICATE): padded
// is (rows + win - 1) x (cols + win - 1), src the view of its middle.
void mean_threshold_inv_padded(const cv::Mat& padded, const cv::Mat& src, cv::Mat& bin, int win, double offset, const cv::Mat* active = nullptr,
                               int block = 0);
// The blocks of block x block pixels of `img` (CV_8UC1; the last row and
// column of blocks cut by its edge) whose grey levels span min_contrast or
// more, and their eight neighbours: 255 in `active` (a byte a block),
// else 0 (glyph_detect.cc).
void contrast_blocks(const cv::Mat& img, int block, int min_contrast, cv::Mat& active);
// Each block row's span of an image `width` pixels wide that the masked
// threshold reads: [x0[b], x1[b]), from the row's first active block to
// its last (x0 >= x1: none).
void block_row_spans(const cv::Mat& active, int block, int width, std::vector<int>& x0, std::vector<int>& x1);

// cv::resize(src, dst, Size(W / 2, H / 2), 0, 0, INTER_AREA) for even W
// and H, pixel for pixel, at a quarter of its cost on a frame new in memory
// (glyph_detect.cc).
void half_by_area(const cv::Mat& src, cv::Mat& dst);
// The same written into the middle of `padded`, replicate-padded by `pad`
// all round (what the threshold's window reads past the frame's edge, so
// the threshold need not copy it again); dst is the view of the middle.
void half_by_area_padded(const cv::Mat& src, cv::Mat& padded, int pad, cv::Mat& dst);

// The convex hull of a contour's pixels as cv::convexHull gives it (the
// same vertices in the same order) wherever the contour passes no pixel
// twice, from each row's extremes (glyph_detect.cc).
void hull_of(const std::vector<cv::Point>& contour, std::vector<cv::Point>& hull);

// The outer border of the 8-connected blob of `mask`'s set pixels whose
// first pixel in raster order is p0, as cv::findContours (RETR_EXTERNAL,
// CHAIN_APPROX_NONE) gives it: the same pixels in the same order, each
// offset by `at` (glyph_detect.cc). Fastest on a view into a matrix with a
// clear one-pixel frame around it; any other mask is copied into one.
void outer_border(const cv::Mat& mask, cv::Point p0, cv::Point at, std::vector<cv::Point>& out);

// A component's box (inclusive), pixel count, the column of its first
// pixel in raster order (in row `top`), and its holes (the 4-connected
// background regions it encloses).
struct ComponentBox {
  int left, top, right, bottom, area;
  int first_x;
  int holes;
};

// 8-connected components of a binary CV_8UC1 image: the count with the
// background (label 0), boxes[label]; `labels` (CV_32S) numbered as
// cv::connectedComponents(bin, labels, 8) numbers them, but written only
// where bin is set (glyph_detect.cc).
int label_components(const cv::Mat& bin, cv::Mat& labels, std::vector<ComponentBox>& boxes);

// Grey level at (x, y) by bilinear interpolation; -1 outside the image.
// Inline: the fill and the corner refinement call it for every sample
// (hundreds per glyph), from other files.
inline double sample_bilinear(const cv::Mat& g, double x, double y) {
  // floor by truncation (baseline x86-64 has no rounding instruction: std::floor is a call)
  int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
  x0 -= x0 > x;
  y0 -= y0 > y;
  if (x0 < 0 || y0 < 0 || x0 + 1 >= g.cols || y0 + 1 >= g.rows) return -1;
  const double fx = x - x0, fy = y - y0;
  const auto* r0 = g.ptr<unsigned char>(y0);
  const auto* r1 = g.ptr<unsigned char>(y0 + 1);
  return (1 - fy) * ((1 - fx) * r0[x0] + fx * r0[x0 + 1]) + fy * ((1 - fx) * r1[x0] + fx * r1[x0 + 1]);
}

// H (x, y, 1), dehomogenised.
inline cv::Point2d apply_homography(const cv::Matx33d& H, double x, double y) {
  const cv::Vec3d v = H * cv::Vec3d(x, y, 1);
  return {v[0] / v[2], v[1] / v[2]};
}

// A glyph cell's corners in module-square order, in units of its side: the
// order of GlyphRead::corners.
inline constexpr double kUnitSquare[4][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};

// A cell's mean side over its modules, in px a module, from its four corners.
inline double quad_module_px(const std::array<cv::Point2d, 4>& q, int modules) {
  return 0.25 * (cv::norm(q[1] - q[0]) + cv::norm(q[2] - q[1]) + cv::norm(q[3] - q[2]) + cv::norm(q[0] - q[3])) / modules;
}

// The homography taking the square (0,0), (side,0), (side,side), (0,side) to
// the quad q, in closed form (Heckbert's square-to-quad): no linear solve,
// which made up a tenth of a frame's time through getPerspectiveTransform.
cv::Matx33d square_to_quad(const std::array<cv::Point2d, 4>& q, double side);

// Stage 1's cheap test of a component: the best template mismatch, as a
// fraction of the modules, of component `label` (its box `box`) of the
// binary image `bin` and its labels (label_components, at 1/S of grey's
// resolution) read as a glyph from its outline at that resolution: the quad
// of its hull, taken to full resolution and pushed out half a pixel, its
// module centres sampled in `grey` and scored against both templates in all
// four rotations. 1 where the outline is no quad, the grid leaves the image
// or the samples show no contrast (0 for templates beyond 8 x 8 modules:
// no test). Most of the clutter a forward moderate view thresholds into
// components passes the box tests and was two thirds of the pixels the
// full-resolution steps went through before the template refused it;
// DecodeOptions::coarse_reject refuses most of it from 25 samples.
// Both templates in the four quarter turns of the module grid, row by row:
// cells[bit * 4 + turns][row * modules + column], 1 where inked (built once
// a frame; none for templates beyond 8 x 8 modules).
struct RotatedTemplates {
  int modules = 0;
  std::array<std::array<double, 64>, 8> cells{};
  explicit RotatedTemplates(const GlyphTemplate& tmpl);
};
double coarse_mismatch(const cv::Mat& bin, const cv::Mat& labels, int label, const ComponentBox& box, int S, const cv::Mat& grey,
                       const RotatedTemplates& rotated);

// Stage 1: glyphs in a grey image (dark ink). `invert` reads light-on-dark.
// Where fewer than min_glyphs glyphs are found, regions that are no glyph
// are split at their own grey level and read again (split_region), and if
// still fewer, the threshold is tried again with a smaller window
// (DecodeOptions::retry_window_scale), and a frame searched at half
// resolution that still has fewer but shows as many blobs of a small
// glyph's size is searched again at full resolution
// (DecodeOptions::full_resolution_retry); the decoder passes the layout's
// order: fewer glyphs cannot make a window.
// With `seen` (DecodeOptions::debug), what the first pass saw: its binary
// image at its resolution and every component it tried, in full-resolution
// pixels, with whether it was read as a glyph.
struct DetectSeen {
  cv::Mat threshold;  // CV_8UC1, set where dark (at 1 / scale of the frame)
  cv::Mat thresholded;  // the same size: set where the pass thresholded, clear where it left the frame out as flat (DecodeOptions::flat_block_contrast)
  int scale = 1;
  std::vector<cv::Rect> components;
  std::vector<char> read;
};
std::vector<GlyphRead> detect_glyphs(const cv::Mat& grey, const GlyphTemplate& tmpl, const DecodeOptions& o, int min_glyphs = 0, DetectSeen* seen = nullptr);

// DecodeOptions::debug, the pictures of the stages (Fix::debug_images,
// stage_pictures.cc), drawn over the frame's grey image: detection's
// "threshold" and "components"; the thesis' "threshold", "contours" and
// "polygons" (with their corner vertices and recognition); and for both the
// "glyphs" read and the "chains" (the thesis' windows) with the cells the
// fill read.
void add_detect_pictures(const cv::Mat& grey, const DetectSeen& seen, std::vector<std::pair<std::string, cv::Mat>>& out);
namespace thesis {
struct ThesisSeen;
}
void add_thesis_pictures(const cv::Mat& grey, const thesis::ThesisSeen& seen, std::vector<std::pair<std::string, cv::Mat>>& out);
void add_glyph_pictures(const cv::Mat& grey, const std::vector<GlyphRead>& glyphs, const std::vector<Chain>& chains, double min_confidence,
                        std::vector<std::pair<std::string, cv::Mat>>& out);
// A glyph as these pictures and Decoder::debug_overlay draw it: its outline
// (pixel corners), its colour by bit (E red, H blue, doubtful orange), and
// the outline with an arrow along its column axis.
std::vector<cv::Point> glyph_outline(const GlyphRead& g);
cv::Scalar glyph_colour(const GlyphRead& g, double min_confidence);
void draw_glyph(cv::Mat& img, const GlyphRead& g, const cv::Scalar& colour, int thickness);

// After the match (corner_refine.cc; the decoder runs it on the fix's glyphs
// where a pose is wanted): a classified glyph's corners (module square
// order, image_from_module their homography) moved to the steepest grey
// level rise across each side; false, corners untouched, where a side is not
// found.
// blur_along_px: the motion blur along the tape (TapeBlur::along_px; 0 none);
// from kRefineBlurMinModules of the glyph's module and kRefineBlurMinPx on,
// the sides across the tape are found where that blur leaves them in place:
// the whole edge where the ink runs on inwards, a 1-module bar's middle
// half a module in (corner_refine.cc).
constexpr double kRefineBlurMinModules = 0.5, kRefineBlurMinPx = 1.5;
constexpr double kRefineMaxRangePx = 12;
inline bool blur_moves_sides(double blur_along_px, double module_px) {
  return blur_along_px >= kRefineBlurMinPx && blur_along_px >= kRefineBlurMinModules * module_px;
}
bool refine_corners(const cv::Mat& grey, const cv::Matx33d& image_from_module, const GlyphTemplate& tmpl, int bit, double ink, double paper,
                    std::array<cv::Point2d, 4>& corners, double blur_along_px = 0);

// The motion blur along the tape, from the glyphs' edges (blur_measure.cc):
// the median width (contrast over steepest slope) of the sides of ink both
// bits share whose profile runs along the tape and of those across it,
// over the max_glyphs largest glyphs (detected ones first, then cells read)
// of kBlurMinModulePx a module or more and kBlurMinContrast grey levels;
// along_px, the blur's length, is sqrt(along^2 - across^2). measured:
// false where fewer than three sides of either kind were read.
inline constexpr double kBlurMinModulePx = 3, kBlurMinContrast = 20;
struct TapeBlur {
  bool measured = false;
  int glyphs = 0;
  double edge_along_px = 0, edge_across_px = 0;
  double along_px = 0;
};
TapeBlur measure_tape_blur(const cv::Mat& grey, const std::vector<GlyphRead>& glyphs, const GlyphTemplate& t, int max_glyphs = 8);

// With a calibrated camera: its pose (camera from floor, Rodrigues rvec and
// tvec) from floor points and their image points, each with the standard
// deviation expected of it (pose_refine.cc); false where none fits. With
// covariance: that of (rvec, tvec), from the weighted normal matrix, scaled
// up where the residuals exceed the corners' sigmas, and with
// corner_bias_px (each corner's three outline-growth displacements at the
// guard's figure) their systematic error's share added.
// The share of the guard's corner figure taken as one standard deviation
// of the corners' systematic error in a pose's covariance: the figure is a
// bound, about twice the outline growth measured at each blur
// (docs/DECISIONS.md, 'The guard's corner error by the frame's blur' and
// 'The camera pose's sigmas').
inline constexpr double kCornerBiasAsSigma = 0.5;
bool camera_pose_weighted(const std::vector<cv::Point3f>& floor_pts, const std::vector<cv::Point2f>& image_px, const std::vector<double>& sigma_px,
                          const cv::Matx33d& K, const cv::Mat& dist, cv::Vec3d& rvec, cv::Vec3d& tvec, cv::Matx66d* covariance = nullptr,
                          const std::vector<std::array<cv::Point2d, 3>>* corner_bias_px = nullptr);

// Stage 2: chains of glyphs along one tape. offsets[k] is glyph k's position
// in pitches from the chain's first glyph (gaps where glyphs were missed).
struct Chain {
  std::vector<int> glyph;    // into the glyph list
  std::vector<int> offset;   // increasing
  bool oriented = false;     // direction known from E glyphs
  // The fill's far piece of another chain's tape (far_piece.cc): that
  // chain's tag, and the offset in its frame this piece's offset 0 was read
  // at (match_chains joins the two there or a cell either side).
  int tag = -1;
  int far_piece_of = -1;
  int far_piece_at = 0;
};
std::vector<Chain> chain_glyphs(std::vector<GlyphRead>& glyphs, const GlyphTemplate& tmpl);

// The grid check (DecodeOptions::cell_max_shared_wrong): a cell under
// below_px a module whose grid leaves more than max_wrong of the modules
// both bits share on the wrong side of the middle (max_wrong -1: no check).
// read_cell_at erases such unsure reads, acceptance_class counts the rest
// as weak.
inline bool grid_suspect(int shared_wrong, double module_px, int max_wrong, double below_px) {
  return max_wrong >= 0 && shared_wrong > max_wrong && module_px < below_px;
}

// One glyph cell read where its corners are predicted (q: corners in the
// chain's frame, column axis towards higher indices): present when the
// modules shared by all glyphs show at least min_contrast grey levels.
struct CellReadOptions {
  double min_contrast = 0;     // grey levels
  int max_shift_quarters = 3;  // the grid is aligned within this many quarter modules
  // Confidence: the score gap to the best pattern of the other bit (an E
  // whose open side is unsure still reads E; the chain fill), or to the
  // second-best pattern of all, turned E included (verify, for which an E
  // that reads nearly as well turned is a finding).
  bool bit_gap = false;
  // >= 0: a cell that fails or reads less surely than this, at 3 px a
  // module or more, is read again with the modules along one scratch line
  // across the tape left out (wear lifts ink so); such a read is `masked`,
  // and kept only at rescue_min_confidence or more.
  double rescue_below = -1;
  double rescue_min_confidence = 0.5;
  // > 0: a cell cut by the image border is read on the modules left in the
  // image, when at least this many of those where the bits differ are left
  // (and enough shared ones to align and level the grid); such a read is
  // `masked` and `clipped`, kept only at rescue_min_confidence or more.
  int clipped_min_differ = 0;
  // +1 / -1: the neighbouring cell at the higher / lower columns is covered
  // (an occluder): a cell that fails or reads less surely than
  // rescue_min_confidence is read again with the columns beyond the
  // occluder's edge left out; such a read is `masked`, and kept only at
  // rescue_min_confidence or more.
  int occluded_side = 0;
  // > 0: a cell smaller than this (px a module) that the samples do not
  // read, or read less surely than rescue_min_confidence, is read by its
  // pixels (match_cell); below 1.5 px a module by its pixels only. Such a
  // read is `matched`: kept at match_min_statistic or more and when the
  // best fit explains match_min_explained of the cell's grey variance, with
  // a confidence under rescue_min_confidence (the weak class).
  double match_below_px = 0;
  double match_min_statistic = 128;
  double match_min_explained = 0.5;
  // >= 0: a read whose grid leaves more than this many of the shared
  // modules on the wrong side of the middle is an erasure under
  // rescue_min_confidence (DecodeOptions::cell_max_shared_wrong), in a
  // cell under max_shared_wrong_below_px a module only
  // (DecodeOptions::cell_max_shared_wrong_below_px).
  int max_shared_wrong = -1;
  double max_shared_wrong_below_px = 1e9;
  // A cell whose samples fit the tape between two glyphs (the cell 2 to
  // pitch - 2 modules along from a glyph's place) better than any glyph
  // holds none (DecodeOptions::fill_straddle_check).
  bool straddle_check = true;
};
CellRead read_cell_at(const cv::Mat& grey, const std::array<cv::Point2d, 4>& q, const GlyphTemplate& t, const CellReadOptions& co);

// A T built from the template, once per thread while the template stays
// the same (the cell readers' tables of modules and patterns).
template <class T>
const T& per_template(const GlyphTemplate& t) {
  thread_local const GlyphTemplate* cached = nullptr;
  thread_local std::unique_ptr<T> value;
  if (cached != &t) {
    value = std::make_unique<T>(t);
    cached = &t;
  }
  return *value;
}

// The patterns a cell may hold: ink[0], ink[1] the bits, then each turned
// by 180 degrees where that is not itself a bit (an E read against the
// chain), bit[k] the bit pattern k reads as.
void cell_patterns(const GlyphTemplate& t, std::vector<std::vector<std::vector<bool>>>& ink, std::vector<int>& bit);

// A cell read by fitting all its pixels to each pattern blurred as the
// camera images it (cell_match.cc): for cells of a few pixels a module.
struct CellMatchOptions {
  std::vector<double> sigmas_px{0.7, 1.1, 1.6};  // blurs tried (image px); the fit's best
  double margin_modules = 1;    // pixels this far outside the cell join the fit (its quiet zone)
  int max_shift_quarters = 3;   // the grid is aligned within this many quarter modules
  double max_pixels = 4000;     // larger cells are left to read_cell_at
  double min_noise_var = 1;     // grey levels^2: a floor under the noise the best fit leaves
  double coarse_min_explained = 0.25;  // cells whose coarse grid's best fit explains less of their variance are not fitted further (not present)
};
struct CellMatch {
  bool present = false;         // fitted (the cell lies in the image)
  bool turned = false;          // best fit a pattern turned by 180 degrees
  int bit = -1;
  double statistic = 0;         // other bit's least residual less the best's, over the noise variance
  double contrast = 0;          // grey levels from paper to ink the best fit gives
  double explained = 0;         // fraction of the cell's grey variance the best fit explains
  double shift_u = 0, shift_v = 0;  // modules
};
CellMatch match_cell(const cv::Mat& grey, const std::array<cv::Point2d, 4>& q, const GlyphTemplate& t, const CellMatchOptions& o = {});

// The tape's image as a bent strip (tape_arc.cc): tape coordinates in
// modules (along, across) -> an arc of curvature `params[8]` (1/modules)
// on the floor -> the floor's homography `params[0..7]` into the image.
// Exact over a stretch of one line or one arc of a flat floor.
struct TapeArcMap {
  std::array<double, 9> params{};
  double x0 = 0, y0 = 0;  // the tape point the arc is centred on
  double rms_px = 0;      // the fit's residual per point
  cv::Point2d image_of(double x_modules, double y_modules) const;
};
// Least squares (Levenberg-Marquardt from the homography, kappa = 0) over n
// correspondences tape (modules) -> image (px); false where degenerate.
// start: a fit of a neighbouring stretch to begin from (kept only where it
// fits these points within max(1 px, twice its own residual)).
bool fit_tape_arc(const cv::Point2f* tape, const cv::Point2f* image, std::size_t n, TapeArcMap& out, int iterations = 8, const TapeArcMap* start = nullptr);

// The layout's glyph `index` of `route`: its square's four corners on the
// floor (mm), in module-square order (kUnitSquare: the glyph's column axis
// along the route, its first row on the left), as the position's fit and
// the join's layout test take them.
inline std::array<cv::Point2d, 4> glyph_floor_corners(const gen::Layout& layout, const gen::RouteLayout& route, std::uint64_t index, int modules) {
  const double m = layout.tape.module_mm, half = modules / 2.0;
  const gen::Pose2 pose = route.geometry.pose_at(route.s_of(index, layout.tape.pitch_mm()));
  const double ct = std::cos(pose.heading_rad), sn = std::sin(pose.heading_rad);
  std::array<cv::Point2d, 4> out;
  for (int c = 0; c < 4; ++c) {
    const double u = (kUnitSquare[c][0] * 2 * half - half) * m, v = (half - kUnitSquare[c][1] * 2 * half) * m;
    out[static_cast<std::size_t>(c)] = {pose.x_mm + u * ct - v * sn, pose.y_mm + u * sn + v * ct};
  }
  return out;
}

// A chain glyph's four corners as fit correspondences: tape modules
// (offset P + {0, M}, {0, M}, module-square order) -> its image corners.
inline void add_glyph_corners(const GlyphRead& g, int offset, const GlyphTemplate& t, std::vector<cv::Point2f>& tape, std::vector<cv::Point2f>& image) {
  for (int c = 0; c < 4; ++c) {
    tape.emplace_back(static_cast<float>(offset * t.pitch_modules + kUnitSquare[c][0] * t.modules), static_cast<float>(kUnitSquare[c][1] * t.modules));
    image.emplace_back(g.corners[static_cast<std::size_t>(c)]);
  }
}

// Before it is filled, each gap in a chain counted again by the homography
// of the glyphs on its near side, or where they do not tell and
// from_far_side, of those on its far side (chain_fill.cc); offsets past a
// recounted gap move with it.
// fit_iterations: the refining steps of its homographies (DecodeOptions::fill_fit_iterations).
void recount_gaps(const std::vector<GlyphRead>& glyphs, Chain& chain, const GlyphTemplate& tmpl, int fit_iterations = 10, bool from_far_side = true);

// The far piece of a chain's tape past an occluder (far_piece.cc): cells
// beyond the chain's far end (the smaller glyphs' end), min_gap to max_gap
// cells on, scored by the template's shared ink and paper through the bent
// strip of the chain's fit_glyphs nearest glyphs shifted by up to
// max_shift_along / max_shift_across modules; the path of at least
// run_cells consecutive cells, each showing min_contrast grey levels or
// more at a shift within max_drift_along (along) and 1 (across) modules of
// the cell before's, with the largest sum starts the piece, read on (co)
// until max_misses empty cells in a row or max_cells. Its
// reads at min_confidence or more, (chain offset, glyph) in the chain's
// frame; none unless min_piece_glyphs were read.
struct FarPieceOptions {
  int min_chain_glyphs = 8;
  double max_far_module_ratio = 0.8;  // searched only where the far end's glyphs are at most this fraction of the near end's (perspective)
  int fit_glyphs = 40;
  int min_gap = 2, max_gap = 30;
  int max_shift_along = 4, max_shift_across = 6;
  int run_cells = 3;
  int max_drift_along = 1;  // modules the shift may change by from one cell to the next, along (across: 1)
  double min_contrast = 12;
  int max_cells = 30, max_misses = 3;
  double min_confidence = 0.25;
  int min_piece_glyphs = 3;
};
std::vector<std::pair<int, GlyphRead>> find_far_piece(const cv::Mat& grey, const std::vector<GlyphRead>& glyphs, const std::map<int, int>& at,
                                                       const GlyphTemplate& tmpl, const FarPieceOptions& fo, const CellReadOptions& co);

// Stage 2b: every chain of two or more glyphs read on through its gaps and
// past its ends where its glyphs' homographies predict cells (new glyphs are
// appended, marked `sampled`); detected glyphs found there are adopted, so
// chains split by an occluder join. Chains stay sorted, longest first.
// A chain that reads fewer than enough_reads glyphs, where no longer chain
// read that many, is filled a second time with its small cells read by their
// pixels where the samples fail (DecodeOptions::fill_match_below_px).
void fill_chains(const cv::Mat& grey, std::vector<GlyphRead>& glyphs, std::vector<Chain>& chains, const GlyphTemplate& tmpl, const DecodeOptions& o,
                 int enough_reads = 0);

// Where a chain A could lie given another tape B in view (tape_context.cc):
// each placement of A on a route (first index, direction, as WindowMatch)
// at which B's glyphs, carried to the floor through A's glyph corners at that
// placement, land on the layout's glyphs of another tape, and where B's lie.
struct ContextPlacement {
  int route = -1;
  std::uint64_t first = 0;
  bool reversed = false;
  int route_b = -1;
  std::uint64_t first_b = 0;
  bool reversed_b = false;
  bool operator==(const ContextPlacement&) const = default;
};
struct TapeContext {
  int b = -1;  // the other tape's chain
  std::vector<ContextPlacement> placements;
};
// Stage 3: the index of the chain's offset 0, if the acceptance rule allows.
struct WindowMatch {
  bool accepted = false;
  std::string reason;
  int route = -1;
  std::uint64_t first_index = 0;  // index at offset 0
  bool reversed = false;          // chain read against its stored order
  int symbols = 0, errors = 0;
  int max_errors = -1;            // E of the acceptance rule (-1: the read pattern's shape allows no fix at all)
  double bound = 1;
  // Read beside another tape (match_context): that tape's chain (-1: none)
  // and its placement, whose glyphs join the fix's geometry.
  int beside_chain = -1, beside_route = -1;
  std::uint64_t beside_first = 0;
  bool beside_reversed = false;
};

// A glyph read's class in the acceptance rule (WindowMatcher::kOrdinary,
// kSure, kWeak, kMasked; the misread probability each is assumed to have:
// DecodeOptions::assumed_glyph_error, assumed_sure_, assumed_weak_,
// assumed_masked_glyph_error). bench/spec_sweep measures each class's
// misreads against those (bench/decode_suite by confidence and source).
inline constexpr int kOrdinaryRead = 0, kSureRead = 1, kWeakRead = 2, kMaskedRead = 3;
inline int acceptance_class(const GlyphRead& g, const DecodeOptions& o) {
  if (g.masked) return kMaskedRead;
  // Read at a cell through a blur along the tape of more than
  // blur_weak_modules of its modules (blur_measure.cc; the decoder erases
  // those past blur_erase_modules): weak.
  const bool blurred = g.sampled && o.blur_weak_modules > 0 && g.blur_modules > o.blur_weak_modules;
  // Read by its pixels (cell_match.cc): by the fit's statistic, whatever
  // the confidence it was given.
  if (g.matched) return !blurred && g.statistic >= o.matched_ordinary_statistic ? kOrdinaryRead : kWeakRead;
  if (g.confidence < o.weak_confidence || blurred) return kWeakRead;
  if (g.confidence >= o.sure_confidence) return kSureRead;
  // Read at a cell whose grid leaves more shared modules on the wrong side
  // of the middle than cell_max_shared_wrong (chain_fill.cc), under
  // cell_max_shared_wrong_below_px a module: weak.
  return grid_suspect(g.shared_wrong, g.module_px, o.cell_max_shared_wrong, o.cell_max_shared_wrong_below_px) ? kWeakRead : kOrdinaryRead;
}

class WindowMatcher {
 public:
  WindowMatcher(const gen::Layout& layout, const DecodeOptions& o);
  // share: the part of max_wrong_fix and max_foreign_match this match may
  // spend (match_chains splits them between the chains of a frame and a
  // chain's join hypotheses so that the union over all stays within them).
  WindowMatch match(const std::vector<GlyphRead>& glyphs, const Chain& chain, double share = 1) const;
  // Whether match() could accept this chain at all, by its shape only: an
  // n-window with at most max_window_erasures erasures and enough glyphs
  // read that random glyphs (a foreign tape) pass with at most
  // max_foreign_match even with no error allowed.
  bool can_accept(const std::vector<GlyphRead>& glyphs, const Chain& chain) const;
  // R of the acceptance rule: disjoint n-windows of the pattern (-1:
  // erasure) holding at most max_window_erasures erasures.
  int disjoint_windows(const std::vector<int>& sym) const;
  // With a prior (Decoder::decode_near): the chain's offset 0 lies at an
  // index in [lo, hi] of route `route`. Every position there is scored over
  // all read glyphs (no error-free n-run needed) in both directions unless
  // the chain is oriented; the best is accepted iff its errors e <= E and no
  // other position has e <= E, E the largest e with
  //   B(E) = sum over the other positions j of C(w_j, E) eps^(w_j - E) <= max_wrong_fix
  // (w_j: the glyphs where position j's bits differ from the best's; the
  // union bound of match() restricted to the window), and
  //   (hi - lo + 1) sum_{i <= E} C(k, i) 2^-k <= max_foreign_match.
  WindowMatch match_near(const std::vector<GlyphRead>& glyphs, const Chain& chain, int route, std::uint64_t lo, std::uint64_t hi) const;
  // Chain A beside another tape B (tape_context): only the context's
  // placements are tried, each scored over the glyphs read in A and in B
  // together; the acceptance rule of match_near over that set (B(E) over
  // the distances from the best placement to every other, A's and B's
  // glyphs; the foreign-tape rule with the placements' count and the glyphs
  // of both). can_accept_context: whether it could accept at all, by shape.
  WindowMatch match_context(const std::vector<GlyphRead>& glyphs, const Chain& a, const Chain& b, const TapeContext& context, double share = 1) const;
  bool can_accept_context(const std::vector<GlyphRead>& glyphs, const Chain& a, const Chain& b, const TapeContext& context) const;
  // The most reads that disagree with the position accepted (route, first
  // index, direction) among any `run` consecutive reads of the chain.
  int clustered_errors(const std::vector<GlyphRead>& glyphs, const Chain& chain, int route, std::uint64_t first, bool reversed, int run = 8) const;
  // The thesis' window (Algorithm V.2): n glyphs in chain order, looked up
  // with no check beyond the window's existence on one route; the bound is
  // the chance that one of them was misread, 1 - (1 - eps)^n (d(n) = 1: one
  // misread glyph makes another valid window).
  WindowMatch locate_window(const std::vector<GlyphRead>& glyphs, const Chain& chain, bool reversed) const;
  // Largest number of misread glyphs accepted for k symbols and distance d,
  // and the bound N * C(d, d - e) * eps^(d - e) it leaves.
  double bound(int d, int e) const;
  int distance(int span, int erasures, int longest_run) const;
  // Union bound over every other shift j of the sequence: the read pattern
  // (erasures excluded) differs from shift j in w_j glyphs, and a wrong shift
  // passes with e <= E only if w_j - E of them were misread. Glyphs count
  // with the error probability of their class (glyph_class: read at
  // sure_confidence or more, detected or sampled at a predicted cell;
  // ordinary (and reads by their pixels at matched_ordinary_statistic or
  // more); any read below weak_confidence (and the other reads by their
  // pixels); read past a scratch;
  // DecodeOptions, measured by bench/decode_suite); w_j split by class:
  //   B(E) = sum_j misread_bound(w_j, E)  (a term with |w_j| <= E makes B = 1).
  // The w_j come from the pattern's windows over the whole period
  // (shift-and-add: the difference of two shifts is a third shift).
  static constexpr int kOrdinary = kOrdinaryRead, kSure = kSureRead, kWeak = kWeakRead, kMasked = kMaskedRead, kClasses = 4;  // acceptance_class's
  int glyph_class(const GlyphRead& g) const { return acceptance_class(g, o_); }
  double class_error(int cls) const;
  // The (w_j by class, number of shifts) pairs of a pattern (empty where the
  // period is too long to scan), and B(E) over them.
  std::vector<std::pair<std::array<int, kClasses>, std::uint64_t>> weight_histogram(const std::vector<int>& sym, const std::vector<int>& cls) const;
  double bound_over(const std::vector<std::pair<std::array<int, kClasses>, std::uint64_t>>& hist, int E) const;
  // B(E) for every E = 0 .. max_e in one pass over the histogram (each
  // term's symmetric sums serve every E).
  std::vector<double> bounds_over(const std::vector<std::pair<std::array<int, kClasses>, std::uint64_t>>& hist, int max_e) const;
  // Whether the period is short enough to scan for a pattern of this span.
  bool scans_period(std::size_t span) const;
  // Where it is not (orders above 22): the shifts whose weight over the
  // read glyphs is at most W, found without the scan. Each read position p
  // is a linear function of the state (a(j), ..., a(j + n - 1)); n of them
  // independent (an information set) fix the state, so a shift of weight W
  // or less has at most W ones there, and every pattern of W or fewer ones
  // on the set, mapped back to its state, finds each such shift exactly
  // once: the entries of weight_histogram of weight <= W, exactly. The
  // `rest` (weight > W: the rest of the period, but no more than the
  // layout's glyphs, since a shift matters only where it leads to a
  // position on a route) is bounded shift by shift by misread_bound of
  // the worst W + 1 reads (`worst`: the most error-prone classes first),
  // which bounds any term of more weight. W: the least
  // whose tail is at most 1 % of max_wrong_fix at target_e errors, within
  // max_patterns patterns enumerated. W = -1: the read positions do not fix
  // the state (some other shift reads alike; no bound below 1).
  struct LowWeight {
    std::vector<std::pair<std::array<int, kClasses>, std::uint64_t>> hist;
    int W = -1;
    std::array<int, kClasses> worst{};
    double rest = 0;
  };
  LowWeight low_weight_histogram(const std::vector<int>& sym, const std::vector<int>& cls, int target_e, double max_wrong_fix,
                                 double max_patterns = 4e6) const;
  // B(E) from it: the enumerated shifts' terms plus the rest's.
  double low_weight_bound(const LowWeight& lw, int E) const;
  // The chain's symbols by offset (-1: erasure) and each glyph's class.
  void read_pattern(const std::vector<GlyphRead>& glyphs, const Chain& chain, std::vector<int>& sym, std::vector<int>& cls) const;
  // P(at least |w| - E of the differing glyphs, w[c] of class c, misread) bound.
  double misread_bound(const std::array<int, kClasses>& w, int E) const;
  // The positions a chain is matched against: the layout's glyphs, twice
  // where the chain's direction is unknown (both are tried).
  double tried_positions(const Chain& chain) const { return glyphs_ * (chain.oriented ? 1 : 2); }
  // The fewest glyphs a chain of unknown direction must read to be told
  // from a foreign tape with no error (rule (c) with e = 0, the whole
  // budget) at the chance max_foreign_match (the fill's
  // fill_enough_foreign_match, not necessarily the rule's own).
  int foreign_min_reads(double max_foreign_match) const { return guidepath::foreign_min_reads(2 * glyphs_, max_foreign_match); }
  const gen::Layout& layout() const { return layout_; }
  // The glyphs of all classes in w.
  static int weight(const std::array<int, kClasses>& w) { return w[0] + w[1] + w[2] + w[3]; }
  // For a chain of unknown direction, the part of B that the shifts of one
  // direction leave out: sum over every position on a route read the other
  // way than the best (first, reversed) of misread_bound(distance to the
  // best over the read glyphs, E); 1 if one lies within E.
  double opposite_direction_bound(const std::vector<int>& sym, const std::vector<int>& cls, std::uint64_t first, bool reversed, int E) const;
  // The acceptance rule over an explicit candidate set (match_near,
  // match_context): sym / cls the read pattern, expect[c] candidate c's
  // printed symbols at the same places (2: none printed). The best
  // candidate, its errors, E (-1: none allowed) and B(E).
  struct AmongResult {
    int best = -1, errors = 0, E = -1, within = 0;
    double bound = 1;
  };
  AmongResult accept_among(const std::vector<int>& sym, const std::vector<int>& cls, const std::vector<std::vector<int>>& expect, double max_wrong_fix,
                           double max_foreign_match) const;
  // The elementary symmetric sums behind it: out[m] = P-bound that some m of
  // the |w| glyphs are all misread, m = 0 .. |w|.
  void symmetric_sums(const std::array<int, kClasses>& w, std::vector<double>& out) const;

 private:
  const gen::Layout& layout_;
  DecodeOptions o_;
  const MSequence& seq_;
  std::unique_ptr<WindowIndexer> indexer_;
  std::vector<int> d_;       // d(k) for consecutive k
  std::vector<int> prefix_;  // prefix sums of the sequence over one period + 160 (orders <= 22)
  double glyphs_ = 0;        // the layout's glyphs (positions a fix can take)
};

// The layout's glyphs on the floor, for a tape seen beside another
// (tape_context.cc): every glyph's pose by route and index, the printed ones
// in a grid by position, and for each glyph how far the nearest printed
// glyph off its own centre line is (another tape, or its own route coming
// back), within radius_mm.
class PlaceIndex {
 public:
  PlaceIndex(const gen::Layout& layout, double radius_mm);
  // Route r's glyph `index` (nullptr off the route).
  const gen::Pose2* pose(int route, std::uint64_t index) const;
  // The nearest printed glyph off that glyph's centre line (half a code band
  // or more to its side), within radius_mm; infinity where none is.
  double other_tape_mm(int route, std::uint64_t index) const;
  // The printed glyph nearest (x, y) within r_mm: false where none is.
  bool nearest(double x_mm, double y_mm, double r_mm, int& route, std::uint64_t& index) const;
  // The glyphs (route, index) with a finite other_tape_mm, in layout order:
  // the only places a tape can be seen beside another.
  const std::vector<std::pair<int, std::uint64_t>>& beside() const { return beside_; }
  double radius_mm() const { return radius_mm_; }

 private:
  struct Entry {
    float x, y;
    int route;
    std::uint64_t index;
  };
  std::int64_t key(double x_mm, double y_mm) const;
  double radius_mm_, cell_mm_;
  std::vector<std::uint64_t> first_;               // per route
  std::vector<std::vector<gen::Pose2>> poses_;     // per route, by index - first
  std::vector<std::vector<float>> other_mm_;       // per route, by index - first
  std::vector<std::pair<std::int64_t, Entry>> grid_;  // printed glyphs, sorted by cell key
  std::vector<std::pair<int, std::uint64_t>> beside_;
};

// The context of chains[a]: the chain off A's centre line with the most
// glyphs read, and the placements its position allows. Decided by the glyphs'
// positions alone (no bit is compared), so that match_chains can fix the
// frame's shares first. nullopt where no other chain is off A's line, A's
// corners fix no homography, or more than context_max_placements fit.
std::optional<TapeContext> tape_context(const std::vector<GlyphRead>& glyphs, const std::vector<Chain>& chains, std::size_t a, const PlaceIndex& places,
                                        const gen::Layout& layout, const GlyphTemplate& tmpl, const DecodeOptions& o);

// Stage 3 without a prior (chain_join.cc): every chain matched, a chain's
// continuation beyond a gap too long for the fill joined to it when exactly
// one placement of it is accepted; the limits of the acceptance rule split
// between the chains (and a chain's join hypotheses) whose shape allows a
// fix, so that they bound the whole frame. Returns one match per chain left
// (joined pieces removed).
// A chain that no hypothesis of its own could fix (WindowMatcher::can_accept)
// with another tape in view is matched in that context instead
// (tape_context, WindowMatcher::match_context), under the same budget;
// places may be null (no context is tried).
std::vector<WindowMatch> match_chains(std::vector<GlyphRead>& glyphs, std::vector<Chain>& chains, const GlyphTemplate& tmpl,
                                      const WindowMatcher& matcher, const DecodeOptions& o, const PlaceIndex* places = nullptr);

// Without a camera file, the lens's radial distortion about the frame's
// centre from a chain's corners (lens_estimate.cc): d, the radial shift at
// the frame's corner (half_diagonal_px from the centre) as a fraction of its
// radius, fitted with the floor -> image homography (image_from_floor, the
// floor relative to floor_mean, its start) to the corners seen, each
// weighted by sigma_px; sigma_d scaled by the fit's reduced chi-square;
// image_from_floor the homography fitted with it (floor relative to
// floor_mean -> the corners with the distortion taken off); chi2_without
// the weighted squared residual at the start (d = 0), chi2_with at the
// last Gauss-Newton pass.
struct LensEstimate {
  bool ok = false;
  double d = 0, sigma_d = 0;
  double chi2_without = 0, chi2_with = 0;
  cv::Matx33d image_from_floor;
};
LensEstimate estimate_radial_distortion(const std::vector<cv::Point2f>& floor, const std::vector<cv::Point2f>& seen, const std::vector<double>& sigma_px,
                                        const cv::Point2d& floor_mean, const cv::Matx33d& image_from_floor, const cv::Point2d& centre,
                                        double half_diagonal_px);
// The corners seen with that distortion taken off.
std::vector<cv::Point2f> undistort_radial(const std::vector<cv::Point2f>& seen, double d, const cv::Point2d& centre, double half_diagonal_px);

}  // namespace guidepath::decode
