#pragma once
// decode: a camera frame to an absolute track position (SPEC §4).
// One Decoder per layout (and camera), built once, shared between threads:
// decode() keeps no state between calls. Content failures are results with a
// reason (status no_fix), never exceptions.
#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "common/camera.h"
#include "common/window_profile.h"
#include "decode/marker_pose.h"
#include "decode/self_calibrate.h"
#include "decode/thesis_options.h"
#include "decode/track_profile.h"
#include "gen/layout.h"

namespace guidepath::decode {

struct DecodeOptions {
  std::string pipeline = "default";   // "default" or "thesis" (the thesis' nine steps, thesis.h, for comparison)
  thesis::ThesisOptions thesis;
  double threshold_offset = 8;        // adaptive threshold: dark if below the local mean minus this ...
  int flat_block_contrast = 12;       // ... in each row of blocks of flat_block_px (at the detection scale) from the first whose grey levels span this much or more (or lies beside one) to the last; elsewhere no pixel is dark (0: in every block)
  int flat_block_px = 8;
  int max_component_holes = 8;        // a thresholded component with more holes is no glyph (clutter, noisy dark regions)
  bool split_dark_regions = true;     // in a frame with fewer glyphs than the layout's order, a component that is no glyph but holds two grey levels at least split_min_contrast apart (a tape darker than the floor, its paper below the local mean with its glyphs) is split at Otsu's level of its own pixels ...
  int split_min_area = 64;            // ... where it has this many pixels or more (at the detection scale)
  double split_min_contrast = 40;     // ... the two levels' means this far apart
  double retry_window_scale = 1.0 / 3;  // in a frame still short of glyphs, the threshold is tried again with its window this much smaller (a narrow tape on a floor far darker or brighter than it; 0: no retry)
  bool full_resolution_retry = true;   // in a frame searched at half resolution (detect_scale 0, 1280x720 and more), still short of glyphs and showing as many blobs of a small glyph's size, the components are found again at full resolution (glyphs of under about 3 px a module)
  double coarse_reject = 0.4;         // a component whose outline, sampled as a glyph, mismatches both templates in more than this fraction of the modules is no glyph (coarse_mismatch; 0: no such test) ...
  double coarse_min_module_px = 4;    // ... tested where its area says this many pixels a module or more (area / 15 modules of ink; smaller glyphs' outlines at 1/detect_scale are too coarse)
  double min_confidence = 0.25;       // glyphs classified less surely are erasures
  double assumed_glyph_error = 1e-3;  // probability that a glyph read with min_confidence is misread (acceptance rule)
  double sure_confidence = 0.75;      // glyphs read at least this surely (detected, or sampled at a predicted cell) are misread with the probability below
  double assumed_sure_glyph_error = 1e-4;
  double weak_confidence = 0.5;       // glyphs read less surely than this (detected, or at a cell the chain predicts: chain_fill.cc)
  double assumed_weak_glyph_error = 2e-2;  // are misread with this probability (all four classes measured by bench/decode_suite; docs/DECISIONS.md)
  double assumed_masked_glyph_error = 3e-2;  // glyphs read past a scratch (fill_scratch_masks, kept at weak_confidence or more) are misread with this probability
  double matched_ordinary_statistic = 256;  // reads by their pixels (cell_match.cc) at this statistic or more count as ordinary (assumed_glyph_error), the rest as weak
  int cluster_reads = 8;              // a match whose glyphs disagree with it in more than max_clustered_errors of any cluster_reads consecutive reads is refused (0: no such test; not with a prior) ...
  int max_clustered_errors = 2;       // ... (misreads are independent; a slipped or mixed chain's are not)
  double max_wrong_fix = 1e-9;        // bound on the wrong-fix probability per frame
  double max_foreign_match = kDefaultMaxForeignMatch;  // 1e-4: chance that random glyphs (a foreign tape) match some position (rule (c); 1e-3 tried: docs/DECISIONS.md 'The foreign-tape limit: 1e-3 tried')
  int max_window_erasures = 2;        // candidate windows may hold this many erasures, each filled both ways
  int max_image_side = 8192;          // larger images are refused
  double corner_bias_px = 0.5;        // systematic error assumed of the outline's glyph corners (blur, threshold) ...
  double corner_bias_refined_px = 0.25;  // ... and of refined ones (refine_corners) ...
  bool corner_bias_by_blur = true;     // ... or, where the frame's edge blur is measured (and the refinement is not for a motion blur), by each glyph's edge width over its module: ...
  double corner_bias_sharp_px = 0.15;  // ... this at a ratio of at most corner_bias_sharp_below_ratio, rising to corner_bias_refined_px at corner_bias_full_at_ratio ...
  double corner_bias_sharp_below_ratio = 0.38, corner_bias_full_at_ratio = 0.48;  // ... (refined glyphs grow by half of (ratio - 0.38) px: bench/corner_bias) ...
  double corner_bias_sharp_edge_px = 1.75;  // ... on frames whose edges are at most this wide (sharp: under blur small glyphs grow past the flat figure); the position's sensitivity to it:
  double max_position_bias = 0.1;     // at most this many pitches, else no_fix (the position would be extrapolated)
  bool correct_outline_dilation = true;  // the glyph outlines' common growth (ink spread, blur, the threshold) estimated from the glyphs' size against their pitch and taken off the corners ...
  double max_outline_dilation_px = 0.5;   // ... where what is taken off is at most this (more is no ink spread: motion blur lengthens glyphs along the tape only) ...
  double max_dilation_sigma_px = 0.2;     // ... and known to this standard deviation or better; ...
  double dilation_deadband_px = 0.1;      // ... the part over this taken off (below it the refined corners' own errors differ by glyph type and side: bench/corner_bias)
  bool refine_for_blur = true;        // refine_corners told the motion blur measured along the tape (fix.motion_blur_px), and every view blurred by half a module or more refined (corner_refine.cc)
  double max_position_sigma = 0.1;    // predicted sigma of the position at most this many pitches (else no_fix)
  bool position_from_fill_cells = true;  // where the detected glyphs alone would extrapolate the position past those limits, the cells the chain fill read join its fit
  bool position_from_pose = true;      // with a camera file: the principal point's floor point from the camera's pose (6 parameters, the scale across the strip from the pitch along it) ...
  double pose_position_max_rms_ratio = 1.5;  // ... where the pose's corner residual RMS is at most this times the homography's (+ 0.1 px) and it passes the guard ...
  bool pose_position_first = true;    // ... wherever it does (false: only where the homography's position would extrapolate past the guard's limits)
  bool position_from_nominal_pose = true;  // without one: the same from a pinhole pose at the image centre, fitted at each f and lens of a sweep, used where the position does not depend on them ...
  double nominal_pose_min_f = 0.3, nominal_pose_max_f = 3.0;  // ... f from this to this times the frame's width ...
  int nominal_pose_steps = 5;                                  // ... in this many geometric steps ...
  std::vector<double> nominal_pose_distortions{-0.08, -0.04, 0, 0.04};  // ... each with a radial distortion moving the frame's corner by these fractions ...
  double nominal_pose_first_bias_ratio = 0.3;  // ... where the homography's position would be refused, or its corner-error sensitivity is over this part of the limit ...
  double nominal_pose_max_tilt_deg = 20;        // ... (and there the pose's is smaller), on a view this close to straight down
  bool estimate_lens = true;          // without one: the lens's radial distortion about the frame's centre fitted with the position's homography (lens_estimate.cc) ...
  double lens_min_z = 5;              // ... and taken off the corners where the fit tells it from none by this many standard deviations ...
  double lens_max_shift = 0.3;        // ... and it moves the frame's corner by at most this fraction of its radius
  bool both_polarities = true;
  bool refine_corners = true;         // the fix's glyph corners from the grey level's steepest rise across each side (corner_refine.cc), where a pose is wanted ...
  bool refine_when_extrapolated = true;  // ... and where the outlines' corners would extrapolate the position past the guard's limits ...
  double refine_guard_ratio = 2.5;       // ... by at most this factor (else the outlines' fit is no geometry to refine)
  int detect_scale = 0;               // components found at 1/scale resolution (0: 2 for frames of 1280x720 and more)
  bool nearest_route = true;           // the fix on the route nearest the principal point's floor point, where that is not the tape read (a branch, a crossing); false: the tape read
  bool fill_chains = true;             // read missed glyphs where each chain predicts them (chain_fill.cc)
  bool recount_gaps = true;            // each gap's cell count from the homography of the larger glyphs before it (chain_fill.cc), not one glyph's frame
  bool recount_from_far_side = true;   // ... or where those do not tell, of the glyphs after it
  bool fill_bit_gap = true;            // a cell's confidence is its gap to the other bit (CellReadOptions::bit_gap)
  bool fill_scratch_masks = true;      // a cell that fails or reads unsurely is read again past the scratch line its shared modules show
  bool fill_occluder_edges = true;     // a cell that fails beside a covered one is read again with the columns beyond the occluder's edge left out (CellReadOptions::occluded_side)
  double fill_covered_contrast = 0.2;  // a cell read empty is covered (an occluder) below this fraction of its chain's glyph contrast
  int fill_fit_iterations = 2;         // Levenberg-Marquardt steps after the DLT for the homographies that predict cells (the position's own fit takes 10)
  int fill_clipped_min_differ = 2;     // a chain's end cell cut by the image border is read when this many modules where the bits differ are left in the image (0: never; CellReadOptions::clipped_min_differ)
  double fill_match_below_px = 4;     // cells under this many px a module that the samples fail are read by their pixels (CellReadOptions::match_below_px; 0: never)
  double fill_match_min_px = 0.8;     // ... down to this many (the samples read from 1.5)
  double fill_match_min_statistic = 128;      // CellReadOptions::match_min_statistic
  double fill_match_min_explained = 0.5;      // CellReadOptions::match_min_explained
  int cell_max_shared_wrong = 1;       // a cell read by its samples whose grid leaves more of the shared modules than this on the wrong side of the middle counts as weak, and under weak_confidence as an erasure (-1: no such rule; docs/DECISIONS.md) ...
  double cell_max_shared_wrong_below_px = 4;  // ... for cells under this many px a module only (fill_match_below_px: the far cells where views drawn from the SPEC misread; 1e9: every cell)
  int fill_match_margin_reads = 4;   // ... in chains that read fewer glyphs than a foreign tape needs (WindowMatcher::foreign_min_reads at fill_enough_foreign_match) plus this many
  double fill_enough_foreign_match = 1e-4;  // ... that chance of a foreign tape's match (fixed, not max_foreign_match: a looser rule does not make the fill read less)
  int fill_match_max_misses = 20;     // ... and extends a chain across this many empty cells in a row of them (else fill_max_misses)
  int fill_match_extrapolate_glyphs = 40;  // ... predicting such cells past an empty one from this many nearest glyphs (else fill_extrapolate_glyphs)
  // Motion blur along the tape (blur_measure.cc), in a cell's own modules:
  // a cell read at its predicted place (by its samples or its pixels)
  // through more than blur_weak_modules counts as weak (acceptance_class;
  // one read past a scratch keeps that class), through more than
  // blur_erase_modules it is an erasure (0: no such rule). Set on views
  // drawn from the SPEC with a known blur (docs/DECISIONS.md, 'Motion blur
  // along the tape').
  double blur_weak_modules = 3.0;
  double blur_erase_modules = 4.0;
  // Cells blurred over this many of their modules do not join the
  // position's fit (their grid's alignment along the tape moves with the
  // blur; 0: no such limit). With refine_for_blur the measured blur also
  // tells refine_corners where a glyph's edges stay in place.
  double position_cell_max_blur_modules = 2.0;
  bool fill_cross_check = true;      // a cell under fill_match_below_px read below sure_confidence is read again where the bent strip through the chain's fill_match_extrapolate_glyphs nearest glyphs puts it: the surer read kept, neither where they differ (docs/DECISIONS.md)
  bool fill_match_arc = true;         // ... by the bent strip through them (tape_arc.cc: a line or an arc on the floor), not their homography
  int fill_max_misses = 5;            // stop extending a chain after this many empty cells in a row
  bool fill_straddle_check = true;    // a predicted cell whose samples fit the tape between two glyphs better than a glyph holds none (chain_fill.cc Roles::straddles)
  bool fill_far_piece = true;         // ... and where that reads too few, the tape's far piece past an occluder found by its structure (far_piece.cc) ...
  int far_piece_radius = 1;           // ... joined at the cell it was read in or this many either side (chain_join.cc)
  bool fill_cut_overruns = true;      // a chain's sampled end cells that lie on a longer chain's glyphs cut (its fill ran across an occluder onto the far piece; chain_join.cc joins the two)
  bool fill_reorient = true;          // a chain its E glyphs did not orient is turned round where the fill reads more of them turned against it than along it
  bool fill_retry_longer_baseline = true;  // a cell right past a read one that the four nearest glyphs' prediction misses is read again where the longer baseline below predicts it
  int fill_extrapolate_glyphs = 8;    // past an empty cell, cells predicted from this many nearest glyphs (else 4)
  bool join_chains = true;            // pieces of one tape joined across longer gaps: crossings, occluders (chain_join.cc)
  int join_fit_pitches = 12;          // the gap predicted from the glyphs this near the chain's end
  double join_max_lateral = 1.5;      // the far piece's first glyph at most this many modules off the near piece's centre line
  int join_max_gap = 40;              // ... and at most this many cells beyond its end
  bool join_bent_strip = true;        // ... where the near piece's end homography puts the far piece off its line, the far piece placed by the bent strip through the near piece's glyphs there (tape_arc.cc: a curve)
  double join_layout_max_pitches = 0.75;  // a join the bits accept is kept only where the shorter piece's glyph nearest the longer lies within this part of a pitch of where the longer piece's floor homography (the layout's corners at the fix) puts it (0: no such test) ...
  double join_layout_max_step_pitches = 0.5;  // ... and each next glyph of it this near where the one before lay, less its prediction (chain_join.cc)
  int join_uncertain_radius = 1;      // where the far piece's cell is uncertain, this many cells either side tried too
  bool join_both_sides = true;        // ... the gap also predicted from the far piece's glyphs, the placements both estimates allow tried
  bool tape_context = true;           // a chain too short to fix alone, with another tape in view: matched where the layout has that other tape beside it (tape_context.cc)
  double context_radius_pitches = 40;  // ... the other tape's glyph at most this many pitches from the chain's nearest one
  int context_max_placements = 64;     // ... more placements than this: no context
  int context_shift_a = 1;             // ... each placement found tried too with the chain this many cells either side, the other tape where it was (tape_context.cc)
  bool context_beside_joins = true;    // ... and a chain whose only hypotheses are joins across a gap tried beside the other tape too, under the same share (chain_join.cc)
  bool self_calibrate = true;         // without a camera file: f and the camera pose from the glyphs (self_calibrate.h)
  SelfCalibrationOptions self_calibration;
  bool read_markers = true;           // the layout's dock markers in view: the camera's pose relative to them (marker_pose.h)
  MarkerOptions markers;
  bool profile = false;               // with a camera file: the 3D profile of the visible track (track_profile.h)
  int profile_patch_glyphs = 2;       // each glyph's 3D position from the pose of itself and this many neighbours each side (0: its own)
  double marker_range_mm = 3000;      // with a fix, markers are looked for only this near it (the search costs 10-50 ms)
  bool debug = false;                 // keep a picture of each stage in the result (Fix::debug_images)
  void check() const;
};

struct GlyphRead {
  cv::Point2d centre;
  std::array<cv::Point2d, 4> corners;  // image: glyph (col 0,row 0), (5,0), (5,5), (0,5) in module units
  int bit = -1;
  double confidence = 0;
  bool directed = false;               // E: its open side gives the direction
  double module_px = 0;
  bool sampled = false;                // read at a cell predicted by its chain, not detected
  bool masked = false;                 // read with the modules along a scratch left out (chain_fill.cc)
  bool matched = false;                // read by fitting the cell's pixels to each pattern (cell_match.cc)
  double statistic = 0;                // matched: the fit's statistic (CellMatch::statistic)
  double ink = 0, paper = 0;           // grey levels of the detected glyph's ink and the paper around it
  // The corners moved to the grey level's steepest rise across each side
  // (corner_refine.cc), in the same order as `corners`, where the decoder
  // refines them: for the position and the camera pose. `corners` (the
  // outline's) place the modules and predict the neighbours (refined
  // corners there read 4 % fewer head frames under hard conditions).
  std::array<cv::Point2d, 4> fine_corners;
  bool fine = false;
  bool clipped = false;                // touches the image border: its outline may be cut there
  bool far_piece = false;              // read in a far piece past an occluder (far_piece.cc): its corners are no part of the position
  int shared_wrong = 0;                // read at a cell (chain_fill.cc): the modules both bits share left on the wrong side of the middle
  double blur_modules = 0;             // read at a cell: the frame's motion blur along the tape in this cell's modules (blur_measure.cc; 0: not measured)
};

// A glyph cell read at predicted corners (Decoder::read_cell).
struct CellRead {
  bool present = false;      // the shared modules show a glyph
  bool turned = false;       // a glyph that reads only turned by 180 degrees (an E pointing backwards)
  GlyphRead glyph;           // bit and confidence (0 when turned), aligned corners
  double shift_u = 0, shift_v = 0;  // grid alignment found, modules along / across
  double contrast = 0;       // paper minus ink on the shared modules, grey levels
  bool sampled = false;      // the grid was sampled (the cell lies in the image); contrast is then the cell's
};

struct Fix {
  std::string status = "no_fix";  // "fix" | "no_fix"
  std::string reason;
  std::string pipeline;            // "thesis" when read by the thesis' pipeline (empty: the default)
  std::string route;
  std::uint64_t index = 0;
  double s_mm = 0, lateral_mm = 0, x_mm = 0, y_mm = 0, track_angle_deg = 0;
  std::string window;              // bits read along the chain ('-' erasure), in index order
  int symbols = 0, corrected = 0;
  double wrong_fix_bound = 1;      // bound on P(wrong) under the acceptance rule
  double position_sigma_mm = 0;    // predicted standard deviation of (x_mm, y_mm), largest axis
  double position_bias_mm = 0;     // how far a systematic corner error of corner_bias(_refined)_px (on sharp frames by module: corner_bias_by_blur) would move (x_mm, y_mm)
  double outline_growth_px = 0;    // the glyph outlines' common growth taken off their corners (DecodeOptions::correct_outline_dilation; 0: none)
  double lens_shift = 0;           // without a camera file: the lens's radial distortion taken off the corners for the position, as the frame corner's radial shift over its radius (DecodeOptions::estimate_lens; 0: none)
  double motion_blur_px = -1;      // the blur along the tape measured on the glyphs' edges where cells were read at their predicted places (blur_measure.cc; -1: not measured)
  double time_ms = 0;
  std::vector<std::pair<std::string, double>> stage_ms;  // wall time per stage, in order
  struct CameraPoseOut {
    double s_mm = 0, lateral_mm = 0, x_mm = 0, y_mm = 0, height_mm = 0;
    double yaw_deg = 0, pitch_deg = 0, roll_deg = 0, focal_px = 0;
    bool self_calibrated = false;
    double focal_sigma_px = -1;     // self-calibrated: the predicted sigma of focal_px
    std::string focal_source;       // self-calibrated: "frame" (this frame's glyphs) or "running" (the video's running estimate)
    // The pose's predicted standard deviations (with a camera file from
    // the weighted fit over the corners, pose_refine.cc; self-calibrated
    // from the joint fit of f and the pose, f's uncertainty included, or at
    // the running f), the corners' systematic growth included: the
    // rotation's, about its least-determined axis, and the nadir's along
    // its least-determined floor direction and the height's (-1: not
    // given; docs/DECISIONS.md, 'The camera pose's sigmas'). A straight
    // tape holds the camera's turn about the tape's axis only by the
    // glyphs' width, so a view of few or small glyphs has large ones.
    double rotation_sigma_deg = -1, nadir_sigma_mm = -1, height_sigma_mm = -1;
  };
  std::optional<CameraPoseOut> camera;  // with a calibrated camera (--camera), or self-calibrated where f is observable
  std::string self_calibration;         // without a camera: why f is not given (empty when it is)
  // With a camera file that gives a mount: the nadir and yaw by the
  // flat-earth model (track_profile.h; height, pitch and roll are the mount's).
  std::optional<CameraPoseOut> flat_earth;
  double flat_earth_rms_mm = 0;
  // --profile: each glyph's 3D position in the floor frame (x forward, y
  // left, z up; origin on the floor under the camera: track_profile.h).
  struct ProfileOut {
    std::uint64_t index = 0;
    double s_mm = 0, x_mm = 0, y_mm = 0, z_mm = 0;
    std::optional<cv::Point2d> flat_earth_mm;
  };
  std::vector<ProfileOut> profile;
  std::string profile_frame;
  // The chain's glyph corners: floor (plant mm minus (x_mm, y_mm)) and image
  // (pixels, undistorted with a camera, or by the lens fitted from the tape
  // where lens_shift is set), for re-posing with another f.
  std::vector<cv::Point2d> corners_floor_mm, corners_image_px;
  std::vector<double> corners_sigma_px;  // each corner's expected standard deviation (its glyph's size)
  std::vector<std::array<cv::Point2d, 3>> corners_bias_px;  // and its systematic displacements at the guard's figure (grown along, across, both)
  cv::Vec2d principal_point{0, 0};
  std::optional<MarkerRead> marker;     // a dock marker of the layout in view (with or without a fix)
  std::vector<GlyphRead> glyphs;   // everything classified (for --debug)
  // DecodeOptions::debug: a picture of each stage, in order, BGR at the
  // frame's size: "threshold" (detection's first pass, dark where set),
  // "components" (each one tried: green read as a glyph, red not),
  // "glyphs" (detected, by bit: E red, H blue, doubtful orange), "chains"
  // (each chain in its colour through its glyphs, with the cells the fill
  // read: predicted cells thin, cells read by their pixels yellow) and
  // "fix" (debug_overlay). The thesis' pipeline gives its own first steps
  // instead of the first two: "threshold" (at the histogram's valley),
  // "contours", "polygons" (with their corner vertices, by what the tree
  // search recognised).
  std::vector<std::pair<std::string, cv::Mat>> debug_images;
  std::vector<std::string> other_routes;  // other tapes seen in the view
  int route_index = -1;                   // into the layout's routes
  cv::Matx33d floor_from_image = cv::Matx33d::eye();  // plant mm from (undistorted) pixels, of the fix's chain
  nlohmann::json to_json(const std::string& image) const;
};

// The frame as 8-bit grey, whatever another program wrote: 16-bit and
// floating-point frames scaled to 0..255 (floats in 0..1 as most tools
// write them), colour and colour with alpha converted, grey with alpha
// read by its grey; an 8-bit grey frame as it is (the same pixels, not a
// copy). False for other channel counts.
bool frame_grey(const cv::Mat& image, cv::Mat& grey);

struct Chain;
struct WindowMatch;

class Decoder {
 public:
  Decoder(const gen::Layout& layout, std::optional<Camera> camera, DecodeOptions options = {});
  ~Decoder();
  Decoder(const Decoder&) = delete;
  Decoder& operator=(const Decoder&) = delete;
  // CV_8UC1 or CV_8UC3 image.
  Fix decode(const cv::Mat& image) const;
  // With a prior from outside the frame (a drive's continuity, odometry):
  // the principal point is within radius_mm of s_mm on `route`. Only
  // positions there are candidates, which lets the window decoder accept a
  // read with more misread glyphs (and without an error-free run of n) at
  // the same wrong-fix bound (WindowMatcher::match_near).
  struct Prior {
    std::string route;
    double s_mm = 0, radius_mm = 0;
  };
  Fix decode_near(const cv::Mat& image, const Prior& prior) const;
  // Without a camera file: the camera pose of a fix recomputed with a focal
  // length from outside the frame (FocalTracker's running estimate); false
  // when it does not fit.
  bool repose(Fix& fix, double f_px, double sigma_f_px) const;
  // Looks again for a dock marker with a focal length from outside the
  // frame (the running estimate), where none was read (without a camera
  // file a marker seen square on has no f of its own).
  void reread_marker(const cv::Mat& image, Fix& fix, double f_px) const;
  // Overlay of a result on its image (glyph outlines by bit, chain, fix).
  cv::Mat debug_overlay(const cv::Mat& image, const Fix& fix) const;
  const gen::Layout& layout() const;
  // Reads one glyph cell of a grey (dark-on-light) image at the given
  // corners, ordered as GlyphRead::corners with the column axis towards
  // higher indices (verify inspects every cell of the layout this way).
  CellRead read_cell(const cv::Mat& grey, const std::array<cv::Point2d, 4>& corners, double min_contrast, int max_shift_quarters = 3) const;

 private:
  struct ChainGeometry {
    std::vector<cv::Point2f> image, floor, raw;
    std::vector<std::uint64_t> index;  // per glyph (four corners each)
    std::vector<double> sigma_px;      // per corner: its expected error (corner_sigma_px)
    std::vector<unsigned char> outline;  // per corner: a detected glyph's outline corner (not a sampled cell's, not cut by the border)
    double dilation_px = 0;            // the outlines' common growth taken off image and raw (outline_dilation) ...
    std::vector<cv::Point2f> image_seen;  // ... and, where it was, image and image_from_floor as they were before (empty otherwise)
    cv::Matx33d image_from_floor_seen;
    cv::Mat H;  // image -> floor; empty when degenerate
    cv::Matx33d image_from_floor;  // the fit H inverts: floor relative to floor_mean -> image
    cv::Point2d floor_mean;
    std::size_t own_glyphs = 0;  // the chain's own glyphs come first (index); the other tape's read beside it follow
  };
  Fix decode_impl(const cv::Mat& image, const Prior* prior) const;
  void add_marker(const cv::Mat& image, Fix& fix, std::optional<double> focal_hint) const;
  // with_sampled: the cells the chain fill read count too (their grid's
  // corners), not only the detected glyphs' outlines.
  // The points alone; match_geometry fits them (fit_geometry).
  ChainGeometry chain_geometry(const std::vector<GlyphRead>& glyphs, const Chain& chain, const WindowMatch& match, bool with_sampled = false) const;
  ChainGeometry match_geometry(const std::vector<GlyphRead>& glyphs, const std::vector<Chain>& chains, std::size_t c, const WindowMatch& match,
                               bool with_sampled = false) const;
  static void fit_geometry(ChainGeometry& cg, const DecodeOptions& o);
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace guidepath::decode
