// Thesis steps 5 and 6.
// 5. Recognition by tree search on the sorted segment lengths (section
//    III.4.2, Flowchart III.5): the thesis' first test is the ratio of the
//    second longest to the longest segment (> 0.65: candidate H, else
//    candidate E), then further length relations of the candidate, each
//    failure ending in "not a code". The outline of an eh5 glyph is a
//    rectilinear 12-gon whose sides alternate between the two directions of
//    the glyph's grid; lengths are compared within one direction (parallel
//    sides keep their length ratios under the near-affine view of a small
//    glyph, which is what makes the thesis' relations hold at an angle). E:
//    across the track 5, 1, 1, 1, 1, 1 modules, so the second / longest is
//    0.2 -> E; H: 5, 5, 2, 2, 2, 2 and 3, 3, 1, 1, 1, 1 -> both above 0.65 -> H.
// 6. Model-scene vertex matching by geometric hashing (section IV.4.2,
//    Flowchart IV.1): each model basis (a vertex p0 and its two neighbours
//    p1, p2) stores the affine coordinates of all model vertices; the scene
//    basis is the vertex between the two longest adjacent sides (the least
//    noise-affected, Fig V.1 and V.2; the shorter of the two decides); every scene vertex's coordinates in it
//    vote for the model bases that have a vertex there. The best basis gives
//    the correspondences, then a homography through them matches again.
#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>
#include <opencv2/calib3d.hpp>

#include "decode/thesis.h"

namespace guidepath::decode::thesis {

namespace {

// Affine coordinates (a, b) of q in the basis (p0, p1 - p0, p2 - p0).
bool affine_coords(const cv::Point2d& p0, const cv::Point2d& p1, const cv::Point2d& p2, const cv::Point2d& q, cv::Point2d& ab) {
  const cv::Point2d u = p1 - p0, v = p2 - p0, w = q - p0;
  const double det = u.x * v.y - u.y * v.x;
  if (std::abs(det) < 1e-12) return false;
  ab = {(w.x * v.y - w.y * v.x) / det, (u.x * w.y - u.y * w.x) / det};
  return true;
}

// Sorted lengths / longest for both direction families (sides alternate).
std::array<std::vector<double>, 2> family_ratios(const std::vector<cv::Point2d>& poly) {
  std::array<std::vector<double>, 2> f;
  const std::size_t n = poly.size();
  for (std::size_t k = 0; k < n; ++k) {
    const cv::Point2d d = poly[(k + 1) % n] - poly[k];
    f[k % 2].push_back(std::hypot(d.x, d.y));
  }
  for (auto& v : f) {
    std::sort(v.rbegin(), v.rend());
    const double top = v.empty() ? 1 : std::max(1e-12, v.front());
    for (double& x : v) x /= top;
  }
  return f;
}

}  // namespace

Models build_models(const GlyphTemplate& t) {
  Models m;
  m.modules = t.modules;
  for (int bit = 0; bit < 2; ++bit) {
    // Outline edges of the inked modules with the ink on their left in
    // (col, row) = (x, y-down) coordinates, as the traced contours run.
    auto ink = [&](int r, int c) { return r >= 0 && c >= 0 && r < t.modules && c < t.modules && t.inked(bit, r, c); };
    for (int r = 0; r < t.modules; ++r)
      for (int c = 0; c < t.modules; ++c) m.directed[static_cast<std::size_t>(bit)] |= ink(r, c) != ink(t.modules - 1 - r, t.modules - 1 - c);
    std::map<std::pair<int, int>, std::pair<int, int>> next;
    for (int r = 0; r < t.modules; ++r)
      for (int c = 0; c < t.modules; ++c) {
        if (!ink(r, c)) continue;
        if (!ink(r - 1, c)) next[{c + 1, r}] = {c, r};          // top edge, westwards
        if (!ink(r + 1, c)) next[{c, r + 1}] = {c + 1, r + 1};  // bottom edge, eastwards
        if (!ink(r, c - 1)) next[{c, r}] = {c, r + 1};          // left edge, southwards
        if (!ink(r, c + 1)) next[{c + 1, r + 1}] = {c + 1, r};  // right edge, northwards
      }
    if (next.empty()) continue;
    std::vector<std::pair<int, int>> loop;
    auto p = next.begin()->first;
    for (std::size_t guard = 0; guard <= next.size(); ++guard) {
      loop.push_back(p);
      p = next[p];
      if (p == loop.front()) break;
    }
    // Keep the turning points only.
    const std::size_t n = loop.size();
    for (std::size_t k = 0; k < n; ++k) {
      const auto& a = loop[(k + n - 1) % n];
      const auto& b = loop[k];
      const auto& c = loop[(k + 1) % n];
      const int cross = (b.first - a.first) * (c.second - b.second) - (b.second - a.second) * (c.first - b.first);
      if (cross != 0) m.polygon[static_cast<std::size_t>(bit)].emplace_back(b.first, b.second);
    }
    const auto& P = m.polygon[static_cast<std::size_t>(bit)];
    m.ratios[static_cast<std::size_t>(bit)] = family_ratios(P);
    const std::size_t np = P.size();
    auto& table = m.basis_coords[static_cast<std::size_t>(bit)];
    table.assign(np, std::vector<cv::Point2d>(np));
    for (std::size_t j = 0; j < np; ++j)
      for (std::size_t i = 0; i < np; ++i) affine_coords(P[j], P[(j + np - 1) % np], P[(j + 1) % np], P[i], table[j][i]);
  }
  return m;
}

int recognise(const std::vector<cv::Point2d>& corners, const Models& m, const ThesisOptions& o, double& score) {
  score = 0;
  const std::size_t n = corners.size();
  if (n != m.polygon[0].size() || n != m.polygon[1].size() || n % 2 != 0) return -1;
  // The sides of one family must run nearly parallel (a rectilinear outline seen at an angle).
  for (int fam = 0; fam < 2; ++fam) {
    double best = 0;
    cv::Point2d ref;
    for (std::size_t k = static_cast<std::size_t>(fam); k < n; k += 2) {
      const cv::Point2d d = corners[(k + 1) % n] - corners[k];
      if (std::hypot(d.x, d.y) > best) {
        best = std::hypot(d.x, d.y);
        ref = d / best;
      }
    }
    for (std::size_t k = static_cast<std::size_t>(fam); k < n; k += 2) {
      const cv::Point2d d = corners[(k + 1) % n] - corners[k];
      const double len = std::hypot(d.x, d.y);
      if (len < 1e-9) return -1;
      if (std::abs(d.x * ref.x + d.y * ref.y) / len < std::cos(35 * std::numbers::pi / 180)) return -1;
    }
  }
  const auto f = family_ratios(corners);
  // Node 1: second / first longest (the smaller over the two directions).
  const double r2 = std::min(f[0].size() > 1 ? f[0][1] : 0, f[1].size() > 1 ? f[1][1] : 0);
  auto model_r2 = [&](int bit) {
    const auto& mr = m.ratios[static_cast<std::size_t>(bit)];
    return std::min(mr[0].size() > 1 ? mr[0][1] : 0, mr[1].size() > 1 ? mr[1][1] : 0);
  };
  int cand = -1;
  for (int bit = 0; bit < 2; ++bit)
    if ((r2 > o.h_ratio) == (model_r2(bit) > o.h_ratio)) cand = cand < 0 ? bit : (std::abs(model_r2(bit) - r2) < std::abs(model_r2(cand) - r2) ? bit : cand);
  if (cand < 0) return -1;
  // Further nodes: every sorted ratio of the candidate, in either assignment of the families.
  const auto& mr = m.ratios[static_cast<std::size_t>(cand)];
  double dev = 1e300;
  for (int swap = 0; swap < 2; ++swap) {
    double d = 0;
    for (int fam = 0; fam < 2; ++fam) {
      const auto& a = f[static_cast<std::size_t>(fam)];
      const auto& b = mr[static_cast<std::size_t>(fam ^ swap)];
      if (a.size() != b.size()) d = 1e300;
      else
        for (std::size_t k = 0; k < a.size(); ++k) d = std::max(d, std::abs(a[k] - b[k]));
    }
    dev = std::min(dev, d);
  }
  if (!(dev <= o.ratio_tolerance)) return -1;
  score = 1 - dev / o.ratio_tolerance;
  return cand;
}

bool match_vertices(const std::vector<cv::Point2d>& S, const Models& m, int bit, const ThesisOptions& o, std::vector<std::pair<int, int>>& pairs,
                    cv::Matx33d& image_from_model) {
  pairs.clear();
  const std::vector<cv::Point2d>& M = m.polygon[static_cast<std::size_t>(bit)];
  const int n = static_cast<int>(S.size()), nm = static_cast<int>(M.size());
  if (n < 4 || nm < 4) return false;
  auto at = [](const std::vector<cv::Point2d>& v, int k) { return v[static_cast<std::size_t>((k % static_cast<int>(v.size()) + static_cast<int>(v.size())) % static_cast<int>(v.size()))]; };
  const auto& coords = affine_coords;
  // Scene basis: the vertex between the two longest adjacent sides, judged
  // by the shorter of the two (a short side amplifies its corners' errors
  // at every other vertex).
  int sb = 0;
  double best_len = -1;
  for (int k = 0; k < n; ++k) {
    const cv::Point2d a = at(S, k - 1) - at(S, k), b = at(S, k + 1) - at(S, k);
    const double len = std::min(std::hypot(a.x, a.y), std::hypot(b.x, b.y));
    if (len > best_len) {
      best_len = len;
      sb = k;
    }
  }
  std::vector<cv::Point2d> scene_ab(static_cast<std::size_t>(n));
  for (int k = 0; k < n; ++k)
    if (!coords(at(S, sb), at(S, sb - 1), at(S, sb + 1), at(S, k), scene_ab[static_cast<std::size_t>(k)])) return false;
  // Votes per model basis from the model table (small: every basis is tried).
  int best_basis = -1, best_votes = 0;
  double best_cost = 1e300;
  for (int j = 0; j < nm; ++j) {
    const cv::Point2d p0 = at(M, j), u = at(M, j - 1) - p0, v = at(M, j + 1) - p0;
    int votes = 0;
    double cost = 0;
    for (int k = 0; k < n; ++k) {
      double dmin = 1e300;
      for (int i = 0; i < nm; ++i) {
        const cv::Point2d& ab = m.basis_coords[static_cast<std::size_t>(bit)][static_cast<std::size_t>(j)][static_cast<std::size_t>(i)];
        const cv::Point2d d = (scene_ab[static_cast<std::size_t>(k)].x - ab.x) * u + (scene_ab[static_cast<std::size_t>(k)].y - ab.y) * v;  // in modules
        dmin = std::min(dmin, std::hypot(d.x, d.y));
      }
      if (dmin <= o.hash_tolerance_modules) {
        ++votes;
        cost += dmin * dmin;
      }
    }
    if (votes > best_votes || (votes == best_votes && cost < best_cost)) {
      best_votes = votes;
      best_cost = cost;
      best_basis = j;
    }
  }
  if (best_basis < 0 || best_votes < 4) return false;
  // The basis' affine map, model -> scene, to pair the vertices.
  const cv::Point2d s0 = at(S, sb), su = at(S, sb - 1) - s0, sv = at(S, sb + 1) - s0;
  const cv::Point2d m0 = at(M, best_basis);
  std::vector<cv::Point2d> mp, sp;
  auto pair_up = [&](const std::function<cv::Point2d(const cv::Point2d&)>& scene_to_model) {
    pairs.clear();
    std::vector<int> used(static_cast<std::size_t>(nm), 0);
    for (int k = 0; k < n; ++k) {
      const cv::Point2d q = scene_to_model(at(S, k));
      int bi = -1;
      double bd = o.hash_tolerance_modules;
      for (int i = 0; i < nm; ++i) {
        const double d = std::hypot(q.x - at(M, i).x, q.y - at(M, i).y);
        if (d <= bd && !used[static_cast<std::size_t>(i)]) {
          bd = d;
          bi = i;
        }
      }
      if (bi >= 0) {
        used[static_cast<std::size_t>(bi)] = 1;
        pairs.emplace_back(k, bi);
      }
    }
  };
  {
    const cv::Point2d mu = at(M, best_basis - 1) - m0, mv = at(M, best_basis + 1) - m0;
    pair_up([&](const cv::Point2d& q) {
      cv::Point2d ab;
      coords(s0, s0 + su, s0 + sv, q, ab);
      return m0 + ab.x * mu + ab.y * mv;
    });
  }
  if (static_cast<int>(pairs.size()) < 4) return false;
  // Refit with a homography through the pairs (perspective within the
  // glyph) and pair again.
  for (int it = 0; it < 2; ++it) {
    mp.clear();
    sp.clear();
    for (const auto& [k, i] : pairs) {
      sp.push_back(at(S, k));
      mp.push_back(at(M, i));
    }
    const cv::Mat Hm = cv::findHomography(mp, sp, 0);
    if (Hm.empty()) return false;
    image_from_model = cv::Matx33d(Hm);
    const cv::Matx33d inv = image_from_model.inv();
    pair_up([&](const cv::Point2d& q) {
      const cv::Vec3d r = inv * cv::Vec3d(q.x, q.y, 1);
      return cv::Point2d(r[0] / r[2], r[1] / r[2]);
    });
    if (static_cast<int>(pairs.size()) < 4) return false;
  }
  return static_cast<int>(pairs.size()) >= o.min_matched_vertices;
}

}  // namespace guidepath::decode::thesis
