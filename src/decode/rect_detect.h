#pragma once
// The dominant rectangle of an image (`guidepath rect`, dock markers):
// candidate quadrilaterals from the contours of thresholded regions (both
// polarities, global and local thresholds), each side refined to sub-pixel
// by a line fitted to edge points found along its normals, and scored by
// its support in OpenCV's line segment detector (LSD): the fraction of each
// side covered by collinear segments. The source paper grouped LSD segments
// with a Voronoi diagram; here the regions do the grouping and LSD is the
// test that each side is a straight edge.
#include <opencv2/core.hpp>
#include <vector>

#include "common/rectangle.h"

namespace guidepath::decode {

struct RectDetectOptions {
  double min_area_fraction = 0.002;  // a candidate covers at least this fraction of the image
  double max_area_fraction = 0.95;
  double border_px = 3;              // corners this close to the image border: cut by it, refused
  double min_support = 0.5;          // every side at least this much covered by LSD segments
  double min_contrast = 12;          // grey levels across every side
  bool use_lsd = true;               // false: no LSD support (faster; contours and edges only)
  int max_candidates = 12;
  void check() const;                // throws InputError naming the option
};

struct QuadCandidate {
  rect::Quad corners;          // refined, cyclic order
  double area_px = 0;
  double support = 0;          // smallest LSD coverage over the four sides (1 with use_lsd off)
  double contrast = 0;         // smallest median edge step over the four sides, grey levels
  double residual_px = 0;      // RMS distance of the edge points to their fitted lines
  bool dark_inside = true;     // the quad is darker than its surroundings
  double score = 0;
};

// Best first. `grey` CV_8UC1.
std::vector<QuadCandidate> detect_quads(const cv::Mat& grey, const RectDetectOptions& o = {});

// Refines corners given to within a few pixels to the intersections of lines
// fitted to the edges; false where a side has too few edge points.
bool refine_quad(const cv::Mat& grey, rect::Quad& q, double search_px, QuadCandidate* stats = nullptr);

}  // namespace guidepath::decode
