// DecodeOptions::debug: a picture of each stage of either pipeline, for a
// person finding out why a frame was read as it was. Drawn only when asked
// (none of this runs otherwise), over the frame's grey image, at the
// frame's size, in BGR.
#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <string>

#include "decode/stages.h"
#include "decode/thesis.h"

namespace guidepath::decode {

namespace {

cv::Mat bgr_of(const cv::Mat& grey) {
  cv::Mat out;
  cv::cvtColor(grey, out, cv::COLOR_GRAY2BGR);
  return out;
}

void label(cv::Mat& img, const std::string& text) {
  cv::putText(img, text, cv::Point(8, 22), cv::FONT_HERSHEY_SIMPLEX, 0.6, cv::Scalar(0, 0, 0), 4, cv::LINE_AA);
  cv::putText(img, text, cv::Point(8, 22), cv::FONT_HERSHEY_SIMPLEX, 0.6, cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
}

// Distinct colours for chains, by index.
cv::Scalar chain_colour(std::size_t c) {
  static const cv::Scalar k[] = {{0, 200, 0}, {255, 0, 255}, {255, 255, 0}, {0, 255, 255}, {0, 128, 255}, {255, 128, 0}, {128, 0, 255}, {0, 255, 128}};
  return k[c % (sizeof k / sizeof k[0])];
}

// Points rounded to whole pixels, for cv::polylines.
template <class Points>
std::vector<cv::Point> pixel_points(const Points& pts) {
  std::vector<cv::Point> q;
  for (const auto& c : pts) q.emplace_back(static_cast<int>(std::lround(c.x)), static_cast<int>(std::lround(c.y)));
  return q;
}

// E red, H blue, none (-1) grey.
cv::Scalar bit_colour(int bit) { return bit < 0 ? cv::Scalar(160, 160, 160) : bit ? cv::Scalar(0, 0, 255) : cv::Scalar(255, 80, 0); }

}  // namespace

std::vector<cv::Point> glyph_outline(const GlyphRead& g) { return pixel_points(g.corners); }

cv::Scalar glyph_colour(const GlyphRead& g, double min_confidence) {
  if (g.confidence < min_confidence) return {0, 200, 255};  // doubtful: an erasure
  return bit_colour(g.bit);
}

void draw_glyph(cv::Mat& img, const GlyphRead& g, const cv::Scalar& colour, int thickness) {
  cv::polylines(img, glyph_outline(g), true, colour, thickness, cv::LINE_AA);
  cv::arrowedLine(img, g.centre, g.centre + 0.5 * (g.corners[1] - g.corners[0]), colour, 1, cv::LINE_AA);
}

void add_detect_pictures(const cv::Mat& grey, const DetectSeen& seen, std::vector<std::pair<std::string, cv::Mat>>& out) {
  // A mask at 1 / scale of the frame at the frame's size; `outside` where
  // it has no cell (an odd frame's last row or column).
  const auto at_frame_size = [&](const cv::Mat& m, unsigned char outside) {
    cv::Mat whole(grey.size(), CV_8UC1, cv::Scalar(outside)), up;
    if (m.empty()) return whole;
    cv::resize(m, up, cv::Size(m.cols * seen.scale, m.rows * seen.scale), 0, 0, cv::INTER_NEAREST);
    const cv::Rect r(0, 0, std::min(up.cols, whole.cols), std::min(up.rows, whole.rows));
    up(r).copyTo(whole(r));
    return whole;
  };
  // The threshold: dark where set.
  cv::Mat thr(grey.size(), CV_8UC1, cv::Scalar(255));
  thr.setTo(0, at_frame_size(seen.threshold, 0));
  cv::Mat t = bgr_of(thr);
  // Where the pass left the frame out as flat (outside its block row's
  // span from the first block with contrast to the last): tinted, so that
  // a glyph missing there is seen to have been skipped, not thresholded
  // away.
  const cv::Mat left_out = at_frame_size(seen.thresholded, 255) == 0;
  const bool skipped = cv::countNonZero(left_out) > 0;
  t.setTo(cv::Scalar(255, 225, 200), left_out);
  label(t, "threshold (first pass, 1/" + std::to_string(seen.scale) + " resolution): " + std::to_string(seen.components.size()) + " components" +
               (skipped ? "; pale blue: left out as flat" : ""));
  out.emplace_back("threshold", t);

  // Each component tried: green where read as a glyph, red where not.
  cv::Mat comp = bgr_of(grey);
  int read = 0;
  for (std::size_t i = 0; i < seen.components.size(); ++i) {
    read += seen.read[i] != 0;
    cv::rectangle(comp, seen.components[i], seen.read[i] ? cv::Scalar(0, 200, 0) : cv::Scalar(0, 0, 230), 1);
  }
  label(comp, "components: " + std::to_string(read) + " read as glyphs (green), " + std::to_string(seen.components.size() - static_cast<std::size_t>(read)) +
                  " not (red)");
  out.emplace_back("components", comp);
}

void add_glyph_pictures(const cv::Mat& grey, const std::vector<GlyphRead>& glyphs, const std::vector<Chain>& chains, double min_confidence,
                        std::vector<std::pair<std::string, cv::Mat>>& out) {
  // The glyphs detected, by bit, with the direction of their column axis.
  cv::Mat gl = bgr_of(grey);
  int detected = 0;
  for (const GlyphRead& g : glyphs) {
    if (g.sampled) continue;
    ++detected;
    const cv::Scalar colour = glyph_colour(g, min_confidence);
    draw_glyph(gl, g, colour, 2);
    cv::putText(gl, (g.bit ? "E " : "H ") + std::to_string(static_cast<int>(std::lround(100 * g.confidence))), g.centre + cv::Point2d(4, -4),
                cv::FONT_HERSHEY_SIMPLEX, 0.35, colour, 1, cv::LINE_AA);
  }
  label(gl, "glyphs: " + std::to_string(detected) + " detected (E red, H blue, doubtful orange; confidence in %)");
  out.emplace_back("glyphs", gl);

  // The chains, each in its colour, with their offsets and the cells the
  // fill read (thin: sampled at the predicted place; yellow: by their pixels).
  cv::Mat ch = bgr_of(grey);
  int filled = 0;
  for (std::size_t c = 0; c < chains.size(); ++c) {
    const Chain& chain = chains[c];
    const cv::Scalar colour = chain_colour(c);
    std::vector<cv::Point> path;
    for (std::size_t k = 0; k < chain.glyph.size(); ++k) {
      const GlyphRead& g = glyphs[static_cast<std::size_t>(chain.glyph[k])];
      path.emplace_back(static_cast<int>(std::lround(g.centre.x)), static_cast<int>(std::lround(g.centre.y)));
      filled += g.sampled;
      cv::polylines(ch, glyph_outline(g), true, g.matched ? cv::Scalar(0, 230, 230) : colour, g.sampled ? 1 : 2, cv::LINE_AA);
      if (k == 0 || k + 1 == chain.glyph.size() || chain.offset[k] % 5 == 0)
        cv::putText(ch, std::to_string(chain.offset[k]), g.centre + cv::Point2d(4, 12), cv::FONT_HERSHEY_SIMPLEX, 0.35, colour, 1, cv::LINE_AA);
    }
    cv::polylines(ch, path, false, colour, 1, cv::LINE_AA);
    if (!path.empty())
      cv::putText(ch, "chain " + std::to_string(c) + (chain.oriented ? "" : " (direction unknown)"), path.front() + cv::Point(6, -8), cv::FONT_HERSHEY_SIMPLEX,
                  0.45, colour, 1, cv::LINE_AA);
  }
  label(ch, "chains: " + std::to_string(chains.size()) + (filled ? ", " + std::to_string(filled) + " cells read by the fill (thin; by their pixels yellow)" : std::string()));
  out.emplace_back("chains", ch);
}

void add_thesis_pictures(const cv::Mat& grey, const thesis::ThesisSeen& seen, std::vector<std::pair<std::string, cv::Mat>>& out) {
  // 1. The objects at the histogram's valley.
  cv::Mat thr(grey.size(), CV_8UC1, cv::Scalar(255));
  if (!seen.objects.empty()) thr.setTo(0, seen.objects);
  cv::Mat t = bgr_of(thr);
  label(t, seen.level < 0 ? std::string("threshold: the histogram has no valley") : "threshold at the histogram's valley, grey " + std::to_string(seen.level));
  out.emplace_back("threshold", t);
  // 2. The outer boundaries traced (Freeman chain codes).
  cv::Mat c = bgr_of(grey);
  for (const auto& b : seen.contours) cv::polylines(c, b, true, cv::Scalar(0, 200, 255), 1);
  label(c, "contours: " + std::to_string(seen.contours.size()) + " outer boundaries");
  out.emplace_back("contours", c);
  // 3-5. Each polygon, its corner vertices, and what the tree search made
  // of them (E red, H blue, none grey).
  cv::Mat p = bgr_of(grey);
  int recognised = 0;
  for (std::size_t k = 0; k < seen.polygons.size(); ++k) {
    const int bit = k < seen.bits.size() ? seen.bits[k] : -1;
    recognised += bit >= 0;
    const cv::Scalar colour = bit_colour(bit);
    cv::polylines(p, pixel_points(seen.polygons[k]), true, colour, 1, cv::LINE_AA);
    if (k < seen.corners.size())
      for (const auto& q : seen.corners[k]) cv::circle(p, q, 2, colour, -1, cv::LINE_AA);
  }
  label(p, "polygons and corner vertices: " + std::to_string(recognised) + " of " + std::to_string(seen.polygons.size()) +
               " recognised (E red, H blue, none grey)");
  out.emplace_back("polygons", p);
}

}  // namespace guidepath::decode
