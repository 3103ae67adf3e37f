#pragma once
// The renderer (issue 4): one camera view of a layout, drawn from the exact
// glyph geometry (module outlines projected through the camera model and
// filled with area antialiasing on a supersampled grid), on a floor that can
// carry texture and clutter and need not be flat, then degraded. Shared by
// `render`, `simulate`, `plan`, the decoder's tests and its benchmarks.
#include <cstdint>
#include <functional>
#include <opencv2/core.hpp>
#include <unordered_map>
#include <vector>

#include "gen/layout.h"
#include "render/installation.h"
#include "render/view_geometry.h"

namespace guidepath::render {

// Every degradation is a seedable parameter; 0 (or 1 for gain and gamma)
// leaves the image alone.
struct Degradations {
  double blur_sigma_px = 0;       // Gaussian blur
  double motion_blur_px = 0;      // length of a linear motion blur
  double motion_blur_deg = 0;     // its direction in the image (0 = +x)
  double noise_sigma = 0;         // additive Gaussian noise, grey levels
  double gain = 1;                // multiplies the image
  double gamma = 1;               // out = 255 (in / 255)^gamma
  double vignetting = 0;          // corner darkening: 1 - v (r / r_corner)^2
  double gradient = 0;            // illumination falls by this fraction across the image
  double gradient_deg = 0;        // direction in which it falls
  int shadow_bands = 0;           // shadow stripes on the floor
  double shadow_depth = 0.5;      // fraction of light they take away
  double shadow_width_mm = 120;
  double specular = 0;            // peak added brightness of a specular spot, grey levels
  double specular_radius_px = 60;
  int jpeg_quality = 0;           // 1..100; 0 = no JPEG round trip
  double occlusion = 0;           // fraction of the visible tape covered by an occluder
  double dirt = 0;                // dirt spots per 100 x 100 mm of floor and tape
  double damage = 0;              // probability that an inked module is erased
  double wear = 0;                // 0..1: ink contrast lost, scratches across the tape
  std::uint64_t seed = 1;
  void check() const;             // throws InputError naming the parameter
};

struct RenderOptions {
  int supersample = 3;            // S x S coverage samples per pixel
  double paper_grey = 225, ink_grey = 25;  // dark-on-light; swapped for light-on-dark
  double floor_grey = 135, floor_texture = 22, wall_grey = 80;
  bool clutter = false;           // painted lines, text and stray shapes on the floor
  std::uint64_t clutter_seed = 7;
  FloorShape floor;
  Degradations degrade;
  void check() const;
};

// Art drawn in the glyph cells instead of the tape's E and H: a cells x
// cells bitmap (true = ink, row 0 to the left of the track, column 0
// towards lower indices) of cell_mm cells, centred on each glyph (the
// comparison benchmarks' tapes of AprilTags and ArUco markers).
struct GlyphArt {
  int cells = 0;
  double cell_mm = 0;
  std::function<std::vector<std::vector<bool>>(const gen::Glyph&)> ink;
};

// Glyphs and route outlines of a layout with a grid for visibility queries;
// built once, used for many views.
class Scene {
 public:
  void set_glyph_art(GlyphArt art) { art_ = std::move(art); }
  const GlyphArt* glyph_art() const { return art_.cells > 0 ? &art_ : nullptr; }
  explicit Scene(const gen::Layout& layout);
  // The tape as laid (installation defects), not as the layout says.
  Scene(const gen::Layout& layout, LaidTape laid);
  const gen::Layout& layout() const { return layout_; }
  const std::vector<gen::Glyph>& glyphs() const { return glyphs_; }
  // Glyph positions (in glyphs()) whose centres fall in the box.
  std::vector<int> glyphs_in(double x0, double y0, double x1, double y1) const;
  struct Sample {
    double s_mm, x_mm, y_mm, heading_rad;
  };
  const std::vector<std::vector<Sample>>& centrelines() const { return lines_; }
  // Extra damage of glyph k (probability that an inked module is erased).
  double glyph_damage(std::size_t k) const { return k < damage_.size() ? damage_[k] : 0; }
  // True where route r has no tape at s (a strip missing).
  bool band_gap(int route, double s_mm) const;

 private:
  void index_glyphs();
  const gen::Layout& layout_;
  std::vector<gen::Glyph> glyphs_;
  double cell_mm_;
  std::unordered_map<std::int64_t, std::vector<int>> grid_;
  std::vector<std::vector<Sample>> lines_;
  std::vector<double> damage_;
  std::vector<BandGap> gaps_;
  GlyphArt art_;
};

struct RenderStats {
  int glyphs_drawn = 0;
  double tape_pixels = 0;      // band coverage summed over the image (before occlusion)
  double occluded_tape_pixels = 0;
  double time_ms = 0;
};

// The kernel of a linear motion blur of length_px in the image direction deg
// (0 = +x), centred, summing to 1 (CV_32F, 2 ceil(length_px) + 1 square):
// the line sampled at 4 points a kernel pixel and splatted bilinearly.
cv::Mat motion_blur_kernel(double length_px, double deg);

// CV_8UC1 image of the camera's size.
cv::Mat render_view(const Scene& scene, const ViewGeometry& view, const RenderOptions& options, RenderStats* stats = nullptr);

// Floor footprint of the view: floor points seen along the image border (and
// the centre), clipped at the view's range.
std::vector<cv::Point2d> view_footprint(const ViewGeometry& view, int per_side = 16);
// Its bounding box on the floor, grown by margin_mm.
cv::Rect2d footprint_box(const ViewGeometry& view, double margin_mm);

}  // namespace guidepath::render
