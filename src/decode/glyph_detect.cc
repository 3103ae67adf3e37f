// Stage 1: glyphs in the image. Local-mean threshold (DESIGN: the thesis'
// global valley threshold fails under uneven light; in a frame short of
// glyphs, dark regions split at their own grey level and a narrower window),
// connected components, the glyph square's four corners from the
// component's hull refined by line fits at the 50 % grey level, and the
// 5 x 5 module grid sampled through the square's homography against both
// templates in all four rotations.
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <opencv2/imgproc.hpp>

#include "decode/stages.h"

// The threshold's pixel loop compiled twice, for AVX2 and for baseline
// x86-64, and chosen when the program loads (function multiversioning; the
// package stays portable): 5 % of a downward head's frame (bench_decode,
// the two builds alternated). Not under the sanitizers, whose runtime is
// not up yet when the choice is made.
#if defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(undefined_behavior_sanitizer)
#define GUIDEPATH_NO_CLONES
#endif
#endif
#if defined(__SANITIZE_ADDRESS__)
#define GUIDEPATH_NO_CLONES
#endif
#if defined(__x86_64__) && defined(__GNUC__) && !defined(GUIDEPATH_NO_CLONES)
#define GUIDEPATH_AVX2_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define GUIDEPATH_AVX2_CLONES
#endif

namespace guidepath::decode {

namespace {


// Four corners of a convex point set: the farthest pair, then the farthest
// points on each side of their line; ordered clockwise in the image.
bool quad_of(const std::vector<cv::Point>& hull, std::array<cv::Point2d, 4>& q) {
  if (hull.size() < 4) return false;
  std::size_t a = 0, b = 0;
  double best = -1;
  for (std::size_t i = 0; i < hull.size(); ++i)
    for (std::size_t j = i + 1; j < hull.size(); ++j) {
      const cv::Point v = hull[i] - hull[j];
      const double d = static_cast<double>(v.x) * v.x + static_cast<double>(v.y) * v.y;
      if (d > best) {
        best = d;
        a = i;
        b = j;
      }
    }
  const cv::Point2d A = hull[a], B = hull[b];
  double lo = 0, hi = 0;
  cv::Point2d C = A, D = A;
  for (const auto& p : hull) {
    const double s = (B - A).cross(cv::Point2d(p) - A);
    if (s > hi) {
      hi = s;
      C = p;
    }
    if (s < lo) {
      lo = s;
      D = p;
    }
  }
  if (hi <= 0 || lo >= 0) return false;
  // D lies on the negative side of A->B: for A top-left, B bottom-right, D is top-right.
  q = {A, D, B, C};  // visually clockwise (image y down), like the canonical square
  return true;
}

// Twice the signed area of a closed polygon (the shoelace sum), in
// integers: exact, as the sum of doubles was for any contour of an image
// (each term and every partial sum far below 2^53), at a third of its cost.
double twice_area(const std::vector<cv::Point>& c) {
  long long a = 0;
  for (std::size_t i = 0, j = c.size() - 1; i < c.size(); j = i++)
    a += static_cast<long long>(c[j].x) * c[i].y - static_cast<long long>(c[i].x) * c[j].y;
  return static_cast<double>(a);
}

cv::Point2d intersect(const cv::Vec4f& l1, const cv::Vec4f& l2) {
  const cv::Point2d p(l1[2], l1[3]), r(l1[0], l1[1]), q(l2[2], l2[3]), s(l2[0], l2[1]);
  const double den = r.cross(s);
  if (std::abs(den) < 1e-12) return p;
  const double t = (q - p).cross(s) / den;
  return p + t * r;
}

// Convex hull of points sorted by (y, x) (Andrew's monotone chain: down
// the rows, then back up; a vertex that does not turn is dropped, so no
// three are collinear), starting at the first point.
void hull_of_sorted(const std::vector<cv::Point>& pts, std::vector<cv::Point>& hull) {
  const std::size_t n = pts.size();
  if (n < 2) {
    hull = pts;
    return;
  }
  const auto turn = [](const cv::Point& o, const cv::Point& a, const cv::Point& b) {
    return static_cast<long long>(a.x - o.x) * (b.y - o.y) - static_cast<long long>(a.y - o.y) * (b.x - o.x);
  };
  hull.resize(2 * n);
  std::size_t k = 0;
  for (std::size_t i = 0; i < n; ++i) {
    while (k >= 2 && turn(hull[k - 2], hull[k - 1], pts[i]) <= 0) --k;
    hull[k++] = pts[i];
  }
  for (std::size_t i = n - 1, t = k + 1; i-- > 0;) {
    while (k >= t && turn(hull[k - 2], hull[k - 1], pts[i]) <= 0) --k;
    hull[k++] = pts[i];
  }
  hull.resize(k - 1);
}

}  // namespace

// Convex hull of a contour's pixels, as cv::convexHull gives it: the same
// vertices (no three collinear) in the same order, which quad_of's ties
// follow. Only each row's leftmost and rightmost pixel can be a vertex, and
// listed row after row they come sorted by (y, x), so Andrew's monotone
// chain runs over them without a sort. OpenCV turns the hull of a contour
// so that the vertices' places in its input run down to the first (or up
// from it, where the contour runs the other way); so does this, from the
// vertex the contour reaches first and which of its two neighbours it
// reaches next. Equal to cv::convexHull over every contour that passes no
// pixel twice (tested); where one does (a one-pixel spur), OpenCV's own
// order depends on which copy its sort keeps. cv::convexHull on the row
// extremes took 2.2 us a glyph on the head's clean frames (timed inside
// bench/tag_compare, 6,442 outlines of 155 points), this 0.9 us.
void hull_of(const std::vector<cv::Point>& contour, std::vector<cv::Point>& hull) {
  hull.clear();
  if (contour.empty()) return;
  int y0 = contour[0].y, y1 = contour[0].y;
  for (const auto& p : contour) {
    y0 = std::min(y0, p.y);
    y1 = std::max(y1, p.y);
  }
  thread_local std::vector<int> lo, hi, vertex;
  thread_local std::vector<cv::Point> pts;
  const std::size_t rows = static_cast<std::size_t>(y1 - y0 + 1);
  lo.assign(rows, std::numeric_limits<int>::max());
  hi.assign(rows, std::numeric_limits<int>::min());
  for (const auto& p : contour) {
    const auto r = static_cast<std::size_t>(p.y - y0);
    lo[r] = std::min(lo[r], p.x);
    hi[r] = std::max(hi[r], p.x);
  }
  pts.clear();
  for (std::size_t r = 0; r < rows; ++r) {
    if (lo[r] > hi[r]) continue;
    const int y = y0 + static_cast<int>(r);
    pts.emplace_back(lo[r], y);
    if (hi[r] != lo[r]) pts.emplace_back(hi[r], y);
  }
  hull_of_sorted(pts, hull);
  const std::size_t h = hull.size();
  std::size_t start = 0;
  if (h == 2) {
    // Two points (a contour on one line): the larger in (x, y) first, as OpenCV.
    if (hull[0].x < hull[1].x || (hull[0].x == hull[1].x && hull[0].y < hull[1].y)) start = 1;
  } else if (h >= 3) {
    // The vertex the contour reaches first, then which of its two
    // neighbours on the hull it reaches first (each vertex flagged in its
    // row: the left or the right extreme). Places falling towards the first
    // vertex: begin after it, at the highest.
    vertex.assign(2 * rows, -1);
    for (std::size_t i = 0; i < h; ++i) {
      const auto r = static_cast<std::size_t>(hull[i].y - y0);
      vertex[2 * r + (hull[i].x == lo[r] ? 0 : 1)] = static_cast<int>(i);
    }
    const auto vertex_at = [&](const cv::Point& p) {
      const auto r = static_cast<std::size_t>(p.y - y0);
      return p.x == lo[r] ? vertex[2 * r] : p.x == hi[r] ? vertex[2 * r + 1] : -1;
    };
    std::size_t at = 0;
    int first = -1;
    for (; at < contour.size() && first < 0; ++at) first = vertex_at(contour[at]);
    const auto f = static_cast<std::size_t>(first);
    const int after = static_cast<int>((f + 1) % h), before = static_cast<int>((f + h - 1) % h);
    int next = -1;
    for (; at < contour.size() && next != after && next != before; ++at) next = vertex_at(contour[at]);
    start = next == before ? (f + 1) % h : f;
  }
  std::rotate(hull.begin(), hull.begin() + static_cast<std::ptrdiff_t>(start), hull.end());
}

// cv::adaptiveThreshold(src, bin, 255, ADAPTIVE_THRESH_MEAN_C,
// THRESH_BINARY_INV, win, offset), the same pixels, from an integral image
// of the replicate-padded frame: 255 where src <= round(mean) - floor(offset),
// the mean over the win x win window. OpenCV's box filter and comparison
// pass took 0.25-0.45 ms of a 640 x 360 frame, this 0.10-0.17 ms (the two
// timed side by side); win is odd, so the window's area is and the mean is never
// half-way: round(sum / A) >= t exactly where 2 sum >= (2 t - 1) A.
// With `active` (contrast_blocks), each block row's pixels from its first
// active block to its last, and the integral over those spans' box only.
GUIDEPATH_AVX2_CLONES void mean_threshold_inv_padded(const cv::Mat& padded, const cv::Mat& src, cv::Mat& bin, int win, double offset, const cv::Mat* active,
                                                     int block) {
  CV_Assert(padded.rows == src.rows + win - 1 && padded.cols == src.cols + win - 1);
  const int W = src.cols, H = src.rows;
  CV_Assert(!active || (active->type() == CV_8UC1 && block >= 1 && active->rows == (H + block - 1) / block && active->cols == (W + block - 1) / block));
  bin.create(src.size(), CV_8UC1);
  // Each row's span: from its block row's first active block to its last
  // (every block between them thresholded too: on a noisy floor, with
  // active blocks scattered, a run for each cost more than the pixels
  // between them); the whole row where no mask is given.
  thread_local std::vector<int> span_x0, span_x1;
  const int block_rows = active ? active->rows : 1, rows_per = active ? block : H;
  if (active) {
    block_row_spans(*active, block, W, span_x0, span_x1);
  } else {
    span_x0.assign(1, 0);
    span_x1.assign(1, W);
  }
  int X0 = W, X1 = 0, Y0 = H, Y1 = 0;  // the spans' bounding box
  for (int b = 0; b < block_rows; ++b) {
    const int x0 = span_x0[static_cast<std::size_t>(b)], x1 = span_x1[static_cast<std::size_t>(b)];
    if (x0 < x1) {
      X0 = std::min(X0, x0);
      X1 = std::max(X1, x1);
      Y0 = std::min(Y0, b * rows_per);
      Y1 = std::max(Y1, std::min(H, (b + 1) * rows_per));
    }
  }
  // The integral of the padded frame over the box's windows only: output
  // pixel (x, y)'s window is the padded frame's rows y .. y + win - 1 and
  // columns x .. x + win - 1.
  thread_local cv::Mat integ;
  if (X0 < X1) cv::integral(padded(cv::Rect(X0, Y0, X1 - X0 + win - 1, Y1 - Y0 + win - 1)), integ, CV_32S);
  const int A = win * win, idelta = static_cast<int>(std::floor(offset));
  const int c0 = (2 * idelta - 1) * A, c1 = 2 * A;  // (2 t - 1) A = c0 + c1 s
  for (int y = 0; y < H; ++y) {
    unsigned char* __restrict b = bin.ptr<unsigned char>(y);
    const std::size_t br = static_cast<std::size_t>(y / rows_per);
    const int x0 = span_x0[br], x1 = span_x1[br];
    if (x0 >= x1) {
      std::memset(b, 0, static_cast<std::size_t>(W));
      continue;
    }
    std::memset(b, 0, static_cast<std::size_t>(x0));
    std::memset(b + x1, 0, static_cast<std::size_t>(W - x1));
    // Rows y and y + win of the integral bound the window of output row y
    // (restrict: the byte stores may not alias the sums, or the loop stays
    // scalar).
    const int* __restrict top = integ.ptr<int>(y - Y0) - X0;
    const int* __restrict bot = integ.ptr<int>(y - Y0 + win) - X0;
    const unsigned char* __restrict s = src.ptr<unsigned char>(y);
    for (int x = x0; x < x1; ++x) {
      const int sum2 = 2 * (bot[x + win] - bot[x] - top[x + win] + top[x]);
      b[x] = static_cast<unsigned char>(sum2 >= c0 + c1 * s[x] ? 255 : 0);
    }
  }
}

void block_row_spans(const cv::Mat& active, int block, int width, std::vector<int>& x0, std::vector<int>& x1) {
  x0.assign(static_cast<std::size_t>(active.rows), width);
  x1.assign(static_cast<std::size_t>(active.rows), 0);
  for (int b = 0; b < active.rows; ++b) {
    const unsigned char* a = active.ptr<unsigned char>(b);
    int k0 = 0, k1 = active.cols;
    while (k0 < k1 && !a[k0]) ++k0;
    while (k1 > k0 && !a[k1 - 1]) --k1;
    if (k0 < k1) {
      x0[static_cast<std::size_t>(b)] = k0 * block;
      x1[static_cast<std::size_t>(b)] = std::min(width, k1 * block);
    }
  }
}

// The blocks of `block` x `block` pixels (the last row and column of them
// cut by the image's edge) whose grey levels span min_contrast or more,
// each with its eight neighbours: 255 in `active`, one byte a block.
GUIDEPATH_AVX2_CLONES void contrast_blocks(const cv::Mat& img, int block, int min_contrast, cv::Mat& active) {
  CV_Assert(img.type() == CV_8UC1 && block >= 1);
  const int W = img.cols, H = img.rows, bw = (W + block - 1) / block, bh = (H + block - 1) / block;
  // found: a frame of one clear block all round, so that the neighbours
  // below are read without bounds checks.
  thread_local cv::Mat found;
  found.create(bh + 2, bw + 2, CV_8UC1);
  found.setTo(0);
  for (int b = 0; b < bh; ++b) {
    const int y0 = b * block, y1 = std::min(H, y0 + block);
    unsigned char* f = found.ptr<unsigned char>(b + 1) + 1;
    int k = 0, x = 0;
    if (block == 8) {
      // Four blocks a step, in vectors of 32 bytes: the columns' minima and
      // maxima down the block's rows, then in each 64-bit lane those of its
      // eight bytes folded into its lowest byte by three shifts. (Column
      // minima kept in arrays and reduced block by block took 11 us of a
      // 640 x 360 frame, this 2 us.)
      typedef unsigned char v32b __attribute__((vector_size(32)));
      typedef std::uint64_t v4q __attribute__((vector_size(32)));
      for (; x + 32 <= W; x += 32, k += 4) {
        v32b vl, vh;
        std::memcpy(&vl, img.ptr<unsigned char>(y0) + x, 32);
        vh = vl;
        for (int y = y0 + 1; y < y1; ++y) {
          v32b v;
          std::memcpy(&v, img.ptr<unsigned char>(y) + x, 32);
          vl = vl < v ? vl : v;
          vh = vh > v ? vh : v;
        }
        for (const int sh : {8, 16, 32}) {
          const v32b sl = reinterpret_cast<v32b>(reinterpret_cast<v4q>(vl) >> sh), shh = reinterpret_cast<v32b>(reinterpret_cast<v4q>(vh) >> sh);
          vl = vl < sl ? vl : sl;
          vh = vh > shh ? vh : shh;
        }
        const v4q range = (reinterpret_cast<v4q>(vh) & 0xff) - (reinterpret_cast<v4q>(vl) & 0xff);
        for (int j = 0; j < 4; ++j) f[k + j] = range[j] >= static_cast<std::uint64_t>(min_contrast);
      }
    }
    for (; k < bw; ++k) {  // the rest one block at a time
      int mn = 255, mx = 0;
      const int x1 = std::min(W, x + block);
      for (int y = y0; y < y1; ++y) {
        const unsigned char* r = img.ptr<unsigned char>(y);
        for (int i = x; i < x1; ++i) {
          mn = std::min(mn, static_cast<int>(r[i]));
          mx = std::max(mx, static_cast<int>(r[i]));
        }
      }
      f[k] = mx - mn >= min_contrast;
      x = x1;
    }
  }
  active.create(bh, bw, CV_8UC1);
  for (int b = 0; b < bh; ++b) {
    const unsigned char* __restrict u = found.ptr<unsigned char>(b) + 1;
    const unsigned char* __restrict m = found.ptr<unsigned char>(b + 1) + 1;
    const unsigned char* __restrict d = found.ptr<unsigned char>(b + 2) + 1;
    unsigned char* __restrict a = active.ptr<unsigned char>(b);
    for (int k = 0; k < bw; ++k)
      a[k] = static_cast<unsigned char>(-((u[k - 1] | u[k] | u[k + 1] | m[k - 1] | m[k] | m[k + 1] | d[k - 1] | d[k] | d[k + 1]) & 1));
  }
}

void mean_threshold_inv(const cv::Mat& src, cv::Mat& bin, int win, double offset, const cv::Mat* active, int block) {
  thread_local cv::Mat padded;
  const int r = win / 2;
  cv::copyMakeBorder(src, padded, r, r, r, r, cv::BORDER_REPLICATE);
  mean_threshold_inv_padded(padded, src, bin, win, offset, active, block);
}

// cv::resize(src, dst, Size(W / 2, H / 2), 0, 0, INTER_AREA) for even W
// and H, the same pixels ((a + b + c + d + 2) / 4 for each 2 x 2 block;
// tested equal): each output row from its two input rows read one after
// the other, in memory order. OpenCV's pass reads them side by side, which
// on a 1280 x 720 frame not in the core's cache (200 frames of random
// pixels read in turn, median, one thread) took 0.13 ms, this 0.03 ms (both
// 0.025 ms on a frame in cache). bench/tag_compare, whose frames are each
// new to the decoder: the head's clean frames 0.61-0.63 -> 0.54 ms a frame, the
// forward camera's 1.30 -> 1.21 ms.
GUIDEPATH_AVX2_CLONES void half_by_area(const cv::Mat& src, cv::Mat& dst) {
  const int w = src.cols / 2, h = src.rows / 2;
  dst.create(h, w, CV_8UC1);
  thread_local std::vector<std::uint16_t> pairs;
  pairs.resize(static_cast<std::size_t>(w));
  std::uint16_t* __restrict p = pairs.data();
  for (int y = 0; y < h; ++y) {
    const unsigned char* __restrict a = src.ptr<unsigned char>(2 * y);
    const unsigned char* __restrict b = src.ptr<unsigned char>(2 * y + 1);
    unsigned char* __restrict d = dst.ptr<unsigned char>(y);
    for (int x = 0; x < w; ++x) p[x] = static_cast<std::uint16_t>(a[2 * x] + a[2 * x + 1]);
    for (int x = 0; x < w; ++x) d[x] = static_cast<unsigned char>((p[x] + b[2 * x] + b[2 * x + 1] + 2) >> 2);
  }
}

void half_by_area_padded(const cv::Mat& src, cv::Mat& padded, int pad, cv::Mat& dst) {
  const int w = src.cols / 2, h = src.rows / 2, pw = w + 2 * pad;
  padded.create(h + 2 * pad, pw, CV_8UC1);
  dst = padded(cv::Rect(pad, pad, w, h));
  half_by_area(src, dst);  // into the view: create() keeps a view of its size
  // cv::BORDER_REPLICATE: each row's ends, then the first and last rows.
  for (int y = pad; y < pad + h; ++y) {
    unsigned char* r = padded.ptr<unsigned char>(y);
    std::memset(r, r[pad], static_cast<std::size_t>(pad));
    std::memset(r + pad + w, r[pad + w - 1], static_cast<std::size_t>(pad));
  }
  for (int y = 0; y < pad; ++y) {
    std::memcpy(padded.ptr<unsigned char>(y), padded.ptr<unsigned char>(pad), static_cast<std::size_t>(pw));
    std::memcpy(padded.ptr<unsigned char>(pad + h + y), padded.ptr<unsigned char>(pad + h - 1), static_cast<std::size_t>(pw));
  }
}

// The moments of the outline points near each side of a glyph's quad
// (side s from q[s], direction d[s], length len[s]): the points more than
// 1.5 px from both its ends along it and within 1.2 px of it across. Each
// point is tested against the four sides at once, in a vector of four
// doubles (one AVX2 register where the core has it, two SSE2 ones where
// not), and every sum is added to in the order one side at a time would
// (a point off a side adds zero), so the sums are the same to the last bit.
// One side after the other, with branches, it took 1.1-1.6 us of the 7 us
// a glyph of the head's clean frames cost, this 0.5 us (timed inside
// bench/tag_compare; docs/DECISIONS.md, 'The glyph's outline hull and side
// moments').
static GUIDEPATH_AVX2_CLONES void side_moments(const std::vector<cv::Point>& contour, const std::array<cv::Point2d, 4>& q, const std::array<cv::Point2d, 4>& d,
                                               const std::array<double, 4>& len, std::array<std::array<double, 6>, 4>& mom) {
  typedef double v4d __attribute__((vector_size(32)));
  typedef long long v4i __attribute__((vector_size(32)));
  const v4d qx = {q[0].x, q[1].x, q[2].x, q[3].x}, qy = {q[0].y, q[1].y, q[2].y, q[3].y};
  const v4d dx = {d[0].x, d[1].x, d[2].x, d[3].x}, dy = {d[0].y, d[1].y, d[2].y, d[3].y};
  const v4d hi = {len[0] - 1.5, len[1] - 1.5, len[2] - 1.5, len[3] - 1.5};
  const v4d lo = {1.5, 1.5, 1.5, 1.5}, near = {1.2, 1.2, 1.2, 1.2}, one = {1, 1, 1, 1};
  const v4i no_sign = {0x7fffffffffffffffLL, 0x7fffffffffffffffLL, 0x7fffffffffffffffLL, 0x7fffffffffffffffLL};
  v4d m0 = {}, m1 = {}, m2 = {}, m3 = {}, m4 = {}, m5 = {};
  for (const auto& p : contour) {
    const double px = p.x, py = p.y;
    const v4d vx = px - qx, vy = py - qy;
    const v4d along = vx * dx + vy * dy, across = dx * vy - dy * vx;
    const v4d across_abs = reinterpret_cast<v4d>(reinterpret_cast<v4i>(across) & no_sign);
    const v4i in = (along > lo) & (along < hi) & (across_abs < near);
    const v4d w = reinterpret_cast<v4d>(in & reinterpret_cast<v4i>(one));
    const v4d wx = w * vx, wy = w * vy;
    m0 += w;
    m1 += wx;
    m2 += wy;
    m3 += wx * vx;
    m4 += wy * vy;
    m5 += wx * vy;
  }
  for (int s = 0; s < 4; ++s) mom[s] = {m0[s], m1[s], m2[s], m3[s], m4[s], m5[s]};
}

// One row of a component's window: the grey levels summed over its ink
// (role 2) and its paper (role 1), and their counts. Apart from the
// lambda that calls it, with restrict pointers and the AVX2 clone, the
// loop is vectorised (in the lambda it stayed scalar: the counts' stores
// may alias the bytes for all the compiler knew).
GUIDEPATH_AVX2_CLONES void sum_by_role(const unsigned char* __restrict grey, const unsigned char* __restrict role, int n, long& sum_ink, int& n_ink,
                                       long& sum_paper, int& n_paper) {
  int si = 0, sp = 0, ki = 0, kp = 0;  // integer sums: a row holds at most a few hundred pixels
  for (int x = 0; x < n; ++x) {
    const int v = grey[x];
    const int is_ink = role[x] == 2, is_paper = role[x] == 1;
    si += is_ink * v;
    ki += is_ink;
    sp += is_paper * v;
    kp += is_paper;
  }
  sum_ink += si;
  n_ink += ki;
  sum_paper += sp;
  n_paper += kp;
}

// One row of a component's roles from its label row: 2 where the label
// cell is the component's, 1 where it is background (or the paper around
// a split region's part, labelled paper_label), 0 where another
// component's; each cell's role written S times. Apart from the lambda
// that calls it, with restrict pointers: there each byte stored reloaded
// the row's pointer (a fifth of the reading's own time on a downward
// head's frame).
static void role_row(const int* __restrict labels, const unsigned char* __restrict bin, unsigned char* __restrict role, int cells, int S, int label, int paper_label) {
  if (S == 2) {
    for (int x = 0; x < cells; ++x) {
      const unsigned char part = !bin[x] || labels[x] == paper_label ? 1 : labels[x] == label ? 2 : 0;
      role[2 * x] = role[2 * x + 1] = part;
    }
    return;
  }
  for (int x = 0; x < cells; ++x) {
    const unsigned char part = !bin[x] || labels[x] == paper_label ? 1 : labels[x] == label ? 2 : 0;
    for (int k = 0; k < S; ++k) role[x * S + k] = part;
  }
}

// One row of a component's mask: 255 where the grey level is below `below`
// and the role is not another component's (0), else 0; the count set.
GUIDEPATH_AVX2_CLONES int mask_below(const unsigned char* __restrict grey, const unsigned char* __restrict role, unsigned char* __restrict mask, int n,
                                     int below) {
  int set = 0;
  for (int x = 0; x < n; ++x) {
    const unsigned char on = static_cast<unsigned char>((grey[x] < below) & (role[x] != 0));
    mask[x] = static_cast<unsigned char>(-on);
    set += on;
  }
  return set;
}

// The outer border of the 8-connected blob whose first pixel in raster
// order is p0 (so its west, north-west, north and north-east neighbours are
// clear), by Suzuki and Abe's border following (1985, steps 3.1-3.5), the
// algorithm of cv::findContours: the same pixels in the same order, offset
// by `at`. findContours on a glyph's small mask cost a tenth of a downward
// head's frame in its setup (a padded copy, memory storage); this follows
// one border and allocates nothing.
void outer_border(const cv::Mat& mask_in, cv::Point p0, cv::Point at, std::vector<cv::Point>& out) {
  // The neighbours are read without bounds checks, through a clear
  // one-pixel frame around the mask: detect_glyphs' masks are views into a
  // buffer that has one (checked here: a few hundred bytes); any other is
  // copied into one (the checks were a quarter of this function's time on
  // a downward head's frame).
  cv::Size whole;
  cv::Point ofs;
  mask_in.locateROI(whole, ofs);
  bool framed = ofs.x >= 1 && ofs.y >= 1 && ofs.x + mask_in.cols < whole.width && ofs.y + mask_in.rows < whole.height && mask_in.type() == CV_8UC1;
  if (framed) {
    const std::ptrdiff_t st = static_cast<std::ptrdiff_t>(mask_in.step);
    const unsigned char* top = mask_in.data - st - 1;
    const unsigned char* bottom = mask_in.data + mask_in.rows * st - 1;
    for (int x = 0; x < mask_in.cols + 2 && framed; ++x) framed = top[x] == 0 && bottom[x] == 0;
    for (int y = 0; y < mask_in.rows && framed; ++y) framed = mask_in.data[y * st - 1] == 0 && mask_in.data[y * st + mask_in.cols] == 0;
  }
  thread_local cv::Mat framed_copy;
  cv::Mat mask = mask_in;
  if (!framed) {
    cv::copyMakeBorder(mask_in, framed_copy, 1, 1, 1, 1, cv::BORDER_CONSTANT | cv::BORDER_ISOLATED, cv::Scalar(0));  // isolated: not the parent's pixels
    mask = framed_copy(cv::Rect(1, 1, mask_in.cols, mask_in.rows));
  }
  // Neighbour k, counterclockwise on the screen (y down) as k grows: E, NE, N, NW, W, SW, S, SE.
  static constexpr int dx[8] = {1, 1, 0, -1, -1, -1, 0, 1}, dy[8] = {0, -1, -1, -1, 0, 1, 1, 1};
  const std::ptrdiff_t step = static_cast<std::ptrdiff_t>(mask.step);
  std::ptrdiff_t off[8];
  for (int k = 0; k < 8; ++k) off[k] = dy[k] * step + dx[k];
  out.clear();
  // 3.1: clockwise around p0 from its west neighbour, the first set pixel: the border's last.
  const unsigned char* const q0 = mask.data + p0.y * step + p0.x;
  int k1 = -1;
  for (int i = 0; i < 8; ++i) {
    const int k = (4 - i + 8) % 8;
    if (q0[off[k]] != 0) {
      k1 = k;
      break;
    }
  }
  out.push_back(p0 + at);
  if (k1 < 0) return;  // a single pixel
  const cv::Point p1(p0.x + dx[k1], p0.y + dy[k1]);
  // 3.3-3.5: counterclockwise around the current pixel, from the one after
  // the previous, until back at p0 coming from p1.
  cv::Point cur = p0;
  const unsigned char* q = q0;
  int back = k1;  // direction from cur to the previous pixel
  for (bool first = true;; first = false) {
    int k = back;
    for (int i = 0; i < 8; ++i) {
      k = (k + 1) & 7;
      if (q[off[k]] != 0) break;
    }
    const cv::Point next(cur.x + dx[k], cur.y + dy[k]);
    if (!first) out.push_back(cur + at);
    if (next == p0 && cur == p1) return;
    back = (k + 4) & 7;
    cur = next;
    q += off[k];
  }
}

// 8-connected components of a binary image from its runs: each row's runs of
// set pixels (clear pixels skipped 32, then 8 a step), runs joined to
// the touching runs of the row above by union-find, each component's box
// and area summed over its runs. Labels are numbered as
// cv::connectedComponents numbers them (its 2 x 2 block scan, Spaghetti or
// BBDT: by each component's first block in that scan; tested against it),
// and written only where `bin` is set. bench_decode BM_LabelComponents (a
// forward moderate view's threshold, 485 components): 85 us, against 172 us
// for cv::connectedComponents' labels alone, which our statistics pass then
// read again.
int label_components(const cv::Mat& bin, cv::Mat& labels, std::vector<ComponentBox>& boxes) {
  CV_Assert(bin.type() == CV_8UC1);
  const int W = bin.cols, H = bin.rows;
  labels.create(H, W, CV_32S);
  struct Run {
    int y, x0, x1;  // [x0, x1)
  };
  thread_local std::vector<Run> runs;
  thread_local std::vector<int> parent, row_start, key_of, label_of, touching;
  runs.clear();
  row_start.assign(static_cast<std::size_t>(H) + 1, 0);
  for (int y = 0; y < H; ++y) {
    row_start[static_cast<std::size_t>(y)] = static_cast<int>(runs.size());
    const unsigned char* r = bin.ptr<unsigned char>(y);
    // Eight pixels a step: past clear words, to the first set byte of a
    // word (its lowest-addressed: x86 is little-endian), and through words
    // of 255 to the first byte that is not; bytes one at a time at the row's
    // end and where a set byte is not 255.
    int x = 0;
    while (x < W) {
      while (x + 32 <= W) {  // past 32 clear pixels at a time, then 8
        std::uint64_t w0, w1, w2, w3;  // four loads (an array went through the stack)
        std::memcpy(&w0, r + x, 8);
        std::memcpy(&w1, r + x + 8, 8);
        std::memcpy(&w2, r + x + 16, 8);
        std::memcpy(&w3, r + x + 24, 8);
        if ((w0 | w1 | w2 | w3) != 0) break;
        x += 32;
      }
      while (x + 8 <= W) {
        std::uint64_t w;
        std::memcpy(&w, r + x, 8);
        if (w != 0) {
          x += std::countr_zero(w) / 8;
          break;
        }
        x += 8;
      }
      while (x < W && r[x] == 0) ++x;
      if (x >= W) break;
      const int x0 = x;
      while (x + 8 <= W) {
        std::uint64_t w;
        std::memcpy(&w, r + x, 8);
        if (~w != 0) {
          x += std::countr_zero(~w) / 8;
          break;
        }
        x += 8;
      }
      while (x < W && r[x] != 0) ++x;
      runs.push_back({y, x0, x});
    }
  }
  row_start[static_cast<std::size_t>(H)] = static_cast<int>(runs.size());
  const std::size_t R = runs.size();
  parent.resize(R);
  touching.assign(R, 0);
  for (std::size_t i = 0; i < R; ++i) parent[i] = static_cast<int>(i);
  auto find = [&](int i) {
    while (parent[static_cast<std::size_t>(i)] != i) {
      parent[static_cast<std::size_t>(i)] = parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(i)])];
      i = parent[static_cast<std::size_t>(i)];
    }
    return i;
  };
  for (int y = 1; y < H; ++y) {
    int j = row_start[static_cast<std::size_t>(y - 1)];
    const int j_end = row_start[static_cast<std::size_t>(y)];
    for (int i = row_start[static_cast<std::size_t>(y)]; i < row_start[static_cast<std::size_t>(y) + 1]; ++i) {
      const Run& c = runs[static_cast<std::size_t>(i)];
      // Runs above touch (8-connected) when they reach column x0 - 1 .. x1.
      while (j < j_end && runs[static_cast<std::size_t>(j)].x1 < c.x0) ++j;
      int ri = i;  // the root of run i's set
      for (int k = j; k < j_end && runs[static_cast<std::size_t>(k)].x0 <= c.x1; ++k) {
        ++touching[static_cast<std::size_t>(i)];
        const int rk = find(k);
        if (rk == ri) continue;
        parent[static_cast<std::size_t>(std::max(ri, rk))] = std::min(ri, rk);
        ri = std::min(ri, rk);
      }
    }
  }
  // Every run to its root: parents precede their runs, so one pass in order.
  for (std::size_t i = 0; i < R; ++i) parent[i] = parent[static_cast<std::size_t>(parent[i])];
  // Each component's first 2 x 2 block, (y / 2, x / 2) in scan order.
  key_of.assign(R, std::numeric_limits<int>::max());
  const int bw = (W + 1) / 2;
  for (std::size_t i = 0; i < R; ++i) {
    const int root = parent[i];
    const int key = runs[i].y / 2 * bw + runs[i].x0 / 2;
    key_of[static_cast<std::size_t>(root)] = std::min(key_of[static_cast<std::size_t>(root)], key);
  }
  thread_local std::vector<std::pair<int, int>> roots;  // (key, root)
  roots.clear();
  for (std::size_t i = 0; i < R; ++i)
    if (parent[i] == static_cast<int>(i)) roots.emplace_back(key_of[i], static_cast<int>(i));
  std::sort(roots.begin(), roots.end());
  label_of.assign(R, 0);
  for (std::size_t k = 0; k < roots.size(); ++k) label_of[static_cast<std::size_t>(roots[k].second)] = static_cast<int>(k) + 1;
  boxes.assign(roots.size() + 1, ComponentBox{W, H, -1, -1, 0, 0, 1});
  boxes[0] = ComponentBox{0, 0, -1, -1, 0, 0, 1};  // the background: not summed
  // A root is its component's first run in raster order (unions keep the lower index).
  for (const auto& [key, root] : roots) boxes[static_cast<std::size_t>(label_of[static_cast<std::size_t>(root)])].first_x = runs[static_cast<std::size_t>(root)].x0;
  for (std::size_t i = 0; i < R; ++i) {
    const Run& run = runs[i];
    const int l = label_of[static_cast<std::size_t>(parent[i])];
    ComponentBox& b = boxes[static_cast<std::size_t>(l)];
    b.left = std::min(b.left, run.x0);
    b.right = std::max(b.right, run.x1 - 1);
    b.top = std::min(b.top, run.y);
    b.bottom = std::max(b.bottom, run.y);
    b.area += run.x1 - run.x0;
    // Holes: the run graph's independent cycles, edges - runs + 1 (each
    // cycle closes a 4-connected hole: the runs above and below it cover
    // its columns).
    b.holes += touching[i] - 1;
    std::fill(labels.ptr<int>(run.y) + run.x0, labels.ptr<int>(run.y) + run.x1, l);
  }
  return static_cast<int>(roots.size()) + 1;
}

cv::Matx33d square_to_quad(const std::array<cv::Point2d, 4>& q, double side) {
  const double x0 = q[0].x, y0 = q[0].y, x1 = q[1].x, y1 = q[1].y, x2 = q[2].x, y2 = q[2].y, x3 = q[3].x, y3 = q[3].y;
  const double dx1 = x1 - x2, dx2 = x3 - x2, dx3 = x0 - x1 + x2 - x3;
  const double dy1 = y1 - y2, dy2 = y3 - y2, dy3 = y0 - y1 + y2 - y3;
  double g = 0, h = 0;
  const double den = dx1 * dy2 - dx2 * dy1;
  if ((dx3 != 0 || dy3 != 0) && std::abs(den) > 1e-12) {
    g = (dx3 * dy2 - dx2 * dy3) / den;
    h = (dx1 * dy3 - dx3 * dy1) / den;
  }
  const double k = 1 / side;
  return cv::Matx33d((x1 - x0 + g * x1) * k, (x3 - x0 + h * x3) * k, x0, (y1 - y0 + g * y1) * k, (y3 - y0 + h * y3) * k, y0, g * k, h * k, 1);
}

RotatedTemplates::RotatedTemplates(const GlyphTemplate& tmpl) : modules(tmpl.modules) {
  const int M = modules;
  if (M > 8) return;
  for (int bit = 0; bit < 2; ++bit)
    for (int rot = 0; rot < 4; ++rot)
      for (int r = 0; r < M; ++r)
        for (int cc = 0; cc < M; ++cc) {
          int tr = r, tc = cc;  // (r, cc) turned back `rot` quarter turns
          for (int t = 0; t < rot; ++t) {
            const int nr = tc, nc = M - 1 - tr;
            tr = nr;
            tc = nc;
          }
          cells[static_cast<std::size_t>(bit * 4 + rot)][static_cast<std::size_t>(r * M + cc)] = tmpl.inked(bit, tr, tc) ? 1.0 : 0.0;
        }
}

// Ink and paper from the samples alone (no levels around the component
// yet): E and H have eight paper modules or more, so the five darkest and
// the five brightest of 25 are each one kind.
double coarse_mismatch(const cv::Mat& bin, const cv::Mat& labels, int label, const ComponentBox& box, int S, const cv::Mat& grey,
                       const RotatedTemplates& rotated) {
  // The hull of each row's leftmost and rightmost pixel (hull_of_sorted:
  // they come sorted by row, then column). Following the outer border
  // and cv::convexHull instead cost twice the rest of this test.
  thread_local std::vector<cv::Point> pts, hull;
  pts.clear();
  for (int y = box.top; y <= box.bottom; ++y) {
    const int* lr = labels.ptr<int>(y);
    const unsigned char* br = bin.ptr<unsigned char>(y);
    int a = box.left, b = box.right;
    while (a <= b && !(br[a] && lr[a] == label)) ++a;
    if (a > b) continue;
    while (!(br[b] && lr[b] == label)) --b;
    pts.emplace_back(a, y);
    if (b != a) pts.emplace_back(b, y);
  }
  if (pts.size() < 4) return 1;
  hull_of_sorted(pts, hull);
  std::array<cv::Point2d, 4> q;
  if (!quad_of(hull, q)) return 1;
  cv::Point2d c(0, 0);
  for (auto& p : q) {
    p = p * S + cv::Point2d(0.5 * (S - 1), 0.5 * (S - 1));
    c += 0.25 * p;
  }
  for (auto& p : q) {
    const cv::Point2d d = p - c;
    const double len = std::hypot(d.x, d.y);
    if (len > 0) p += d * (0.5 * S / len);
  }
  const int M = rotated.modules;
  if (M > 8) return 0;  // no coarse test for templates beyond 8 x 8 modules
  const cv::Matx33d Hq = square_to_quad(q, M);
  const int cells = M * M, few = std::min(5, cells / 2);
  double v[64], sorted[64];  // the samples, row by row
  for (int r = 0; r < M; ++r)
    for (int cc = 0; cc < M; ++cc) {
      const cv::Vec3d p = Hq * cv::Vec3d(cc + 0.5, r + 0.5, 1);
      const double x = p[0] / p[2], y = p[1] / p[2];
      if (!(std::abs(x) < 1e6 && std::abs(y) < 1e6)) return 1;
      const double g = sample_bilinear(grey, x, y);
      if (g < 0) return 1;
      v[r * M + cc] = sorted[r * M + cc] = g;
    }
  std::sort(sorted, sorted + cells);
  double ink = 0, paper = 0;
  for (int i = 0; i < few; ++i) {
    ink += sorted[i] / few;
    paper += sorted[cells - 1 - i] / few;
  }
  if (paper - ink < 15) return 1;
  for (int i = 0; i < cells; ++i) v[i] = std::clamp((paper - v[i]) / (paper - ink), 0.0, 1.0);
  // The four rotations of the grid against each template (the set of
  // rotations is the same whichever way the corners were assigned).
  double best = cells;
  for (const auto& T : rotated.cells) {
    double score = 0;
    for (int i = 0; i < cells; ++i) score += std::abs(v[i] - T[static_cast<std::size_t>(i)]);
    best = std::min(best, score);
  }
  return best / cells;
}

// A component that is no glyph may be a tape darker than the floor around
// it (a white floor; a dark tape on a black one, seen inverted): its paper
// falls below the local mean with its glyphs, and the code band thresholds
// as one dark region. Such a region holds two grey levels far apart, ink and
// paper, where an occluder, a shadow or one glyph's ink holds one (and its
// blurred rim). Otsu's level over the region's own pixels (the split that
// maximises the between-class variance) separates them: where the two
// classes' means are at least split_min_contrast apart and each holds a
// twentieth of the pixels, its dark parts become components of their own,
// appended to `boxes` (their region in `region_of`) with their labels
// written into `labels`, and its brighter pixels are labelled -c: the paper
// around those parts, background to them alone (to every other component
// they stay another component's pixels, as before). Measured on views drawn
// from the SPEC alone with the floor brighter than the tape
// (docs/DECISIONS.md).
namespace {

void split_region(const cv::Mat& det, const cv::Mat& bin, cv::Mat& labels, std::vector<ComponentBox>& boxes, std::vector<int>& region_of, int c,
                  const DecodeOptions& o) {
  const ComponentBox box = boxes[static_cast<std::size_t>(c)];
  if (box.area < o.split_min_area) return;
  std::array<int, 256> hist{};
  for (int y = box.top; y <= box.bottom; ++y) {
    const int* lr = labels.ptr<int>(y);
    const unsigned char* br = bin.ptr<unsigned char>(y);
    const unsigned char* dr = det.ptr<unsigned char>(y);
    for (int x = box.left; x <= box.right; ++x)
      if (br[x] && lr[x] == c) ++hist[dr[x]];
  }
  double total = 0, sum = 0;
  for (int v = 0; v < 256; ++v) {
    total += hist[static_cast<std::size_t>(v)];
    sum += static_cast<double>(v) * hist[static_cast<std::size_t>(v)];
  }
  double w0 = 0, s0 = 0, best = -1;
  int level = -1;
  double m0 = 0, m1 = 0, best_w0 = 0;
  for (int v = 0; v < 255; ++v) {  // dark class: grey levels 0..v
    w0 += hist[static_cast<std::size_t>(v)];
    s0 += static_cast<double>(v) * hist[static_cast<std::size_t>(v)];
    const double w1 = total - w0;
    if (w0 == 0 || w1 == 0) continue;
    const double a = s0 / w0, b = (sum - s0) / w1, between = w0 * w1 * (b - a) * (b - a);
    if (between > best) {
      best = between;
      level = v;
      m0 = a;
      m1 = b;
      best_w0 = w0;
    }
  }
  if (level < 0 || m1 - m0 < o.split_min_contrast || best_w0 < 0.05 * total || total - best_w0 < 0.05 * total) return;
  const int bw = box.right - box.left + 1, bh = box.bottom - box.top + 1;
  thread_local cv::Mat dark, dark_labels;
  thread_local std::vector<ComponentBox> parts;
  dark.create(bh, bw, CV_8UC1);
  dark.setTo(0);
  for (int y = box.top; y <= box.bottom; ++y) {
    int* lw = labels.ptr<int>(y);
    const unsigned char* br = bin.ptr<unsigned char>(y);
    const unsigned char* dr = det.ptr<unsigned char>(y);
    unsigned char* kr = dark.ptr<unsigned char>(y - box.top);
    for (int x = box.left; x <= box.right; ++x) {
      if (!br[x] || lw[x] != c) continue;
      if (dr[x] <= level) kr[x - box.left] = 255;
      else lw[x] = -c;
    }
  }
  const int np = label_components(dark, dark_labels, parts);
  const int base = static_cast<int>(boxes.size()) - 1;  // part k becomes label base + k
  for (int k = 1; k < np; ++k) {
    ComponentBox p = parts[static_cast<std::size_t>(k)];
    p.left += box.left;
    p.right += box.left;
    p.top += box.top;
    p.bottom += box.top;
    p.first_x += box.left;
    boxes.push_back(p);
    region_of.push_back(c);
  }
  for (int y = 0; y < bh; ++y) {
    const unsigned char* kr = dark.ptr<unsigned char>(y);
    const int* dl = dark_labels.ptr<int>(y);
    int* lr = labels.ptr<int>(y + box.top) + box.left;
    for (int x = 0; x < bw; ++x)
      if (kr[x]) lr[x] = base + dl[x];
  }
}

}  // namespace

std::vector<GlyphRead> detect_glyphs(const cv::Mat& grey, const GlyphTemplate& tmpl, const DecodeOptions& o, int min_glyphs, DetectSeen* seen) {
  std::vector<GlyphRead> out;
  const int W = grey.cols, H = grey.rows;
  // Components are found at 1/S resolution (S = 2 for frames of 1280x720
  // and more: the threshold and the labelling cost a quarter, and averaging
  // 2x2 pixels removes most noise specks), corners and modules at full
  // resolution. Glyphs too small for that are left to the chain fill, or,
  // in a frame short of glyphs, found again at full resolution (below).
  const bool auto_scale = o.detect_scale <= 0;
  int S = auto_scale ? (static_cast<long>(W) * H >= 1280L * 700 ? 2 : 1) : o.detect_scale;
  // Per-thread buffers, reused from frame to frame (fresh megabytes cost a
  // page fault per 4 KiB).
  thread_local cv::Mat small, small_padded, bin, labels, active;
  const cv::Mat* det_p = &grey;
  int Ws = W, Hgt = H, win = 0;
  int padded_by = -1;  // small is the middle of small_padded, padded by this
  const auto set_scale = [&](int scale) {
    S = scale;
    win = std::max(15, (std::min(W, H) / 10) | 1) / S | 1;
    padded_by = -1;
    if (S == 2 && W % 2 == 0 && H % 2 == 0) {
      // Written into the threshold's padded frame (which a copy of it cost
      // 0.02 ms of a 1280 x 720 frame); the smaller retry window reads the
      // inner part of the same padding.
      half_by_area_padded(grey, small_padded, win / 2, small);
      padded_by = win / 2;
    } else if (S > 1) {
      cv::resize(grey, small, cv::Size(W / S, H / S), 0, 0, cv::INTER_AREA);
    }
    det_p = S > 1 ? &small : &grey;
    Ws = det_p->cols;
    Hgt = det_p->rows;
    // Where the frame is flat (a bare floor, the tape's paper away from its
    // glyphs) no component can be a glyph: a row through a glyph crosses
    // its outline at both ends, edges between ink and paper, so each block
    // row's span from its first block with contrast to its last (the
    // threshold's, mean_threshold_inv_padded) holds all of the glyph's
    // pixels in that row. The rest is left unthresholded.
    if (o.flat_block_contrast > 0) contrast_blocks(*det_p, o.flat_block_px, o.flat_block_contrast, active);
  };
  set_scale(S);
  thread_local std::vector<ComponentBox> boxes;
  // The region each component was split from (split_region; 0: none).
  thread_local std::vector<int> region_of;
  const int M = tmpl.modules;
  // Confidence is the score gap as a fraction of the modules where E and H
  // differ (8 of 25 for eh5): 1 when every one of them is read cleanly.
  int differ = 0;
  for (int r = 0; r < M; ++r)
    for (int cc = 0; cc < M; ++cc) differ += tmpl.inked(0, r, cc) != tmpl.inked(1, r, cc);
  const RotatedTemplates rotated(tmpl);  // for the coarse test
  auto read_component = [&](const int c) -> bool {
    // Box and area in full-resolution pixels.
    const ComponentBox& box = boxes[static_cast<std::size_t>(c)];
    // The paper around a part of a split region is that region's brighter
    // pixels, labelled minus its label (no label is 0 where bin is set).
    const int paper_label = -region_of[static_cast<std::size_t>(c)];
    const int area = box.area * S * S;
    const int bw = (box.right - box.left + 1) * S, bh = (box.bottom - box.top + 1) * S;
    const int bx = box.left * S, by = box.top * S;
    if (area < 20 || bw < 6 || bh < 6 || bw > W / 2 || bh > H / 2) return false;
    const double fill = static_cast<double>(area) / (bw * bh);
    if (fill < 0.2 || fill > 0.95) return false;
    // A glyph is simply connected: at the local threshold noise in its ink
    // leaves a few holes at most (of 24,100 components read as glyphs on
    // 100 frames a suite, 98.9 % had none and all but seven at most 4; the
    // seven, of 2,500-96,000 px^2, had 12-193). Clutter and noisy dark
    // regions threshold to sponges of tens to hundreds of holes, and
    // reading such large components was most of a forward moderate view's
    // time. Dropping those over max_component_holes on 300 frames a suite
    // left every read rate as it was and took 10 confident glyph reads, 6
    // of them misread (of 8 misreads in 80,900).
    if (box.holes > o.max_component_holes) return false;
    // E inks 17 modules of 25, H 13: a glyph of m px a module has about 15 m^2 px of ink.
    if (o.coarse_reject > 0 && area >= 15 * o.coarse_min_module_px * o.coarse_min_module_px &&
        coarse_mismatch(bin, labels, c, box, S, grey, rotated) > o.coarse_reject)
      return false;
    // Ink and paper levels around this component; re-threshold at 50 %.
    const int pad = std::max(2, std::max(bw, bh) / 6);
    cv::Rect roi = cv::Rect(bx - pad, by - pad, bw + 2 * pad, bh + 2 * pad) & cv::Rect(0, 0, W, H);
    if (S > 1) {
      // Whole label cells only (each pixel reads its cell's label below).
      roi = cv::Rect(roi.x / S * S, roi.y / S * S, (roi.x + roi.width + S - 1) / S * S - roi.x / S * S,
                     (roi.y + roi.height + S - 1) / S * S - roi.y / S * S) &
            cv::Rect(0, 0, Ws * S, Hgt * S);
      if (roi.area() == 0) return false;
    }
    // Each label cell's part (2 ours, 1 background, 0 another component's),
    // once per cell, a row of them per label row (its S pixel rows share
    // it); the ink and paper levels summed over the pixels (a label lookup
    // per pixel and the branches on it were a fifth of a downward head's
    // frame).
    const int cx0 = roi.x / S, cy0 = roi.y / S, cw = roi.width / S, ch = roi.height / S;  // roi is whole cells
    thread_local cv::Mat role;
    role.create(ch, roi.width, CV_8UC1);
    const cv::Mat g = grey(roi);
    long sum_ink = 0, sum_paper = 0;
    int ni = 0, np = 0;
    for (int ys = 0; ys < ch; ++ys) {
      // Labels are valid where the binary image is set.
      const int* lr = labels.ptr<int>(cy0 + ys) + cx0;
      const unsigned char* br = bin.ptr<unsigned char>(cy0 + ys) + cx0;
      unsigned char* rr = role.ptr<unsigned char>(ys);
      role_row(lr, br, rr, cw, S, c, paper_label);
      for (int k = 0; k < S; ++k) sum_by_role(g.ptr<unsigned char>(ys * S + k), rr, roi.width, sum_ink, ni, sum_paper, np);
    }
    if (ni == 0 || np == 0) return false;
    const double ink = static_cast<double>(sum_ink) / ni, paper = static_cast<double>(sum_paper) / np;
    if (paper - ink < 15) return false;
    const double mid = 0.5 * (ink + paper);
    // Below the midpoint (for a grey level v, v < mid is v < ceil(mid)) and
    // ours or background, in one branch-free pass per row.
    const int below = static_cast<int>(std::ceil(mid));
    // A view into a buffer one pixel larger all round, that frame clear
    // (outer_border reads neighbours without bounds checks), grown only,
    // never reallocated per component.
    thread_local cv::Mat mask_buffer;
    if (mask_buffer.rows < roi.height + 2 || mask_buffer.cols < roi.width + 2)
      mask_buffer.create(std::max(mask_buffer.rows, roi.height + 2), std::max(mask_buffer.cols, roi.width + 2), CV_8UC1);
    cv::Mat mask = mask_buffer(cv::Rect(1, 1, roi.width, roi.height));
    std::memset(mask_buffer.ptr<unsigned char>(0), 0, static_cast<std::size_t>(roi.width) + 2);
    std::memset(mask_buffer.ptr<unsigned char>(roi.height + 1), 0, static_cast<std::size_t>(roi.width) + 2);
    for (int y = 1; y <= roi.height; ++y) {
      mask_buffer.ptr<unsigned char>(y)[0] = 0;
      mask_buffer.ptr<unsigned char>(y)[roi.width + 1] = 0;
    }
    cv::Point mask_first(-1, -1);  // the first set pixel in raster order
    int mask_pixels = 0;
    for (int y = 0; y < roi.height; ++y) {
      const unsigned char* rr = role.ptr<unsigned char>(y / S);
      const unsigned char* gr = g.ptr<unsigned char>(y);
      unsigned char* mr = mask.ptr<unsigned char>(y);
      const int row_set = mask_below(gr, rr, mr, roi.width, below);
      if (row_set && mask_first.x < 0)
        for (int x = 0; x < roi.width; ++x)
          if (mr[x]) {
            mask_first = cv::Point(x, y);
            break;
          }
      mask_pixels += row_set;
    }
    // Keep the part connected to our component: the largest blob's outer
    // border (by the area it encloses, as cv::contourArea gives it). The
    // first blob in raster order is that one when it encloses at least half
    // the mask's pixels (a blob's border encloses less area than it has
    // pixels, but for holes, which a glyph has none of). Otherwise the
    // mask's blobs (label_components), their borders followed from the
    // most pixels down until no blob left has more pixels than the largest
    // area found (cv::findContours on clutter's masks was a sixth of a
    // forward camera's moderate frame).
    thread_local std::vector<cv::Point> first_border, border, best_border;
    const std::vector<cv::Point>* contour_p = nullptr;
    if (mask_first.x >= 0) {
      outer_border(mask, mask_first, roi.tl(), first_border);
      if (std::abs(twice_area(first_border)) >= mask_pixels) contour_p = &first_border;
    }
    if (!contour_p) {
      thread_local cv::Mat mask_labels;
      thread_local std::vector<ComponentBox> blobs;
      thread_local std::vector<std::pair<int, int>> by_size;  // (-pixels, label)
      const int nb = label_components(mask, mask_labels, blobs);
      by_size.clear();
      for (int b = 1; b < nb; ++b) by_size.emplace_back(-blobs[static_cast<std::size_t>(b)].area, b);
      std::sort(by_size.begin(), by_size.end());
      double best_area = -1;
      for (const auto& [neg_pixels, b] : by_size) {
        if (-neg_pixels <= best_area) break;
        const ComponentBox& blob = blobs[static_cast<std::size_t>(b)];
        outer_border(mask, cv::Point(blob.first_x, blob.top), roi.tl(), border);
        const double a = 0.5 * std::abs(twice_area(border));
        if (a > best_area) {
          best_area = a;
          std::swap(best_border, border);
        }
      }
      if (best_area < 0) return false;
      contour_p = &best_border;
    }
    const auto& contour = *contour_p;
    thread_local std::vector<cv::Point> hull;
    hull_of(contour, hull);
    std::array<cv::Point2d, 4> q;
    if (!quad_of(hull, q)) return false;
    // Refine each side by a line fit through the contour points near it
    // (pixel centres of the boundary sit half a pixel inside the 50 % edge):
    // the total least squares line (cv::fitLine's DIST_L2, the same formula)
    // from moments gathered for all four sides in one pass over the contour
    // (four passes and cv::fitLine were a sixth of a downward head's frame).
    // Side s runs from q[s] to q[s + 1].
    std::array<cv::Point2d, 4> side_d;
    std::array<double, 4> side_len;
    std::array<std::array<double, 6>, 4> mom;  // n, sx, sy, sxx, syy, sxy about q[s]
    for (int s = 0; s < 4; ++s) {
      side_len[s] = cv::norm(q[(s + 1) % 4] - q[s]);
      side_d[s] = (q[(s + 1) % 4] - q[s]) / side_len[s];
    }
    side_moments(contour, q, side_d, side_len, mom);
    std::array<cv::Vec4f, 4> lines;
    for (int s = 0; s < 4; ++s) {
      const cv::Point2d a = q[s], d = side_d[s];
      const auto& m = mom[s];
      if (m[0] >= 4) {
        const double mx = m[1] / m[0], my = m[2] / m[0];
        const double dx2 = m[3] / m[0] - mx * mx, dy2 = m[4] / m[0] - my * my, dxy = m[5] / m[0] - mx * my;
        const double t = std::atan2(2 * dxy, dx2 - dy2) / 2;
        lines[s] = cv::Vec4f(static_cast<float>(std::cos(t)), static_cast<float>(std::sin(t)), static_cast<float>(a.x + mx), static_cast<float>(a.y + my));
      } else {
        // Too few boundary points on this side (E's open side, H's top and
        // bottom at small sizes): the hull edge itself.
        lines[s] = cv::Vec4f(static_cast<float>(d.x), static_cast<float>(d.y), static_cast<float>(a.x), static_cast<float>(a.y));
      }
      // Move the line outwards by half a pixel (outside = left of a->b in image coordinates).
      const cv::Point2d normal(d.y, -d.x);
      lines[s][2] += static_cast<float>(0.5 * normal.x);
      lines[s][3] += static_cast<float>(0.5 * normal.y);
    }
    std::array<cv::Point2d, 4> corners;
    for (int s = 0; s < 4; ++s) corners[s] = intersect(lines[(s + 3) % 4], lines[s]);
    // Sample the module grid through the homography and score it against E
    // and H for each of the four corner assignments. Assignment rot maps the
    // square through T^rot first, T(x, y) = (M - y, x) (it takes corner k
    // to corner k + 1), so its module (r, c) is assignment 0's module at
    // T^rot of the centre: the grid is sampled once, and read turned (four
    // samplings were a tenth of a downward head's frame).
    // (Every assignment's homography maps the square's centre to the same
    // point, where the quad's diagonals cross: assignment 0's alone is
    // fitted.)
    double best_score[2] = {1e9, 1e9};
    int best_rot[2] = {0, 0};
    const cv::Matx33d H0 = square_to_quad(corners, M);
    double grids[2][8][8];  // the grid, and each turn of it written into the other
    double(*v)[8] = grids[0];
    bool inside = true;
    const double inv_contrast = 1 / (paper - ink);
    for (int r = 0; r < M && inside; ++r)
      for (int cc = 0; cc < M && inside; ++cc) {
        const cv::Vec3d p = H0 * cv::Vec3d(cc + 0.5, r + 0.5, 1);
        const double s = sample_bilinear(grey, p[0] / p[2], p[1] / p[2]);
        if (s < 0) inside = false;
        v[r][cc] = std::clamp((paper - s) * inv_contrast, 0.0, 1.0);
      }
    // Assignment rot's grid, turned once more for the next: its module
    // (r, cc) is the previous one's at T(r, cc) = row cc, column M - 1 - r.
    for (int rot = 0; rot < 4 && inside; ++rot) {
      if (rot > 0) {
        double(*turned)[8] = grids[rot & 1];
        for (int r = 0; r < M; ++r)
          for (int cc = 0; cc < M; ++cc) turned[r][cc] = v[cc][M - 1 - r];
        v = turned;
      }
      for (int bit = 0; bit < 2; ++bit) {
        double score = 0;
        for (int r = 0; r < M; ++r)
          for (int cc = 0; cc < M; ++cc) score += std::abs(v[r][cc] - (tmpl.inked(bit, r, cc) ? 1.0 : 0.0));
        if (score < best_score[bit]) {
          best_score[bit] = score;
          best_rot[bit] = rot;
        }
      }
    }
    const int bit = best_score[1] < best_score[0] ? 1 : 0;
    const double cells = M * M;
    if (best_score[bit] > 0.25 * cells) return false;  // not a glyph (clutter)
    GlyphRead gr;
    gr.clipped = bx <= S || by <= S || bx + bw >= W - S || by + bh >= H - S;
    gr.bit = bit;
    gr.confidence = std::clamp((best_score[1 - bit] - best_score[bit]) / std::max(1, differ), 0.0, 1.0);
    gr.directed = bit == 1;
    const int rot = best_rot[bit];
    for (int k = 0; k < 4; ++k) gr.corners[k] = corners[(k + rot) % 4];
    gr.ink = ink;
    gr.paper = paper;
    const cv::Vec3d cen = H0 * cv::Vec3d(M / 2.0, M / 2.0, 1);
    gr.centre = cv::Point2d(cen[0] / cen[2], cen[1] / cen[2]);
    gr.module_px = 0.25 * (cv::norm(gr.corners[1] - gr.corners[0]) + cv::norm(gr.corners[2] - gr.corners[1]) +
                           cv::norm(gr.corners[3] - gr.corners[2]) + cv::norm(gr.corners[0] - gr.corners[3])) / M;
    out.push_back(gr);
    return true;
  };
  int small_glyph_blobs = 0;  // the most seen in one pass at half resolution
  auto read_threshold = [&](const int window) {
    // Dark where below the local mean by more than the offset.
    const cv::Mat& det = *det_p;
    const cv::Mat* act = o.flat_block_contrast > 0 ? &active : nullptr;
    if (det_p == &small && window / 2 <= padded_by) {
      const int r = window / 2;
      mean_threshold_inv_padded(small_padded(cv::Rect(padded_by - r, padded_by - r, Ws + 2 * r, Hgt + 2 * r)), det, bin, window, o.threshold_offset, act,
                                o.flat_block_px);
    } else {
      mean_threshold_inv(det, bin, window, o.threshold_offset, act, o.flat_block_px);
    }
    // Components, each with its box and area (label_components: OpenCV
    // 4.6's connectedComponentsWithStats took 7 ms on a noisy 1280x720
    // frame where the labelling alone took 0.9 ms).
    const int n = label_components(bin, labels, boxes);
    region_of.assign(boxes.size(), 0);
    thread_local std::vector<int> unread;
    unread.clear();
    // The first pass as seen (DecodeOptions::debug).
    const bool record = seen && seen->threshold.empty();
    if (record) {
      seen->threshold = bin.clone();
      seen->scale = S;
      seen->thresholded.create(bin.size(), CV_8UC1);
      seen->thresholded.setTo(255);
      if (act) {
        std::vector<int> x0, x1;
        block_row_spans(active, o.flat_block_px, bin.cols, x0, x1);
        for (int y = 0; y < bin.rows; ++y) {
          unsigned char* r = seen->thresholded.ptr<unsigned char>(y);
          const std::size_t b = static_cast<std::size_t>(y / o.flat_block_px);
          for (int x = 0; x < bin.cols; ++x) r[x] = x >= x0[b] && x < x1[b] ? 255 : 0;
        }
      }
    }
    for (int c = 1; c < n; ++c) {
      const bool read = read_component(c);
      if (!read) unread.push_back(c);
      if (record) {
        const ComponentBox& b = boxes[static_cast<std::size_t>(c)];
        seen->components.emplace_back(b.left * S, b.top * S, (b.right - b.left + 1) * S, (b.bottom - b.top + 1) * S);
        seen->read.push_back(read);
      }
    }
    if (S == 2 && auto_scale && o.full_resolution_retry && static_cast<int>(out.size()) < min_glyphs) {
      // Blobs of a small glyph's size at half resolution (5 modules of 1 to
      // 2.4 px: a glyph of 2 to 4.8 px a module at full resolution), mostly
      // filled: what the full-resolution retry below looks for. Counted
      // only in a pass short of glyphs (the retry runs only where every
      // pass was).
      int blobs = 0;
      for (int c = 1; c < n; ++c) {
        const ComponentBox& b = boxes[static_cast<std::size_t>(c)];
        const int bw = b.right - b.left + 1, bh = b.bottom - b.top + 1;
        blobs += bw >= 4 && bw <= 12 && bh >= 4 && bh <= 12 && b.area * 20 >= bw * bh * 7;
      }
      small_glyph_blobs = std::max(small_glyph_blobs, blobs);
    }
    // Too few glyphs for a window: the tape's paper may have gone dark
    // with its glyphs (split_region). Only then: in frames that found
    // glyphs enough, splitting every region that is no glyph read
    // fragments of glyphs merged with dirt or a shadow as glyphs of their
    // own, and the chains past them slipped (head hard views,
    // bench/decode_suite 300: 281 -> 277 fixes).
    if (o.split_dark_regions && static_cast<int>(out.size()) < min_glyphs) {
      for (const int c : unread) split_region(det, bin, labels, boxes, region_of, c, o);
      for (int c = n; c < static_cast<int>(boxes.size()); ++c) read_component(c);
    }
  };
  // A pass again from no glyphs; the list with more glyphs is kept (the
  // earlier on a tie).
  const auto keep_more = [&](const auto& pass) {
    std::vector<GlyphRead> before;
    before.swap(out);
    pass();
    if (out.size() <= before.size()) out.swap(before);
  };
  const auto read_at_scale = [&]() {
    read_threshold(win);
    // Still too few: a narrow tape on a floor far darker (or brighter) than
    // it, where the wide window's mean is mostly floor and falls below the
    // glyphs' ink (or above the paper, splitting aside). A window a third as
    // wide sees mostly tape; the pass that found more glyphs is kept. Only
    // then: a frame short of glyphs costs the second pass (an empty 1280x720
    // floor, both polarities: 0.29 -> 0.54 ms).
    const int small_win = static_cast<int>(std::lround(win * o.retry_window_scale)) | 1;
    if (o.retry_window_scale > 0 && small_win >= 3 && small_win < win && static_cast<int>(out.size()) < min_glyphs)
      keep_more([&] { read_threshold(small_win); });
  };
  read_at_scale();
  // Still too few at half resolution: glyphs of under about 3 px a module
  // there have gaps of a pixel and a half, which the 2 x 2 average and the
  // threshold close, so they are blobs and no glyphs. Found again at full
  // resolution, both windows; the pass that found more glyphs is kept. Only
  // in frames short of glyphs that show at least as many blobs of a small
  // glyph's size (DecodeOptions::full_resolution_retry): at full resolution
  // a floor's sensor noise thresholds to specks by the ten thousand (a
  // 1280 x 720 frame of grey 150 with noise of sigma 4, both polarities:
  // 0.45 ms with no retry, 10 ms with one in every frame short of glyphs;
  // docs/DECISIONS.md, 'Small glyphs found again at full resolution').
  if (o.full_resolution_retry && auto_scale && S > 1 && static_cast<int>(out.size()) < min_glyphs && small_glyph_blobs >= min_glyphs) {
    set_scale(1);
    keep_more(read_at_scale);
  }
  return out;
}

}  // namespace guidepath::decode
