// Thesis step 1 (section III.3.1): one global threshold at the grey level of
// the local minimum between the two intensity modes of the histogram.
#include <algorithm>
#include <array>
#include <opencv2/imgproc.hpp>

#include "common/error.h"
#include "decode/thesis.h"

namespace guidepath::decode::thesis {

void ThesisOptions::check() const {
  if (min_contour_px < 8 || max_contour_px < min_contour_px) throw_input_error("thesis.min_contour_px", "needs 8 <= min <= max");
  if (!(scan_along_adplu > 0)) throw_input_error("thesis.scan_along_adplu", "must be positive");
  if (!(max_point_error_px > 0)) throw_input_error("thesis.max_point_error_px", "must be positive");
  if (!(colang_deg > 0 && colang_deg < 90)) throw_input_error("thesis.colang_deg", "must be in (0, 90)");
  if (!(break_px >= 0) || !(break_modules >= 0)) throw_input_error("thesis.break_px", "must not be negative");
  if (!(h_ratio > 0 && h_ratio < 1)) throw_input_error("thesis.h_ratio", "must be in (0, 1)");
  if (!(ratio_tolerance > 0)) throw_input_error("thesis.ratio_tolerance", "must be positive");
  if (!(hash_tolerance_modules > 0 && hash_tolerance_modules < 0.5)) throw_input_error("thesis.hash_tolerance_modules", "must be in (0, 0.5)");
  if (max_breaks < 1 || max_breaks > 6) throw_input_error("thesis.max_breaks", "must be in [1, 6]");
  if (min_matched_vertices < 4) throw_input_error("thesis.min_matched_vertices", "must be at least 4");
  if (pose != "auto" && pose != "flat-earth" && pose != "least-squares" && pose != "image")
    throw_input_error("thesis.pose", "must be auto, flat-earth, least-squares or image");
  if (pose_iterations < 1 || pose_iterations > 10000) throw_input_error("thesis.pose_iterations", "must be in [1, 10000]");
  if (!(neighbour_tolerance > 0 && neighbour_tolerance < 0.5)) throw_input_error("thesis.neighbour_tolerance", "must be in (0, 0.5)");
  if (max_neighbour_order < 1 || max_neighbour_order > 10) throw_input_error("thesis.max_neighbour_order", "must be in [1, 10]");
}

int valley_threshold(const cv::Mat& grey) {
  CV_Assert(grey.type() == CV_8UC1);
  std::array<double, 256> h{};
  for (int y = 0; y < grey.rows; ++y) {
    const std::uint8_t* row = grey.ptr<std::uint8_t>(y);
    for (int x = 0; x < grey.cols; ++x) h[row[x]] += 1;
  }
  // Smoothed until exactly two local maxima remain (the two modes of a light
  // tape and its dark glyphs and floor); the valley is the minimum between them.
  std::array<double, 256> s{};
  for (int it = 0; it < 4000; ++it) {
    int maxima = 0, first = -1, second = -1;
    for (int i = 1; i < 255; ++i)
      if (h[static_cast<std::size_t>(i)] > h[static_cast<std::size_t>(i - 1)] && h[static_cast<std::size_t>(i)] >= h[static_cast<std::size_t>(i + 1)]) {
        ++maxima;
        if (first < 0) first = i;
        else second = i;
      }
    if (maxima == 2) {
      int valley = first;
      for (int i = first; i <= second; ++i)
        if (h[static_cast<std::size_t>(i)] < h[static_cast<std::size_t>(valley)]) valley = i;
      return valley;
    }
    if (maxima < 2) return -1;
    for (int i = 0; i < 256; ++i) {
      const double a = h[static_cast<std::size_t>(std::max(0, i - 1))], c = h[static_cast<std::size_t>(std::min(255, i + 1))];
      s[static_cast<std::size_t>(i)] = (a + h[static_cast<std::size_t>(i)] + c) / 3;
    }
    h = s;
  }
  return -1;
}

void threshold_objects(const cv::Mat& grey, int T, bool dark_objects, cv::Mat& binary) {
  binary.create(grey.rows + 2, grey.cols + 2, CV_8UC1);
  binary.setTo(0);
  for (int y = 0; y < grey.rows; ++y) {
    const std::uint8_t* in = grey.ptr<std::uint8_t>(y);
    std::uint8_t* out = binary.ptr<std::uint8_t>(y + 1) + 1;
    for (int x = 0; x < grey.cols; ++x) out[x] = dark_objects ? (in[x] < T) : (in[x] > T);
  }
}

}  // namespace guidepath::decode::thesis
