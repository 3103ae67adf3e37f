// The thesis' pipeline run stage by stage over all contours of a frame (so
// that each stage is timed), from the grey image to the windows found.
#include <cmath>

#include "decode/thesis.h"

namespace guidepath::decode::thesis {

namespace {

const auto& apply = apply_homography;

// Area centroid of a closed polygon (the thesis represents each code by its centroid).
cv::Point2d area_centroid(const std::vector<cv::Point2d>& p) {
  double a = 0, cx = 0, cy = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const cv::Point2d& u = p[i];
    const cv::Point2d& v = p[(i + 1) % p.size()];
    const double c = u.x * v.y - v.x * u.y;
    a += c;
    cx += (u.x + v.x) * c;
    cy += (u.y + v.y) * c;
  }
  if (std::abs(a) < 1e-12) return p.empty() ? cv::Point2d() : p[0];
  return {cx / (3 * a), cy / (3 * a)};
}

}  // namespace

ThesisRead read_thesis(const cv::Mat& grey, bool dark_objects, const ThesisContext& ctx, const ThesisOptions& o, const std::function<void(const char*)>& lap,
                       ThesisSeen* seen) {
  ThesisRead out;
  const GlyphTemplate& t = *ctx.tmpl;
  // 1. Threshold at the histogram valley.
  const int level = valley_threshold(grey);
  if (seen) seen->level = level;
  if (level < 0) {
    out.reason = "the grey-level histogram has no valley between two modes (thesis threshold)";
    lap("threshold");
    return out;
  }
  cv::Mat bin;
  threshold_objects(grey, level, dark_objects, bin);
  lap("threshold");
  if (seen) seen->objects = bin(cv::Rect(1, 1, grey.cols, grey.rows)) * 255;  // tracing marks the pixels it passes
  // 2. Contours.
  const std::vector<Contour> contours = trace_contours(bin, o.min_contour_px, o.max_contour_px);
  lap("contours");
  if (seen)
    for (const Contour& c : contours) seen->contours.push_back(contour_points(c));
  // 3. Polygons.
  std::vector<std::vector<cv::Point2d>> polygons;
  std::vector<double> module_px;
  for (const Contour& c : contours) {
    const AreaDeviation ad(c);
    const std::vector<int> v = split_and_merge(ad, scan_along(ad, o.scan_along_adplu), o.max_point_error_px / 4, o.max_adjust_passes);
    std::vector<cv::Point2d> poly;
    for (const int i : v) poly.emplace_back(ad.points()[static_cast<std::size_t>(i)]);
    polygons.push_back(std::move(poly));
    // Module size from the area: eh5's glyphs cover 17 (E) and 13 (H) modules.
    module_px.push_back(std::sqrt(static_cast<double>(c.twice_area) / 2 / 15));
  }
  lap("polygons");
  // 4. Corner vertices.
  std::vector<std::vector<cv::Point2d>> corners;
  for (std::size_t k = 0; k < polygons.size(); ++k)
    corners.push_back(parse_corners(polygons[k], o.colang_deg, std::min(o.break_px, o.break_modules * module_px[k]), o.max_breaks));
  lap("corners");
  // 5. Tree search.
  std::vector<int> bits(corners.size(), -1);
  std::vector<double> scores(corners.size(), 0);
  for (std::size_t k = 0; k < corners.size(); ++k) bits[k] = recognise(corners[k], ctx.models, o, scores[k]);
  lap("recognise");
  if (seen) {
    seen->polygons = polygons;
    seen->corners = corners;
    seen->bits = bits;
  }
  // 6. Vertex matching -> each glyph's model -> image homography.
  std::vector<cv::Matx33d> Hs;
  std::vector<std::size_t> from;
  std::vector<std::vector<std::pair<int, int>>> all_pairs;
  const double M = t.modules, half = M / 2;
  for (std::size_t k = 0; k < corners.size(); ++k) {
    if (bits[k] < 0) continue;
    std::vector<std::pair<int, int>> pairs;
    cv::Matx33d H;
    if (!match_vertices(corners[k], ctx.models, bits[k], o, pairs, H)) continue;
    GlyphRead g;
    g.bit = bits[k];
    g.confidence = scores[k];
    g.corners = {apply(H, 0, 0), apply(H, M, 0), apply(H, M, M), apply(H, 0, M)};
    g.centre = apply(H, half, half);
    g.module_px = 0.25 * (cv::norm(g.corners[1] - g.corners[0]) + cv::norm(g.corners[2] - g.corners[1]) + cv::norm(g.corners[3] - g.corners[2]) +
                          cv::norm(g.corners[0] - g.corners[3])) / M;
    g.directed = ctx.models.directed[static_cast<std::size_t>(g.bit)];
    out.glyphs.push_back(g);
    Hs.push_back(H);
    from.push_back(k);
    all_pairs.push_back(std::move(pairs));
  }
  lap("match_vertices");
  if (out.glyphs.empty()) {
    out.reason = contours.empty() ? "no glyphs found" : "no glyphs recognised (tree search and vertex matching)";
    return out;
  }
  // 7. Per-glyph 3D position of the centroid.
  std::string pose = o.pose;
  if (pose == "auto") pose = !ctx.camera ? "image" : (ctx.camera->mount ? "flat-earth" : "least-squares");
  if (pose != "image" && !ctx.camera) {
    out.reason = "the thesis' " + pose + " position needs a camera file";
    return out;
  }
  if (pose == "flat-earth" && !ctx.camera->mount) {
    out.reason = "the flat-earth model needs the camera file's mount (height and tilt)";
    return out;
  }
  std::vector<Code> codes;
  std::vector<int> code_glyph;
  for (std::size_t g = 0; g < out.glyphs.size(); ++g) {
    Code c;
    c.bit = out.glyphs[g].bit;
    c.image_centroid = area_centroid(corners[from[g]]);
    const cv::Point2d a = apply(Hs[g], 0, half), b = apply(Hs[g], M, half);
    c.column_dir = cv::normalize(cv::Vec2d(b.x - a.x, b.y - a.y));
    const double pitch_modules = t.pitch_modules;
    if (pose == "image") {
      c.position = {c.image_centroid.x, c.image_centroid.y, 0};
      const cv::Point2d m0 = apply(Hs[g], half, half);
      c.d0 = 0.5 * (cv::norm(apply(Hs[g], half + pitch_modules, half) - m0) + cv::norm(apply(Hs[g], half - pitch_modules, half) - m0));
    } else if (pose == "flat-earth") {
      double xn, yn;
      ctx.camera->normalized_from_pixel(c.image_centroid.x, c.image_centroid.y, xn, yn);
      cv::Point3d p;
      if (!flat_earth_point(*ctx.camera->mount, xn, yn, p)) continue;
      c.position = p;
      c.d0 = ctx.pitch_mm;
    } else {
      std::vector<cv::Point2d> model, rays;
      for (const auto& [k, i] : all_pairs[g]) {
        const cv::Point2d& mv = ctx.models.polygon[static_cast<std::size_t>(c.bit)][static_cast<std::size_t>(i)];
        model.emplace_back(mv.x * ctx.module_mm, mv.y * ctx.module_mm);
        const cv::Point2d& q = corners[from[g]][static_cast<std::size_t>(k)];
        double xn, yn;
        ctx.camera->normalized_from_pixel(q.x, q.y, xn, yn);
        rays.emplace_back(xn, yn);
      }
      cv::Matx33d R;
      cv::Vec3d T;
      if (least_squares_pose(model, rays, o.pose_iterations, R, T) < 0) continue;
      const cv::Point2d mc = area_centroid(ctx.models.polygon[static_cast<std::size_t>(c.bit)]) * ctx.module_mm;
      const cv::Vec3d p = R * cv::Vec3d(mc.x, mc.y, 0) + T;
      c.position = {p[0], p[1], p[2]};
      c.d0 = ctx.pitch_mm;
    }
    codes.push_back(c);
    code_glyph.push_back(static_cast<int>(g));
  }
  lap("pose3d");
  // 8. Ordering.
  const std::vector<std::vector<int>> lists = sort_codes(codes, grey.size(), o);
  lap("order");
  // 9. Window positioning, direction from the window's E glyphs.
  int longest = 0;
  for (const auto& list : lists) {
    int run = 0;
    for (std::size_t p = 0; p < list.size(); ++p) {
      run = (p == 0 || codes[static_cast<std::size_t>(list[p])].order != 1) ? 1 : run + 1;
      longest = std::max(longest, run);
    }
    const std::vector<int> w = window_positioning(codes, list, ctx.order);
    if (w.empty()) continue;
    int along = 0, against = 0;
    std::vector<cv::Vec2d> dir(w.size());
    for (std::size_t q = 0; q < w.size(); ++q) {
      const Code& a = codes[static_cast<std::size_t>(list[static_cast<std::size_t>(w[q > 0 ? q - 1 : q])])];
      const Code& b = codes[static_cast<std::size_t>(list[static_cast<std::size_t>(w[q + 1 < w.size() ? q + 1 : q])])];
      dir[q] = cv::Vec2d(b.image_centroid.x - a.image_centroid.x, b.image_centroid.y - a.image_centroid.y);
      const Code& c = codes[static_cast<std::size_t>(list[static_cast<std::size_t>(w[q])])];
      if (out.glyphs[static_cast<std::size_t>(code_glyph[static_cast<std::size_t>(list[static_cast<std::size_t>(w[q])])])].directed)
        (c.column_dir.dot(dir[q]) >= 0 ? along : against) += 1;
    }
    if (along == against) {
      if (out.reason.empty()) out.reason = "the window's E glyphs do not tell its direction";
      continue;
    }
    Chain ch;
    ch.oriented = true;
    for (std::size_t q = 0; q < w.size(); ++q) {
      const int gi = code_glyph[static_cast<std::size_t>(list[static_cast<std::size_t>(w[q])])];
      GlyphRead& g = out.glyphs[static_cast<std::size_t>(gi)];
      if (codes[static_cast<std::size_t>(list[static_cast<std::size_t>(w[q])])].column_dir.dot(dir[q]) < 0)
        g.corners = {g.corners[2], g.corners[3], g.corners[0], g.corners[1]};
      ch.glyph.push_back(gi);
      ch.offset.push_back(static_cast<int>(q));
    }
    out.windows.push_back(std::move(ch));
    out.reversed.push_back(against > along);
  }
  lap("window");
  if (out.windows.empty() && out.reason.empty())
    out.reason = "no " + std::to_string(ctx.order) + " consecutive first-order neighbours (Algorithm V.2): at most " + std::to_string(longest) + " in a run";
  return out;
}

}  // namespace guidepath::decode::thesis
