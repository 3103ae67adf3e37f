#pragma once
// The thesis' pipeline (DESIGN.md "Decoding", steps 1-9), every stage as the
// thesis describes it, selectable as a whole (DecodeOptions::pipeline,
// `guidepath decode --pipeline thesis`) so that it can be measured beside the
// default pipeline. One file per stage:
//   thesis_threshold.cc  1. global threshold at the histogram valley (III.3.1)
//   thesis_contour.cc    2. Freeman chain-code contour tracing (III.3.2, Flowchart III.1)
//   thesis_polygon.cc    3. scan-along by area deviation (Flowchart III.2, Table III.1),
//                           split-and-merge by area deviation per length unit
//                           (Algorithm III.1) and vertex adjustment by descent
//   thesis_corners.cc    4. the trusion parser (III.D, Fig III.13)
//   thesis_recognize.cc  5. tree search on sorted segment lengths (III.4.2, Flowchart III.5)
//                        6. model-scene vertex matching by geometric hashing (IV.4.2)
//   thesis_pose.cc       7. per-glyph 3D position: flat-earth model (IV.3, eq IV.7) or
//                           iterative least squares (Algorithm IV.1, Haralick-Joo, with
//                           the Arun SVD fit in its planar closed form)
//   thesis_order.cc      8. ordering by first/second-order neighbours (Algorithm V.1)
//                        9. window positioning (Algorithm V.2)
// Where the thesis' constants were tied to its 512x512 views of large glyphs
// they are options here (docs/DECISIONS.md says which and why).
#include <array>
#include <cstdint>
#include <functional>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "common/camera.h"
#include "common/templates.h"
#include "decode/stages.h"
#include "decode/thesis_options.h"

namespace guidepath::decode::thesis {


// 1. The grey level at the valley between the histogram's two dominant modes
// (the histogram smoothed by 3-point means until it has two maxima); -1
// where it never becomes bimodal.
int valley_threshold(const cv::Mat& grey);
// Object pixels (1) and background (0); objects are the pixels below T when
// `dark_objects` (dark ink), above it otherwise. `binary` gets a 1-pixel
// background border (contour tracing needs no bounds checks).
void threshold_objects(const cv::Mat& grey, int T, bool dark_objects, cv::Mat& binary);

// 2. A closed boundary as its first pixel and Freeman chain codes (Fig III.2:
// 0 = +x, 2 = -y (up), 4 = -x, 6 = +y; the region on the left).
struct Contour {
  cv::Point start;                 // image pixel
  std::vector<std::uint8_t> codes;
  long twice_area = 0;             // shoelace area of the boundary pixels, x2 (positive: an outer boundary)
};
extern const int kChainDx[8], kChainDy[8];
// Traces every region of a padded binary image (threshold_objects) in raster
// order, marking traced pixels 2; returns the outer boundaries of
// [min_len, max_len] pixels.
std::vector<Contour> trace_contours(cv::Mat& binary, int min_len, int max_len);
std::vector<cv::Point> contour_points(const Contour& c);

// 3. Polygon approximation on a contour's points (indices into them).
// Area deviation (x2) between boundary points m and n along the contour
// (eq III.5: the sum of Table III.1's dA_i, from prefix sums).
class AreaDeviation {
 public:
  explicit AreaDeviation(const Contour& c);
  long twice_area(int m, int n) const;             // m -> n along the contour (wrapping)
  double adplu(int m, int n) const;                // |A| / L, area deviation per length unit (eq III.15)
  const std::vector<cv::Point>& points() const { return pts_; }
 private:
  std::vector<cv::Point> pts_;
  std::vector<long> prefix_;  // prefix sums of x_i dy_i - y_i dx_i
};
std::vector<int> scan_along(const AreaDeviation& ad, double max_adplu);
// Split-and-merge seeded by `initial`, E_i = ADPLU of segment i, then vertex
// adjustment by descent until no vertex moves.
std::vector<int> split_and_merge(const AreaDeviation& ad, std::vector<int> initial, double e_max, int max_adjust_passes);

// 4. Corner vertices of a polygon (cyclic) by the trusion parser over LINE /
// BREAK / CORNER primitives; a BREAK is at most `max_breaks` short segments
// (the thesis' buffer of four: 2).
std::vector<cv::Point2d> parse_corners(const std::vector<cv::Point2d>& polygon, double colang_deg, double break_px, int max_breaks = 2);

// 5./6. The template's glyphs as polygons (module units, (col, row), the ink on the left).
struct Models {
  std::array<std::vector<cv::Point2d>, 2> polygon;           // per bit
  std::array<std::array<std::vector<double>, 2>, 2> ratios;  // per bit, per direction family: sorted lengths / longest
  std::array<bool, 2> directed{};                            // per bit: differs from itself turned by 180 degrees (E: gives the direction)
  // Geometric hashing's model table: [bit][basis j][vertex i], the affine
  // coordinates of vertex i in the basis (v_j, v_j-1 - v_j, v_j+1 - v_j).
  std::array<std::vector<std::vector<cv::Point2d>>, 2> basis_coords;
  int modules = 5;
};
Models build_models(const GlyphTemplate& t);
// Tree search on the sorted segment lengths: the bit, or -1 (not a code).
// `score` in [0, 1]: 1 - the largest ratio deviation / tolerance.
int recognise(const std::vector<cv::Point2d>& corners, const Models& m, const ThesisOptions& o, double& score);
// Geometric hashing: scene corners <-> model vertices. On success the model
// (col, row) -> image homography through the matched pairs.
bool match_vertices(const std::vector<cv::Point2d>& corners, const Models& m, int bit, const ThesisOptions& o,
                    std::vector<std::pair<int, int>>& pairs, cv::Matx33d& image_from_model);

// 7. Per-glyph 3D position of the glyph centroid.
// Flat-earth (eq IV.7): the floor point under an undistorted normalised
// image point for a camera at mount height, pitch and roll; x forward, y
// left of the camera's nadir (mm). False above the horizon.
bool flat_earth_point(const CameraMount& mount, double xn, double yn, cv::Point3d& floor);
// Algorithm IV.1 (Haralick-Joo) with the Arun SVD fit (planar closed form):
// model points (z = 0, mm) and their rays (normalised image points) -> the
// camera-frame rotation and translation; returns the iterations used, -1
// when it failed.
int least_squares_pose(const std::vector<cv::Point2d>& model_mm, const std::vector<cv::Point2d>& rays, int max_iterations, cv::Matx33d& R,
                       cv::Vec3d& T, double* residual = nullptr);
// Arun, Huang, Blostein: R, T minimising sum |R p_i + T - r_i|^2 with all
// p_i in the plane z = 0 (closed form: no iterative SVD).
bool fit_rigid_planar(const std::vector<cv::Point2d>& p, const std::vector<cv::Vec3d>& r, cv::Matx33d& R, cv::Vec3d& T);

// 8./9. A recognised code as Algorithm V.1 sorts them.
struct Code {
  int bit = -1;
  cv::Point2d image_centroid;
  cv::Point3d position;   // 3D (mm) or image (px, z = 0)
  double d0 = 0;          // pitch at this code, in position units
  cv::Vec2d column_dir;   // image direction of the glyph's column axis (for E: towards higher indices)
  int order = 0;          // order of neighbourhood: 0 unmarked, 1 first, 2 second
  int gap = 1;            // pitches to the previous code of its list
};
// Algorithm V.1 repeated until every code is in a list: each list starts at
// the unmarked code nearest the image border and steps to the unmarked code
// whose distance d minimises |d - d0|.
std::vector<std::vector<int>> sort_codes(std::vector<Code>& codes, cv::Size image, const ThesisOptions& o);
// Algorithm V.2: the first n consecutive codes of a list joined by
// first-order neighbours (positions into `list`), or empty.
std::vector<int> window_positioning(const std::vector<Code>& codes, const std::vector<int>& list, int n);

// Steps 1-9 on one grey image in one polarity. `lap(stage)` is called after
// each stage (per-stage timing). The windows are chains of exactly n glyphs
// in list order, aligned so that each glyph's column axis runs along the
// list; `reversed` when the window's E glyphs point against the list.
struct ThesisRead {
  std::vector<GlyphRead> glyphs;  // every recognised code
  std::vector<Chain> windows;
  std::vector<bool> reversed;
  std::string reason;             // why there is no window
};
struct ThesisContext {
  const GlyphTemplate* tmpl = nullptr;
  Models models;
  const Camera* camera = nullptr;  // undistortion and 3D; none: positions in the image
  double pitch_mm = 24, module_mm = 3;
  int order = 12;
};
// With `seen` (DecodeOptions::debug): each step's result, for its picture.
struct ThesisSeen {
  int level = -1;                                  // 1. the valley's grey level
  cv::Mat objects;                                 // 1. object pixels 255, at the frame's size
  std::vector<std::vector<cv::Point>> contours;    // 2. outer boundaries traced
  std::vector<std::vector<cv::Point2d>> polygons;  // 3. each contour's polygon
  std::vector<std::vector<cv::Point2d>> corners;   // 4. its corner vertices
  std::vector<int> bits;                           // 5. the tree search's code (-1: none)
};
ThesisRead read_thesis(const cv::Mat& grey, bool dark_objects, const ThesisContext& ctx, const ThesisOptions& o, const std::function<void(const char*)>& lap,
                       ThesisSeen* seen = nullptr);

}  // namespace guidepath::decode::thesis
