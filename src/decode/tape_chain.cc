// Stage 2: glyphs ordered along the tape. Each glyph's homography predicts
// where its neighbours sit (one pitch = 8 modules along its column axis, the
// thesis' first-order neighbours; two or three pitches across a missed glyph,
// second order); links kept where both glyphs agree; chains oriented by the
// E glyphs, whose open side points towards higher indices.
#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "decode/stages.h"

namespace guidepath::decode {

namespace {

struct Frame {
  cv::Matx33d H, Hinv;  // canonical (col, row) <-> image
};

Frame frame_of(const GlyphRead& g, int M) {
  Frame f;
  f.H = square_to_quad(g.corners, M);
  f.Hinv = f.H.inv();
  return f;
}

cv::Point2d apply(const cv::Matx33d& H, const cv::Point2d& p) { return apply_homography(H, p.x, p.y); }

struct Link {
  int to = -1;
  int k = 0;        // offset in pitches, in this glyph's frame
  int rel = 1;      // +1 if the neighbour's column axis is parallel to ours
  double err = 1e9;
};

}  // namespace

std::vector<Chain> chain_glyphs(std::vector<GlyphRead>& glyphs, const GlyphTemplate& tmpl) {
  const int M = tmpl.modules, P = tmpl.pitch_modules;
  const int n = static_cast<int>(glyphs.size());
  std::vector<Frame> frames;
  for (const auto& g : glyphs) frames.push_back(frame_of(g, M));
  const double c0 = M / 2.0;
  // Best link on each side of every glyph.
  std::vector<Link> plus(n), minus(n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      if (i == j) continue;
      if (cv::norm(glyphs[j].centre - glyphs[i].centre) > 3.6 * P * std::max(glyphs[i].module_px, glyphs[j].module_px)) continue;
      const cv::Point2d q = apply(frames[i].Hinv, glyphs[j].centre);
      const double along = (q.x - c0) / P, across = q.y - c0;
      const int k = static_cast<int>(std::lround(along));
      if (k == 0 || std::abs(k) > 3) continue;
      const double err = std::abs(along - k) * P;  // in modules
      // Blur and perspective distort a single glyph's frame: generous tolerances
      // (half a gap is 4 modules; neighbours at k = 1 pass within 2.5).
      if (err > 2.5 + 0.8 * (std::abs(k) - 1) || std::abs(across) > 2.0 + 0.5 * (std::abs(k) - 1)) continue;
      // Relative orientation of the column axes.
      const cv::Point2d ai = glyphs[i].corners[1] - glyphs[i].corners[0], aj = glyphs[j].corners[1] - glyphs[j].corners[0];
      const double cosang = ai.dot(aj) / (cv::norm(ai) * cv::norm(aj));
      if (std::abs(cosang) < 0.8) continue;
      const int rel = cosang > 0 ? 1 : -1;
      Link& slot = k > 0 ? plus[i] : minus[i];
      const double score = std::abs(k) * 10 + err;
      if (slot.to < 0 || score < slot.err) slot = {j, k, rel, score};
    }
  // Keep mutual links: j must see i on the side that points back.
  auto back_link = [&](int i, const Link& l) -> bool {
    if (l.to < 0) return false;
    const int j = l.to;
    // In j's frame, i is at offset -k * rel.
    const int kj = -l.k * l.rel;
    const Link& back = kj > 0 ? plus[j] : minus[j];
    return back.to == i && back.k == kj;
  };
  std::vector<Link> P_(n), M_(n);
  for (int i = 0; i < n; ++i) {
    if (back_link(i, plus[i])) P_[i] = plus[i];
    if (back_link(i, minus[i])) M_[i] = minus[i];
  }
  std::vector<Chain> chains;
  std::vector<char> used(n, 0);
  for (int start = 0; start < n; ++start) {
    if (used[start]) continue;
    // Walk to one end along minus links (loop guard).
    int cur = start, dir = -1, steps = 0;
    while (steps++ < n) {
      const Link& l = dir < 0 ? M_[cur] : P_[cur];
      if (l.to < 0 || used[l.to] || l.to == start) break;
      dir = dir * l.rel;
      cur = l.to;
    }
    // Now walk the other way, collecting.
    Chain ch;
    std::vector<int> sign;  // +1 when a glyph's column axis points along the chain
    int s = -dir, off = 0;
    int node = cur;
    std::vector<char> in_chain(n, 0);
    while (node >= 0 && !in_chain[node] && !used[node]) {
      in_chain[node] = 1;
      ch.glyph.push_back(node);
      ch.offset.push_back(off);
      sign.push_back(s);
      const Link& l = s > 0 ? P_[node] : M_[node];
      if (l.to < 0) break;
      off += std::abs(l.k);
      s = s * l.rel;
      node = l.to;
    }
    for (int g : ch.glyph) used[g] = 1;
    // Orientation by the E glyphs.
    int votes = 0;
    for (std::size_t k = 0; k < ch.glyph.size(); ++k)
      if (glyphs[ch.glyph[k]].directed && glyphs[ch.glyph[k]].confidence > 0) votes += sign[k];
    if (votes < 0) {
      std::reverse(ch.glyph.begin(), ch.glyph.end());
      std::reverse(sign.begin(), sign.end());
      const int last = ch.offset.back();
      std::reverse(ch.offset.begin(), ch.offset.end());
      for (int& o : ch.offset) o = last - o;
      for (int& x : sign) x = -x;
    }
    ch.oriented = votes != 0;
    // Put every glyph's corners in the chain's frame (column axis forward);
    // an E that points the other way was misread: an erasure.
    for (std::size_t k = 0; k < ch.glyph.size(); ++k) {
      GlyphRead& g = glyphs[ch.glyph[k]];
      if (sign[k] < 0) {
        std::rotate(g.corners.begin(), g.corners.begin() + 2, g.corners.end());
        if (g.directed && ch.oriented) g.confidence = 0;
      }
    }
    chains.push_back(ch);
  }
  std::sort(chains.begin(), chains.end(), [](const Chain& a, const Chain& b) { return a.glyph.size() > b.glyph.size(); });
  return chains;
}

}  // namespace guidepath::decode
