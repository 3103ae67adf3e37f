// Thesis steps 8 and 9 (section V, "Pseudo-random window positioning").
// 8. Algorithm V.1: the recognised codes sorted in the order they follow on
//    the guide path. The list starts at the code nearest the image border
//    (the visible path enters there); Find-neighbor steps to the unmarked
//    code whose distance d minimises |d - d0| (d0 the pitch) and marks it a
//    first-order neighbour when d is close to d0, second-order otherwise (a
//    code was missed between them). Repeated on the codes left over, so that
//    every tape in view gets its list. Beyond the thesis: a neighbour must be
//    close to a whole number of pitches, at most max_neighbour_order away
//    (the thesis' search has no limit, which joins tapes and clutter).
// 9. Algorithm V.2: the first n consecutive codes joined by first-order
//    neighbours are the window.
#include <cmath>
#include <limits>

#include "decode/thesis.h"

namespace guidepath::decode::thesis {

std::vector<std::vector<int>> sort_codes(std::vector<Code>& codes, cv::Size image, const ThesisOptions& o) {
  std::vector<std::vector<int>> lists;
  for (auto& c : codes) c.order = 0;
  auto border_distance = [&](const Code& c) {
    return std::min(std::min(c.image_centroid.x, image.width - 1 - c.image_centroid.x), std::min(c.image_centroid.y, image.height - 1 - c.image_centroid.y));
  };
  for (;;) {
    int top = -1;
    for (std::size_t i = 0; i < codes.size(); ++i)
      if (codes[i].order == 0 && (top < 0 || border_distance(codes[i]) < border_distance(codes[static_cast<std::size_t>(top)]))) top = static_cast<int>(i);
    if (top < 0) break;
    std::vector<int> list{top};
    codes[static_cast<std::size_t>(top)].order = 1;
    codes[static_cast<std::size_t>(top)].gap = 0;
    int b = top;
    for (;;) {  // Find-neighbor(B)
      const Code& B = codes[static_cast<std::size_t>(b)];
      int best = -1;
      double best_dev = std::numeric_limits<double>::infinity(), best_d = 0;
      for (std::size_t i = 0; i < codes.size(); ++i) {
        if (codes[i].order != 0) continue;
        const cv::Point3d diff = codes[i].position - B.position;
        const double d = std::sqrt(diff.dot(diff)), d0 = 0.5 * (B.d0 + codes[i].d0);
        if (std::abs(d - d0) < best_dev) {
          best_dev = std::abs(d - d0);
          best = static_cast<int>(i);
          best_d = d / d0;
        }
      }
      if (best < 0) break;
      const long k = std::lround(best_d);
      Code& C = codes[static_cast<std::size_t>(best)];
      if (std::abs(best_d - 1) <= o.neighbour_tolerance) {
        C.order = 1;
        C.gap = 1;
      } else if (k >= 2 && k <= o.max_neighbour_order && std::abs(best_d - static_cast<double>(k)) <= o.neighbour_tolerance) {
        C.order = 2;
        C.gap = static_cast<int>(k);
      } else {
        break;
      }
      list.push_back(best);
      b = best;
    }
    lists.push_back(std::move(list));
  }
  return lists;
}

std::vector<int> window_positioning(const std::vector<Code>& codes, const std::vector<int>& list, int n) {
  int run_start = 0;
  for (int p = 0; p < static_cast<int>(list.size()); ++p) {
    // A second-order link ends a run; the code after the gap starts the next.
    if (p == 0 || codes[static_cast<std::size_t>(list[static_cast<std::size_t>(p)])].order != 1) run_start = p;
    if (p - run_start + 1 == n) {
      std::vector<int> w;
      for (int q = run_start; q <= p; ++q) w.push_back(q);
      return w;
    }
  }
  return {};
}

}  // namespace guidepath::decode::thesis
