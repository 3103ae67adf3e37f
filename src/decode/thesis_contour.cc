// Thesis step 2 (section III.3.2, Flowchart III.1): boundary tracing with
// Freeman chain codes. The image is scanned left to right, top to bottom; the
// pattern "background pixel followed by an object pixel" not yet traced
// starts a boundary, which is followed with the region kept on its left,
// testing the neighbours in order from the background side (the most likely
// next pixel, straight on, comes early: at most seven tests per pixel).
// Traced pixels are marked 2 so that no boundary is traced twice; only chain
// codes are stored, not points.
#include <cstdlib>

#include "decode/thesis.h"

namespace guidepath::decode::thesis {

const int kChainDx[8] = {1, 1, 0, -1, -1, -1, 0, 1};
const int kChainDy[8] = {0, -1, -1, -1, 0, 1, 1, 1};

namespace {
// Chain code of a neighbour offset (dx, dy) in {-1, 0, 1}^2.
constexpr int kCodeOf[3][3] = {{3, 2, 1}, {4, -1, 0}, {5, 6, 7}};  // [dy + 1][dx + 1]
}  // namespace

std::vector<Contour> trace_contours(cv::Mat& b, int min_len, int max_len) {
  CV_Assert(b.type() == CV_8UC1);
  std::vector<Contour> out;
  const int W = b.cols, H = b.rows;
  const long cap = 4L * W * H + 16;  // a closed boundary visits each pixel at most four times
  for (int y = 1; y < H - 1; ++y) {
    std::uint8_t* row = b.ptr<std::uint8_t>(y);
    for (int x = 1; x < W - 1; ++x) {
      if (!(row[x - 1] == 0 && row[x] == 1)) continue;
      Contour c;
      c.start = cv::Point(x - 1, y - 1);
      // Moore tracing: rotate about P from the last background pixel towards
      // the region (increasing codes keep the region on the left).
      int px = x, py = y, back = 4;  // the background neighbour, as a code from P
      int first_code = -1;
      long twice_area = 0;
      for (long steps = 0; steps < cap; ++steps) {
        int found = -1;
        for (int k = 1; k <= 7; ++k) {
          const int code = (back + k) & 7;
          if (b.at<std::uint8_t>(py + kChainDy[code], px + kChainDx[code]) != 0) {
            found = code;
            break;
          }
        }
        if (found < 0) break;  // a single pixel
        if (px == x && py == y && found == first_code) break;  // Jacob's stopping rule: the first move again
        if (first_code < 0) first_code = found;
        const int prev = (found + 7) & 7;  // background just before the found pixel
        const int bx = px + kChainDx[prev], by = py + kChainDy[prev];
        twice_area += static_cast<long>(px) * kChainDy[found] - static_cast<long>(py) * kChainDx[found];
        b.at<std::uint8_t>(py, px) = 2;
        px += kChainDx[found];
        py += kChainDy[found];
        back = kCodeOf[by - py + 1][bx - px + 1];
        c.codes.push_back(static_cast<std::uint8_t>(found));
      }
      b.at<std::uint8_t>(y, x) = 2;
      // The region on the left of a y-down image: outer boundaries have a
      // negative shoelace sum; holes (a boundary entered from inside a
      // hollow region) a positive one.
      c.twice_area = -twice_area;
      const int n = static_cast<int>(c.codes.size());
      if (n >= min_len && n <= max_len && c.twice_area > 0) out.push_back(std::move(c));
    }
  }
  return out;
}

std::vector<cv::Point> contour_points(const Contour& c) {
  std::vector<cv::Point> p;
  p.reserve(c.codes.size());
  cv::Point q = c.start;
  for (const std::uint8_t code : c.codes) {
    p.push_back(q);
    q.x += kChainDx[code];
    q.y += kChainDy[code];
  }
  return p;
}

}  // namespace guidepath::decode::thesis
