// Thesis step 3 (section III.3.3): polygon approximation of a traced
// boundary by area deviation (Wall and Danielsson).
//  - Area deviation between boundary points P_m and P_n is the sum of the
//    triangles (P_m, P_i, P_i+1), dA_i = (x_i dy_i - y_i dx_i) with P_m as the
//    origin (eq III.3, Table III.1: integer additions only per chain code);
//    here from prefix sums of the chain codes, so any segment costs O(1).
//  - Scan-along (Flowchart III.2): walk the boundary until the area
//    deviation per length unit (ADPLU) exceeds a limit, then start a new
//    segment; tested as A^2 > T^2 L^2 (squares, no division, as the thesis).
//  - Split-and-merge (section III.3.3.4, Algorithm III.1) seeded with the
//    scan-along vertices, E_i = |A_i| / L_i (eq III.15), E_max = eps_max / 4
//    (eq III.22): split the worst segment at its middle while it exceeds
//    E_max; merge the neighbours whose merged error G_i is smallest while it
//    stays within E_max; one pass of vertex adjustment after each cycle, and
//    descent until no vertex moves at the end (Flowchart III.4).
// The thesis compares E = sum E_i with E_max; with its own E_max of a
// quarter pixel that bound is per segment (eq III.21 bounds each segment's
// pointwise error by 4 E_i), which is how it is applied here.
#include <algorithm>
#include <cmath>
#include <limits>

#include "decode/thesis.h"

namespace guidepath::decode::thesis {

AreaDeviation::AreaDeviation(const Contour& c) : pts_(contour_points(c)) {
  prefix_.assign(c.codes.size() + 1, 0);
  for (std::size_t i = 0; i < c.codes.size(); ++i) {
    const int dx = kChainDx[c.codes[i]], dy = kChainDy[c.codes[i]];
    prefix_[i + 1] = prefix_[i] + static_cast<long>(pts_[i].x) * dy - static_cast<long>(pts_[i].y) * dx;
  }
}

long AreaDeviation::twice_area(int m, int n) const {
  const int N = static_cast<int>(pts_.size());
  const long s = n >= m ? prefix_[static_cast<std::size_t>(n)] - prefix_[static_cast<std::size_t>(m)]
                        : prefix_[static_cast<std::size_t>(N)] - prefix_[static_cast<std::size_t>(m)] + prefix_[static_cast<std::size_t>(n)];
  const cv::Point& a = pts_[static_cast<std::size_t>(m)];
  const cv::Point& b = pts_[static_cast<std::size_t>(n % N)];
  // sum (x_i - x_m) dy_i - (y_i - y_m) dx_i = s - x_m (y_n - y_m) + y_m (x_n - x_m)
  return s - static_cast<long>(a.x) * (b.y - a.y) + static_cast<long>(a.y) * (b.x - a.x);
}

double AreaDeviation::adplu(int m, int n) const {
  const cv::Point& a = pts_[static_cast<std::size_t>(m)];
  const cv::Point& b = pts_[static_cast<std::size_t>(n % static_cast<int>(pts_.size()))];
  const double L = std::hypot(b.x - a.x, b.y - a.y);
  const double A = std::abs(static_cast<double>(twice_area(m, n))) / 2;
  if (L < 1e-9) return A > 0 ? std::numeric_limits<double>::infinity() : 0;
  return A / L;
}

std::vector<int> scan_along(const AreaDeviation& ad, double T) {
  const auto& p = ad.points();
  const int N = static_cast<int>(p.size());
  std::vector<int> v{0};
  if (N < 3) return v;
  int origin = 0;
  long A2 = 0;  // twice the area deviation from the current origin
  for (int i = 0; i < N; ++i) {
    const int j = (i + 1) % N;
    const int dx = p[static_cast<std::size_t>(j)].x - p[static_cast<std::size_t>(i)].x, dy = p[static_cast<std::size_t>(j)].y - p[static_cast<std::size_t>(i)].y;
    const long xi = p[static_cast<std::size_t>(i)].x - p[static_cast<std::size_t>(origin)].x, yi = p[static_cast<std::size_t>(i)].y - p[static_cast<std::size_t>(origin)].y;
    A2 += xi * dy - yi * dx;
    const long xj = xi + dx, yj = yi + dy;
    const double L2 = static_cast<double>(xj * xj + yj * yj);
    // |A| / L > T  <=>  A^2 > T^2 L^2  (A = A2 / 2)
    if (j != 0 && static_cast<double>(A2) * static_cast<double>(A2) > 4 * T * T * L2) {
      v.push_back(j);
      origin = j;
      A2 = 0;
    }
  }
  return v;
}

namespace {

struct Poly {
  const AreaDeviation& ad;
  int N;
  std::vector<int> v;  // vertex indices, increasing
  int count() const { return static_cast<int>(v.size()); }
  int at(int k) const { return v[static_cast<std::size_t>((k % count() + count()) % count())]; }
  int steps(int a, int b) const { return ((b - a) % N + N) % N == 0 ? N : ((b - a) % N + N) % N; }
  double err(int k) const { return ad.adplu(at(k), at(k + 1)); }  // segment k: vertex k -> k + 1
};

// One descent pass of vertex adjustment: each vertex moves one boundary
// pixel back or forward where that lowers E_{k-1} + E_k (Flowchart III.4).
bool adjust_pass(Poly& P) {
  bool moved = false;
  if (P.count() < 3) return false;
  for (int k = 0; k < P.count(); ++k) {
    const int prev = P.at(k - 1), cur = P.at(k), next = P.at(k + 1);
    const double now = P.ad.adplu(prev, cur) + P.ad.adplu(cur, next);
    int best = cur;
    double best_e = now - 1e-12;
    for (const int d : {-1, 1}) {
      const int c = ((cur + d) % P.N + P.N) % P.N;
      if (c == prev || c == next) continue;
      const double e = P.ad.adplu(prev, c) + P.ad.adplu(c, next);
      if (e < best_e) {
        best_e = e;
        best = c;
      }
    }
    if (best != cur) {
      P.v[static_cast<std::size_t>(k)] = best;
      moved = true;
    }
  }
  // Keep the indices increasing (vertex 0 may have moved across the start).
  std::sort(P.v.begin(), P.v.end());
  P.v.erase(std::unique(P.v.begin(), P.v.end()), P.v.end());
  return moved;
}

}  // namespace

std::vector<int> split_and_merge(const AreaDeviation& ad, std::vector<int> initial, double e_max, int max_adjust_passes) {
  const int N = static_cast<int>(ad.points().size());
  Poly P{ad, N, std::move(initial)};
  std::sort(P.v.begin(), P.v.end());
  P.v.erase(std::unique(P.v.begin(), P.v.end()), P.v.end());
  if (N < 4) return P.v;
  if (P.count() < 3) P.v = {0, N / 3, 2 * N / 3};
  for (int cycle = 0; cycle < 50; ++cycle) {
    bool changed = false;
    // Split: the segment with the largest error at its middle, while above E_max.
    for (int guard = 0; guard < N; ++guard) {
      int worst = -1;
      double we = e_max;
      for (int k = 0; k < P.count(); ++k)
        if (P.steps(P.at(k), P.at(k + 1)) >= 2) {
          const double e = P.err(k);
          if (e > we) {
            we = e;
            worst = k;
          }
        }
      if (worst < 0) break;
      const int a = P.at(worst), mid = (a + P.steps(a, P.at(worst + 1)) / 2) % N;
      P.v.insert(P.v.begin() + (worst + 1), mid);
      std::sort(P.v.begin(), P.v.end());
      changed = true;
    }
    // Merge (Algorithm III.1): the pair whose merged segment has the
    // smallest error, while that error stays within E_max.
    while (P.count() > 3) {
      int best = -1;
      double be = e_max;
      for (int k = 0; k < P.count(); ++k) {
        const double f = P.ad.adplu(P.at(k - 1), P.at(k + 1));  // vertex k removed
        if (f <= be) {
          be = f;
          best = k;
        }
      }
      if (best < 0) break;
      P.v.erase(P.v.begin() + best);
      changed = true;
    }
    changed |= adjust_pass(P);
    if (!changed) break;
  }
  for (int pass = 0; pass < max_adjust_passes && adjust_pass(P); ++pass) {
  }
  return P.v;
}

}  // namespace guidepath::decode::thesis
