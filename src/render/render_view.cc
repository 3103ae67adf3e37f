#include "render/render_view.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <climits>
#include <mutex>
#include <random>

#include "common/error.h"
#include "common/templates.h"

namespace guidepath::render {

namespace {


std::uint64_t mix(std::uint64_t x) {
  x ^= x >> 33;
  x *= 0xff51afd7ed558ccdULL;
  x ^= x >> 33;
  x *= 0xc4ceb9fe1a85ec53ULL;
  x ^= x >> 33;
  return x;
}
double unit_hash(std::uint64_t a, std::uint64_t b, std::uint64_t c) {
  return static_cast<double>(mix(a * 0x9E3779B97F4A7C15ULL ^ mix(b + 0x632BE59BD9B4E019ULL) ^ mix(c ^ 0x8CB92BA72F3D8DD7ULL)) >> 11) /
         9007199254740992.0;
}

void range_check(double v, double lo, double hi, const char* name) {
  if (!(v >= lo && v <= hi))
    throw_input_error(name, "must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "] (got " + std::to_string(v) + ")");
}

}  // namespace

void Degradations::check() const {
  range_check(blur_sigma_px, 0, 50, "blur");
  range_check(motion_blur_px, 0, 200, "motion-blur");
  range_check(noise_sigma, 0, 128, "noise");
  range_check(gain, 0.01, 20, "gain");
  range_check(gamma, 0.1, 10, "gamma");
  range_check(vignetting, 0, 1, "vignetting");
  range_check(gradient, 0, 1, "gradient");
  range_check(shadow_bands, 0, 100, "shadows");
  range_check(shadow_depth, 0, 1, "shadow-depth");
  range_check(shadow_width_mm, 1, 1e5, "shadow-width-mm");
  range_check(specular, 0, 255, "specular");
  range_check(specular_radius_px, 1, 5000, "specular-radius-px");
  range_check(jpeg_quality, 0, 100, "jpeg");
  range_check(occlusion, 0, 1, "occlusion");
  range_check(dirt, 0, 100, "dirt");
  range_check(damage, 0, 1, "damage");
  range_check(wear, 0, 1, "wear");
}

void RenderOptions::check() const {
  if (supersample < 1 || supersample > 8) throw_input_error("supersample", "must be 1..8");
  for (double g : {paper_grey, ink_grey, floor_grey, wall_grey}) range_check(g, 0, 255, "grey level");
  range_check(floor_texture, 0, 128, "floor texture");
  degrade.check();
}

Scene::Scene(const gen::Layout& layout) : layout_(layout), glyphs_(gen::layout_glyphs(layout)) { index_glyphs(); }

Scene::Scene(const gen::Layout& layout, LaidTape laid)
    : layout_(layout), glyphs_(std::move(laid.glyphs)), damage_(std::move(laid.damage)), gaps_(std::move(laid.gaps)) {
  index_glyphs();
}

bool Scene::band_gap(int route, double s_mm) const {
  for (const auto& g : gaps_)
    if (g.route == route && s_mm > g.s_from_mm && s_mm < g.s_to_mm) return true;
  return false;
}

void Scene::index_glyphs() {
  const gen::Layout& layout = layout_;
  cell_mm_ = std::max(50.0, 2 * layout.tape.pitch_mm());
  for (std::size_t k = 0; k < glyphs_.size(); ++k) {
    const auto& g = glyphs_[k];
    const auto cx = static_cast<std::int64_t>(std::floor(g.pose.x_mm / cell_mm_));
    const auto cy = static_cast<std::int64_t>(std::floor(g.pose.y_mm / cell_mm_));
    grid_[(cx << 32) ^ (cy & 0xffffffff)].push_back(static_cast<int>(k));
  }
  for (const auto& r : layout.routes) {
    std::vector<Sample> line;
    for (const auto& p : r.geometry.polyline(0.05, 20.0)) line.push_back({p.s_mm, p.x_mm, p.y_mm, r.geometry.pose_at(p.s_mm).heading_rad});
    lines_.push_back(std::move(line));
  }
}

std::vector<int> Scene::glyphs_in(double x0, double y0, double x1, double y1) const {
  std::vector<int> out;
  const auto cx0 = static_cast<std::int64_t>(std::floor(x0 / cell_mm_)), cx1 = static_cast<std::int64_t>(std::floor(x1 / cell_mm_));
  const auto cy0 = static_cast<std::int64_t>(std::floor(y0 / cell_mm_)), cy1 = static_cast<std::int64_t>(std::floor(y1 / cell_mm_));
  if ((cx1 - cx0 + 1) * (cy1 - cy0 + 1) > 4'000'000) {
    // Huge footprint: scan the glyph list instead of the grid.
    for (std::size_t k = 0; k < glyphs_.size(); ++k) {
      const auto& g = glyphs_[k];
      if (g.pose.x_mm >= x0 && g.pose.x_mm <= x1 && g.pose.y_mm >= y0 && g.pose.y_mm <= y1) out.push_back(static_cast<int>(k));
    }
    return out;
  }
  for (auto cx = cx0; cx <= cx1; ++cx)
    for (auto cy = cy0; cy <= cy1; ++cy) {
      const auto it = grid_.find((cx << 32) ^ (cy & 0xffffffff));
      if (it == grid_.end()) continue;
      for (int k : it->second) {
        const auto& g = glyphs_[static_cast<std::size_t>(k)];
        if (g.pose.x_mm >= x0 && g.pose.x_mm <= x1 && g.pose.y_mm >= y0 && g.pose.y_mm <= y1) out.push_back(k);
      }
    }
  return out;
}

std::vector<cv::Point2d> view_footprint(const ViewGeometry& view, int per_side) {
  const Camera& c = view.camera();
  std::vector<cv::Point2d> out;
  auto add = [&](double u, double v) {
    double hit[3];
    if (view.floor_at_pixel(u, v, hit)) {
      out.emplace_back(hit[0], hit[1]);
      return;
    }
    // Ray above the horizon or beyond range: take the point at range.
    double x, y;
    c.normalized_from_pixel(u, v, x, y);
    const double dc[3] = {x, y, 1};
    double d[3];
    view.frame().plant_dir_from_cam(dc, d);
    const double h = std::hypot(d[0], d[1]);
    if (h < 1e-12) return;
    out.emplace_back(view.frame().C[0] + d[0] / h * view.max_range_mm(), view.frame().C[1] + d[1] / h * view.max_range_mm());
  };
  const double W = c.width - 1, H = c.height - 1;
  for (int k = 0; k < per_side; ++k) add(W * k / per_side, 0);
  for (int k = 0; k < per_side; ++k) add(W, H * k / per_side);
  for (int k = 0; k < per_side; ++k) add(W - W * k / per_side, H);
  for (int k = 0; k < per_side; ++k) add(0, H - H * k / per_side);
  return out;
}

cv::Rect2d footprint_box(const ViewGeometry& view, double margin_mm) {
  double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
  for (const auto& p : view_footprint(view)) {
    x0 = std::min(x0, p.x);
    y0 = std::min(y0, p.y);
    x1 = std::max(x1, p.x);
    y1 = std::max(y1, p.y);
  }
  return {x0 - margin_mm, y0 - margin_mm, x1 - x0 + 2 * margin_mm, y1 - y0 + 2 * margin_mm};
}

namespace {

// Boundary loops of the inked cells of a modules x modules grid, as vertex
// lists (row, col) of grid corners.
std::vector<std::vector<cv::Point>> ink_loops(const std::vector<std::vector<bool>>& ink) {
  const int n = static_cast<int>(ink.size());
  auto at = [&](int r, int c) { return r >= 0 && c >= 0 && r < n && c < n && ink[static_cast<std::size_t>(r)][static_cast<std::size_t>(c)]; };
  // Directed boundary edges with the ink on their right (grid: x = col, y = row down).
  std::multimap<std::pair<int, int>, std::pair<int, int>> next;
  for (int r = 0; r < n; ++r)
    for (int c = 0; c < n; ++c) {
      if (!at(r, c)) continue;
      if (!at(r - 1, c)) next.insert({{c, r}, {c + 1, r}});
      if (!at(r, c + 1)) next.insert({{c + 1, r}, {c + 1, r + 1}});
      if (!at(r + 1, c)) next.insert({{c + 1, r + 1}, {c, r + 1}});
      if (!at(r, c - 1)) next.insert({{c, r + 1}, {c, r}});
    }
  std::vector<std::vector<cv::Point>> loops;
  while (!next.empty()) {
    auto it = next.begin();
    const auto start = it->first;
    std::vector<cv::Point> loop;
    auto cur = start;
    auto nxt = it->second;
    next.erase(it);
    loop.emplace_back(cur.first, cur.second);
    while (nxt != start) {
      cur = nxt;
      loop.emplace_back(cur.first, cur.second);
      auto f = next.find(cur);
      if (f == next.end()) break;
      nxt = f->second;
      next.erase(f);
    }
    // Drop collinear vertices.
    std::vector<cv::Point> simple;
    for (std::size_t k = 0; k < loop.size(); ++k) {
      const cv::Point a = loop[(k + loop.size() - 1) % loop.size()], b = loop[k], c = loop[(k + 1) % loop.size()];
      if ((b - a).cross(c - b) != 0) simple.push_back(b);
    }
    if (simple.size() >= 3) loops.push_back(simple);
  }
  return loops;
}

// Projects plant polygons into the supersampled image, subdividing edges so
// that distortion and a curved floor bend them correctly.
class Projector {
 public:
  Projector(const ViewGeometry& view, int S) : view_(view), S_(S) {
    const Camera& c = view.camera();
    // Largest normalised radius at which the distortion is still monotonic
    // (points beyond fold back and cannot be drawn).
    r_limit_ = 4.0 * std::hypot(c.width / c.fx, c.height / c.fy);
    if (c.distorted()) {
      double prev = 0;
      for (double r = 0.01; r < r_limit_; r += 0.01) {
        double xd, yd;
        c.distort(r, 0, xd, yd);
        double xd2, yd2;
        c.distort(0, r, xd2, yd2);
        const double m = std::min(xd, yd2);
        if (m <= prev) {
          r_limit_ = r - 0.01;
          break;
        }
        prev = m;
      }
    }
    lim_u_ = (c.width + 2.0 * c.width) * S;
    lim_v_ = (c.height + 2.0 * c.height) * S;
  }
  bool point(double x, double y, cv::Point2d& out) const {
    const double p[3] = {x, y, view_.floor().height_at(x, y)};
    double cc[3];
    view_.frame().cam_from_plant(p, cc);
    if (cc[2] <= 1.0) return false;
    const double xn = cc[0] / cc[2], yn = cc[1] / cc[2];
    if (xn * xn + yn * yn > r_limit_ * r_limit_) return false;
    double u, v;
    view_.camera().pixel_from_normalized(xn, yn, u, v);
    const double us = (u + 0.5) * S_ - 0.5, vs = (v + 0.5) * S_ - 0.5;
    if (std::abs(us) > lim_u_ || std::abs(vs) > lim_v_) return false;
    out = cv::Point2d(us, vs);
    return true;
  }
  // Polygon with `pieces` subdivisions per edge; false if any point fails.
  bool polygon(const std::vector<cv::Point2d>& pts, int pieces, std::vector<cv::Point2d>& out) const {
    out.clear();
    for (std::size_t k = 0; k < pts.size(); ++k) {
      const cv::Point2d a = pts[k], b = pts[(k + 1) % pts.size()];
      for (int j = 0; j < pieces; ++j) {
        const double t = static_cast<double>(j) / pieces;
        cv::Point2d q;
        if (!point(a.x + t * (b.x - a.x), a.y + t * (b.y - a.y), q)) return false;
        out.push_back(q);
      }
    }
    return true;
  }
  bool curved() const { return view_.camera().distorted() || !view_.floor().flat(); }

 private:
  const ViewGeometry& view_;
  int S_;
  double r_limit_;
  double lim_u_, lim_v_;
};

// Per-thread buffers reused from view to view: fresh multi-megabyte
// allocations cost a page fault per 4 KiB each time.
struct Scratch {
  cv::Mat floor_x, floor_y, sky, mx, my, tex, img, tmp;
  std::map<int, cv::Mat> hi, lo;
};
Scratch& scratch() {
  thread_local Scratch s;
  return s;
}

// Exact scanline fill on the supersampled grid: a sample (centre at integer
// coordinates) is inside when the even-odd rule says so, with half-open
// edges, so coverage is unbiased (no growth, no half-sample shift).
void fill_exact(cv::Mat& hi, const std::vector<std::vector<cv::Point2d>>& polys, const cv::Point2d& off, std::vector<double>& xs) {
  double y0 = 1e300, y1 = -1e300;
  for (const auto& poly : polys)
    for (const auto& p : poly) {
      y0 = std::min(y0, p.y - off.y);
      y1 = std::max(y1, p.y - off.y);
    }
  const int r0 = std::max(0, static_cast<int>(std::ceil(y0))), r1 = std::min(hi.rows - 1, static_cast<int>(std::floor(y1)));
  // Edges per polygon set, bucketed by their first row.
  struct Edge {
    double ya, yb, x, dxdy;
  };
  std::vector<Edge> edges;
  for (const auto& poly : polys)
    for (std::size_t k = 0; k < poly.size(); ++k) {
      cv::Point2d a = poly[k] - off, b = poly[(k + 1) % poly.size()] - off;
      if (a.y == b.y) continue;
      if (a.y > b.y) std::swap(a, b);
      edges.push_back({a.y, b.y, a.x, (b.x - a.x) / (b.y - a.y)});
    }
  std::sort(edges.begin(), edges.end(), [](const Edge& p, const Edge& q) { return p.ya < q.ya; });
  std::vector<const Edge*> active;
  std::size_t next = 0;
  for (int r = r0; r <= r1; ++r) {
    const double y = r;
    while (next < edges.size() && edges[next].ya <= y) active.push_back(&edges[next++]);
    xs.clear();
    std::size_t keep = 0;
    for (std::size_t k = 0; k < active.size(); ++k) {
      const Edge* e = active[k];
      if (e->yb <= y) continue;  // half-open: [ya, yb)
      active[keep++] = e;
      xs.push_back(e->x + (y - e->ya) * e->dxdy);
    }
    active.resize(keep);
    std::sort(xs.begin(), xs.end());
    unsigned char* row = hi.ptr<unsigned char>(r);
    for (std::size_t k = 0; k + 1 < xs.size(); k += 2) {
      const int c0 = std::max(0, static_cast<int>(std::ceil(xs[k]))), c1 = std::min(hi.cols, static_cast<int>(std::ceil(xs[k + 1])));
      for (int c = c0; c < c1; ++c) row[c] = 255;
    }
  }
}

// A coverage layer: groups of polygons in supersampled coordinates (even-odd
// within a group, so a glyph's loops can hold holes; union across groups, so
// overlapping tapes stay paper), filled only over their bounding box, then
// area-averaged down to output pixels.
struct Layer {
  std::vector<std::vector<cv::Point2d>> polys;
  std::vector<std::size_t> group_end;  // polys[group_end[g-1] .. group_end[g]) form group g
  int id = 0;
  // Each polygon its own group.
  void fill(std::vector<std::vector<cv::Point2d>>& p) {
    for (auto& x : p) {
      polys.push_back(std::move(x));
      group_end.push_back(polys.size());
    }
    p.clear();
  }
  // All of p one group.
  void fill_group(std::vector<std::vector<cv::Point2d>>& p) {
    if (p.empty()) return;
    for (auto& x : p) polys.push_back(std::move(x));
    group_end.push_back(polys.size());
    p.clear();
  }
  cv::Mat coverage(const cv::Size& out, int S) const {
    if (polys.empty()) return cv::Mat();
    double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
    for (const auto& poly : polys)
      for (const auto& p : poly) {
        x0 = std::min(x0, p.x);
        y0 = std::min(y0, p.y);
        x1 = std::max(x1, p.x);
        y1 = std::max(y1, p.y);
      }
    const int u0 = static_cast<int>(std::clamp(std::floor(x0 / S) - 2, 0.0, static_cast<double>(out.width)));
    const int v0 = static_cast<int>(std::clamp(std::floor(y0 / S) - 2, 0.0, static_cast<double>(out.height)));
    const int u1 = static_cast<int>(std::clamp(std::floor(x1 / S) + 3, 0.0, static_cast<double>(out.width)));
    const int v1 = static_cast<int>(std::clamp(std::floor(y1 / S) + 3, 0.0, static_cast<double>(out.height)));
    cv::Mat& lo = scratch().lo[id];
    lo.create(out, CV_32F);
    lo.setTo(0);
    if (u1 <= u0 || v1 <= v0) return lo;
    cv::Mat& hi_buf = scratch().hi[id];
    const int hw = (u1 - u0) * S, hh = (v1 - v0) * S;
    if (hi_buf.cols < hw || hi_buf.rows < hh) hi_buf.create(std::max(hh, hi_buf.rows), std::max(hw, hi_buf.cols), CV_8UC1);
    cv::Mat hi = hi_buf(cv::Rect(0, 0, hw, hh));
    hi.setTo(0);
    std::vector<double> xs;
    std::vector<std::vector<cv::Point2d>> group;
    std::size_t start = 0;
    for (std::size_t end : group_end) {
      group.assign(polys.begin() + static_cast<std::ptrdiff_t>(start), polys.begin() + static_cast<std::ptrdiff_t>(end));
      fill_exact(hi, group, cv::Point2d(u0 * S, v0 * S), xs);
      start = end;
    }
    cv::Mat small;
    if (S == 1) small = hi;
    else cv::resize(hi, small, cv::Size(u1 - u0, v1 - v0), 0, 0, cv::INTER_AREA);
    small.convertTo(lo(cv::Rect(u0, v0, u1 - u0, v1 - v0)), CV_32F, 1.0 / 255);
    return lo;
  }
};

// Undistorted normalised coordinates of every pixel, per camera (the
// iterative undistortion is the costly part of casting rays).
const std::vector<cv::Point2f>& pixel_rays(const Camera& c) {
  static std::mutex mutex;
  static std::map<std::vector<double>, std::vector<cv::Point2f>> cache;
  const std::vector<double> key = {static_cast<double>(c.width), static_cast<double>(c.height), c.fx, c.fy, c.cx, c.cy,
                                   c.dist[0], c.dist[1], c.dist[2], c.dist[3], c.dist[4]};
  std::lock_guard<std::mutex> lock(mutex);
  auto& rays = cache[key];
  if (rays.empty()) {
    rays.resize(static_cast<std::size_t>(c.width) * static_cast<std::size_t>(c.height));
    for (int v = 0; v < c.height; ++v)
      for (int u = 0; u < c.width; ++u) {
        double x, y;
        c.normalized_from_pixel(u, v, x, y);
        rays[static_cast<std::size_t>(v) * static_cast<std::size_t>(c.width) + static_cast<std::size_t>(u)] = cv::Point2f(static_cast<float>(x), static_cast<float>(y));
      }
  }
  return rays;
}

// Procedural concrete: value noise over a few octaves, one tile per seed.
const cv::Mat& concrete_tile(std::uint64_t seed) {
  static std::mutex mutex;
  static std::map<std::uint64_t, cv::Mat> cache;
  std::lock_guard<std::mutex> lock(mutex);  // views may render on several threads
  auto& t = cache[seed];
  if (!t.empty()) return t;
  const int N = 512;
  t = cv::Mat::zeros(N, N, CV_32F);
  cv::RNG rng(seed);
  double amp = 1.0, total = 0;
  for (int cells = 8; cells <= N; cells *= 2) {
    cv::Mat small(cells, cells, CV_32F);
    rng.fill(small, cv::RNG::UNIFORM, -1.0, 1.0);
    // Tile-periodic upsampling: wrap a border, resize, crop.
    cv::Mat padded;
    cv::copyMakeBorder(small, padded, 1, 1, 1, 1, cv::BORDER_WRAP);
    cv::Mat big;
    const double f = static_cast<double>(N) / cells;
    cv::resize(padded, big, cv::Size(), f, f, cv::INTER_CUBIC);
    const int off = static_cast<int>(std::lround(f));
    t += amp * big(cv::Rect(off, off, N, N));
    total += amp;
    amp *= 0.6;
  }
  t /= total;
  return t;
}

}  // namespace

cv::Mat motion_blur_kernel(double length_px, double deg) {
  const int L = static_cast<int>(std::ceil(length_px));
  const int K = 2 * L + 1;
  cv::Mat k = cv::Mat::zeros(K, K, CV_32F);
  const double a = deg * std::numbers::pi / 180;
  const int steps = 4 * K;
  for (int j = 0; j <= steps; ++j) {
    const double t = (static_cast<double>(j) / steps - 0.5) * length_px;
    const double x = L + t * std::cos(a), y = L + t * std::sin(a);
    const int xi = static_cast<int>(std::floor(x)), yi = static_cast<int>(std::floor(y));
    const double fx = x - xi, fy = y - yi;
    for (int dy = 0; dy < 2; ++dy)
      for (int dx = 0; dx < 2; ++dx)
        if (xi + dx < K && yi + dy < K) k.at<float>(yi + dy, xi + dx) += static_cast<float>((dx ? fx : 1 - fx) * (dy ? fy : 1 - fy));
  }
  k /= cv::sum(k)[0];
  return k;
}

cv::Mat render_view(const Scene& scene, const ViewGeometry& view, const RenderOptions& o, RenderStats* stats) {
  const auto t0 = std::chrono::steady_clock::now();
  o.check();
  const Camera& cam = view.camera();
  const gen::Layout& layout = scene.layout();
  const Degradations& dg = o.degrade;
  const int S = o.supersample;
  const cv::Size out_size(cam.width, cam.height);
  const Projector proj(view, S);
  const int pieces = proj.curved() ? 2 : 1;
  const double m = layout.tape.module_mm, band = layout.tape.band_mm();
  const bool light_on_dark = layout.tape.polarity == "light-on-dark";
  RenderStats st;

  // What the camera can see: the floor footprint's box.
  const cv::Rect2d box = footprint_box(view, band + 10);
  const double x0 = box.x, y0 = box.y, x1 = box.x + box.width, y1 = box.y + box.height;

  // Per-pixel floor coordinates (for texture and shading). Flat floors in
  // closed form per pixel; shaped floors on an 8 px grid, interpolated.
  Scratch& sc = scratch();
  sc.floor_x.create(out_size, CV_32F);
  sc.floor_y.create(out_size, CV_32F);
  sc.sky.create(out_size, CV_8U);
  sc.sky.setTo(0);
  cv::Mat& floor_x = sc.floor_x;
  cv::Mat& floor_y = sc.floor_y;
  cv::Mat& sky = sc.sky;
  if (view.floor().flat()) {
    const auto& rays = pixel_rays(cam);
    const CameraFrame& F = view.frame();
    const double range2 = view.max_range_mm() * view.max_range_mm();
    for (int v = 0; v < cam.height; ++v) {
      float* fx = floor_x.ptr<float>(v);
      float* fy = floor_y.ptr<float>(v);
      unsigned char* sk = sky.ptr<unsigned char>(v);
      for (int u = 0; u < cam.width; ++u) {
        const cv::Point2f r = rays[static_cast<std::size_t>(v) * static_cast<std::size_t>(cam.width) + static_cast<std::size_t>(u)];
        const double dx = F.R[0][0] * r.x + F.R[1][0] * r.y + F.R[2][0];
        const double dy = F.R[0][1] * r.x + F.R[1][1] * r.y + F.R[2][1];
        const double dz = F.R[0][2] * r.x + F.R[1][2] * r.y + F.R[2][2];
        const double t = dz < -1e-12 ? -F.C[2] / dz : -1;
        if (t <= 0 || t * t * (dx * dx + dy * dy + dz * dz) > range2) {
          sk[u] = 255;
          fx[u] = fy[u] = 0;
          continue;
        }
        fx[u] = static_cast<float>(F.C[0] + t * dx);
        fy[u] = static_cast<float>(F.C[1] + t * dy);
      }
    }
  } else {
    const int step = 8;
    const int gw = (cam.width - 1) / step + 2, gh = (cam.height - 1) / step + 2;
    std::vector<float> gx(static_cast<std::size_t>(gw * gh)), gy(gx.size());
    std::vector<char> gs(gx.size());
    for (int j = 0; j < gh; ++j)
      for (int i = 0; i < gw; ++i) {
        double hit[3];
        const bool ok = view.floor_at_pixel(i * step, j * step, hit);
        const std::size_t k = static_cast<std::size_t>(j * gw + i);
        gx[k] = ok ? static_cast<float>(hit[0]) : 0.f;
        gy[k] = ok ? static_cast<float>(hit[1]) : 0.f;
        gs[k] = ok ? 0 : 1;
      }
    for (int v = 0; v < cam.height; ++v)
      for (int u = 0; u < cam.width; ++u) {
        const int i = u / step, j = v / step;
        const float fu = static_cast<float>(u - i * step) / static_cast<float>(step), fv = static_cast<float>(v - j * step) / static_cast<float>(step);
        const std::size_t k00 = static_cast<std::size_t>(j * gw + i), k10 = k00 + 1, k01 = k00 + static_cast<std::size_t>(gw), k11 = k01 + 1;
        floor_x.at<float>(v, u) = (1 - fv) * ((1 - fu) * gx[k00] + fu * gx[k10]) + fv * ((1 - fu) * gx[k01] + fu * gx[k11]);
        floor_y.at<float>(v, u) = (1 - fv) * ((1 - fu) * gy[k00] + fu * gy[k10]) + fv * ((1 - fu) * gy[k01] + fu * gy[k11]);
        sky.at<unsigned char>(v, u) = (gs[k00] || gs[k10] || gs[k01] || gs[k11]) ? 255 : 0;
      }
  }

  // Coverage layers on the supersampled grid.
  Layer band_l, ink_l, paint_l, shape_l, dirt_l, occ_l, scratch_l, marker_paper_l, marker_ink_l;
  {
    int id = 0;
    for (Layer* l : {&band_l, &ink_l, &paint_l, &shape_l, &dirt_l, &occ_l, &scratch_l, &marker_paper_l, &marker_ink_l}) l->id = id++;
  }
  std::vector<std::vector<cv::Point2d>> polys;
  std::vector<cv::Point2d> poly;

  // Code band of every route: quads between consecutive centreline samples.
  std::vector<std::vector<std::pair<double, double>>> visible_s(layout.routes.size());  // (s, pixel area) bins for occlusion
  for (std::size_t r = 0; r < scene.centrelines().size(); ++r) {
    const auto& line = scene.centrelines()[r];
    for (std::size_t k = 1; k < line.size(); ++k) {
      const auto& a = line[k - 1];
      const auto& b = line[k];
      if (scene.band_gap(static_cast<int>(r), 0.5 * (a.s_mm + b.s_mm))) continue;
      if (std::max(a.x_mm, b.x_mm) < x0 || std::min(a.x_mm, b.x_mm) > x1 || std::max(a.y_mm, b.y_mm) < y0 || std::min(a.y_mm, b.y_mm) > y1) continue;
      const double h = band / 2;
      const std::vector<cv::Point2d> q = {{a.x_mm - h * std::sin(a.heading_rad), a.y_mm + h * std::cos(a.heading_rad)},
                                          {b.x_mm - h * std::sin(b.heading_rad), b.y_mm + h * std::cos(b.heading_rad)},
                                          {b.x_mm + h * std::sin(b.heading_rad), b.y_mm - h * std::cos(b.heading_rad)},
                                          {a.x_mm + h * std::sin(a.heading_rad), a.y_mm - h * std::cos(a.heading_rad)}};
      if (!proj.polygon(q, pieces, poly)) continue;
      polys.push_back(poly);
      // Pixel area inside the image (the quads are convex).
      std::vector<cv::Point2f> pf(poly.begin(), poly.end()), img_rect = {{-0.5f, -0.5f}, {cam.width * S - 0.5f, -0.5f},
                                                                         {cam.width * S - 0.5f, cam.height * S - 0.5f}, {-0.5f, cam.height * S - 0.5f}};
      std::vector<cv::Point2f> hull, inter;
      cv::convexHull(pf, hull);
      const double area = hull.size() >= 3 ? cv::intersectConvexConvex(hull, img_rect, inter, true) / (S * S) : 0.0;
      visible_s[r].push_back({0.5 * (a.s_mm + b.s_mm), area});
    }
  }
  band_l.fill(polys);
  polys.clear();

  // Glyphs: their ink outlines (modules erased by damage removed first).
  const GlyphTemplate& tmpl = glyph_template(layout.tape.template_name);
  const auto candidates = scene.glyphs_in(x0, y0, x1, y1);
  std::map<int, std::vector<std::vector<cv::Point>>> loops_cache;
  // Other art in the glyph cells (a tape of fiducial markers, for the
  // comparison benchmarks): its own cell grid and cell size.
  const GlyphArt* art = scene.glyph_art();
  const int cells = art ? art->cells : tmpl.modules;
  const double cm = art ? art->cell_mm : m;
  for (int gi : candidates) {
    const gen::Glyph& g = scene.glyphs()[static_cast<std::size_t>(gi)];
    if (!g.printed) continue;
    std::vector<std::vector<bool>> ink = art ? art->ink(g) : tmpl.ink[static_cast<std::size_t>(g.bit)];
    bool damaged = false;
    const double p_damage = std::max(dg.damage, scene.glyph_damage(static_cast<std::size_t>(gi)));
    if (p_damage > 0)
      for (int rr = 0; rr < cells; ++rr)
        for (int cc = 0; cc < cells; ++cc)
          if (ink[static_cast<std::size_t>(rr)][static_cast<std::size_t>(cc)] &&
              unit_hash(dg.seed, g.index, static_cast<std::uint64_t>(rr * 16 + cc)) < p_damage) {
            ink[static_cast<std::size_t>(rr)][static_cast<std::size_t>(cc)] = false;
            damaged = true;
          }
    const auto loops = damaged || art ? ink_loops(ink) : (loops_cache.count(g.bit) ? loops_cache[g.bit] : (loops_cache[g.bit] = ink_loops(ink)));
    const double ct = std::cos(g.pose.heading_rad), sn = std::sin(g.pose.heading_rad);
    const double half = cells / 2.0;
    bool any = false;
    std::vector<std::vector<cv::Point2d>> glyph_polys;
    for (const auto& loop : loops) {
      std::vector<cv::Point2d> pts;
      for (const cv::Point& v : loop) {
        const double u = (v.x - half) * cm, w = (half - v.y) * cm;  // along, left
        pts.emplace_back(g.pose.x_mm + u * ct - w * sn, g.pose.y_mm + u * sn + w * ct);
      }
      // Module-length edges need no more than `pieces` per module.
      std::vector<cv::Point2d> dense;
      for (std::size_t k = 0; k < pts.size(); ++k) {
        const cv::Point2d a = pts[k], b = pts[(k + 1) % pts.size()];
        const int n = pieces == 1 ? 1 : std::max(1, static_cast<int>(std::lround(cv::norm(b - a) / cm)) * pieces);
        for (int j = 0; j < n; ++j) dense.push_back(a + (b - a) * (static_cast<double>(j) / n));
      }
      if (!proj.polygon(dense, 1, poly)) continue;
      glyph_polys.push_back(poly);
      any = true;
    }
    ink_l.fill_group(glyph_polys);
    st.glyphs_drawn += any ? 1 : 0;
  }
  polys.clear();

  // Floor clutter, fixed in the plant (hashed per 1 m cell): painted lines
  // beside the routes, text, stray shapes.
  if (o.clutter) {
    const double cell = 1000;
    std::vector<std::vector<cv::Point2d>> paint, shapes;
    for (double cx = std::floor(x0 / cell) * cell; cx <= x1; cx += cell)
      for (double cy = std::floor(y0 / cell) * cell; cy <= y1; cy += cell) {
        const auto ix = static_cast<std::uint64_t>(static_cast<std::int64_t>(cx / cell)), iy = static_cast<std::uint64_t>(static_cast<std::int64_t>(cy / cell));
        const int count = 2 + static_cast<int>(unit_hash(o.clutter_seed, ix, iy) * 4);
        for (int k = 0; k < count; ++k) {
          const double px = cx + cell * unit_hash(o.clutter_seed + 1, ix * 31 + static_cast<std::uint64_t>(k), iy);
          const double py = cy + cell * unit_hash(o.clutter_seed + 2, ix, iy * 31 + static_cast<std::uint64_t>(k));
          const double size = 20 + 120 * unit_hash(o.clutter_seed + 3, ix + static_cast<std::uint64_t>(k), iy);
          const double ang = std::numbers::pi * unit_hash(o.clutter_seed + 4, ix, iy + static_cast<std::uint64_t>(k));
          std::vector<cv::Point2d> q;
          const int kind = static_cast<int>(unit_hash(o.clutter_seed + 5, ix + static_cast<std::uint64_t>(k), iy + 7) * 3);
          if (kind == 0) {  // a stray rectangle (box, pallet foot)
            for (int c = 0; c < 4; ++c) {
              const double a = ang + c * std::numbers::pi / 2 + std::numbers::pi / 4;
              q.emplace_back(px + size * std::cos(a), py + size * std::sin(a) * 0.6);
            }
          } else if (kind == 1) {  // a blob
            for (int c = 0; c < 10; ++c) {
              const double a = 2 * std::numbers::pi * c / 10;
              const double rr = size * (0.6 + 0.4 * unit_hash(o.clutter_seed + 6, ix * 10 + static_cast<std::uint64_t>(c), iy + static_cast<std::uint64_t>(k)));
              q.emplace_back(px + rr * std::cos(a), py + rr * std::sin(a));
            }
          } else {  // a bar-like mark (text stroke)
            const double L = size * 1.5, w = 8 + 10 * unit_hash(o.clutter_seed + 7, ix, iy + static_cast<std::uint64_t>(k));
            q = {{px, py}, {px + L * std::cos(ang), py + L * std::sin(ang)},
                 {px + L * std::cos(ang) - w * std::sin(ang), py + L * std::sin(ang) + w * std::cos(ang)}, {px - w * std::sin(ang), py + w * std::cos(ang)}};
          }
          if (proj.polygon(q, pieces, poly)) (kind == 2 ? paint : shapes).push_back(poly);
        }
      }
    // Painted safety lines parallel to each route, 150 mm beyond the band.
    for (const auto& line : scene.centrelines())
      for (double side : {-1.0, 1.0})
        for (std::size_t k = 1; k < line.size(); ++k) {
          const auto& a = line[k - 1];
          const auto& b = line[k];
          if (std::max(a.x_mm, b.x_mm) < x0 - 300 || std::min(a.x_mm, b.x_mm) > x1 + 300 || std::max(a.y_mm, b.y_mm) < y0 - 300 ||
              std::min(a.y_mm, b.y_mm) > y1 + 300)
            continue;
          const double o1 = side * (band / 2 + 150), o2 = side * (band / 2 + 200);
          auto off = [](const Scene::Sample& s, double d) { return cv::Point2d(s.x_mm - d * std::sin(s.heading_rad), s.y_mm + d * std::cos(s.heading_rad)); };
          const std::vector<cv::Point2d> q = {off(a, o1), off(b, o1), off(b, o2), off(a, o2)};
          if (proj.polygon(q, pieces, poly)) paint.push_back(poly);
        }
    paint_l.fill(paint);
    shape_l.fill(shapes);
  }

  // Dock markers: a bold frame printed on paper (a margin of half the
  // frame around it), or a filled rectangle on the floor (frame_mm 0).
  for (const gen::Marker& mk : layout.markers) {
    auto outline = [&](double inset) {
      std::vector<cv::Point2d> q;
      for (int i = 0; i < 4; ++i) {
        const gen::Pose2 a = mk.corner(i, inset), b = mk.corner((i + 1) % 4, inset);
        const int n = pieces == 1 ? 1 : std::max(2, static_cast<int>(std::hypot(b.x_mm - a.x_mm, b.y_mm - a.y_mm) / 10));
        for (int j = 0; j < n; ++j) q.emplace_back(a.x_mm + (b.x_mm - a.x_mm) * j / n, a.y_mm + (b.y_mm - a.y_mm) * j / n);
      }
      return q;
    };
    std::vector<std::vector<cv::Point2d>> group;
    if (mk.frame_mm > 0) {
      if (proj.polygon(outline(-std::max(10.0, mk.frame_mm / 2)), 1, poly)) {
        group.push_back(poly);
        marker_paper_l.fill_group(group);
      }
      std::vector<cv::Point2d> outer, inner, key;
      if (proj.polygon(outline(0), 1, outer) && proj.polygon(outline(mk.frame_mm), 1, inner)) {
        group = {outer, inner};
        marker_ink_l.fill_group(group);
      }
      // The key: a frame-wide square in the opening's V0 corner, which tells
      // the marker's orientation (a bare frame looks the same turned 180 degrees).
      std::vector<cv::Point2d> kq;
      for (const auto& [u, v] : marker_key_square(mk)) kq.emplace_back(u, v);
      if (proj.polygon(kq, pieces == 1 ? 1 : 4, key)) {
        group = {key};
        marker_ink_l.fill_group(group);
      }
    } else if (proj.polygon(outline(0), 1, poly)) {
      group.push_back(poly);
      marker_ink_l.fill_group(group);
    }
  }

  // Dirt: spots fixed in the plant, `dirt` per 100 x 100 mm cell on average.
  if (dg.dirt > 0) {
    const double cell = 100;
    for (double cx = std::floor(x0 / cell) * cell; cx <= x1; cx += cell)
      for (double cy = std::floor(y0 / cell) * cell; cy <= y1; cy += cell) {
        const auto ix = static_cast<std::uint64_t>(static_cast<std::int64_t>(cx / cell)), iy = static_cast<std::uint64_t>(static_cast<std::int64_t>(cy / cell));
        const double expected = dg.dirt;
        const int count = static_cast<int>(expected) + (unit_hash(dg.seed + 11, ix, iy) < expected - std::floor(expected) ? 1 : 0);
        for (int k = 0; k < count; ++k) {
          const double px = cx + cell * unit_hash(dg.seed + 12, ix * 7 + static_cast<std::uint64_t>(k), iy);
          const double py = cy + cell * unit_hash(dg.seed + 13, ix, iy * 7 + static_cast<std::uint64_t>(k));
          const double rr = 1 + 6 * unit_hash(dg.seed + 14, ix + static_cast<std::uint64_t>(k), iy);
          std::vector<cv::Point2d> q;
          for (int c = 0; c < 8; ++c) q.emplace_back(px + rr * std::cos(c * std::numbers::pi / 4), py + rr * std::sin(c * std::numbers::pi / 4) * 0.7);
          if (proj.polygon(q, 1, poly)) polys.push_back(poly);
        }
      }
    dirt_l.fill(polys);
    polys.clear();
  }

  // Wear: scratches across the tape that lift ink.
  if (dg.wear > 0) {
    for (int gi : candidates) {
      const gen::Glyph& g = scene.glyphs()[static_cast<std::size_t>(gi)];
      if (unit_hash(dg.seed + 21, g.index, 0) > dg.wear) continue;
      const double a = g.pose.heading_rad + std::numbers::pi / 2 + (unit_hash(dg.seed + 22, g.index, 1) - 0.5);
      const double off = (unit_hash(dg.seed + 23, g.index, 2) - 0.5) * layout.tape.glyph_mm();
      const double cx = g.pose.x_mm + off * std::cos(g.pose.heading_rad), cy = g.pose.y_mm + off * std::sin(g.pose.heading_rad);
      const double L = band / 2, w = 0.25 * m;
      const std::vector<cv::Point2d> q = {{cx - L * std::cos(a) - w * std::sin(a), cy - L * std::sin(a) + w * std::cos(a)},
                                          {cx + L * std::cos(a) - w * std::sin(a), cy + L * std::sin(a) + w * std::cos(a)},
                                          {cx + L * std::cos(a) + w * std::sin(a), cy + L * std::sin(a) - w * std::cos(a)},
                                          {cx - L * std::cos(a) + w * std::sin(a), cy - L * std::sin(a) - w * std::cos(a)}};
      if (proj.polygon(q, pieces, poly)) polys.push_back(poly);
    }
    scratch_l.fill(polys);
  }

  // Occluder: a contiguous stretch of tape holding the asked fraction of the
  // tape's pixels, covered by an object lying across it.
  if (dg.occlusion > 0) {
    std::mt19937_64 rng(dg.seed * 977 + 5);
    double total = 0;
    for (const auto& v : visible_s) for (const auto& [s, a] : v) total += a;
    if (total > 0) {
      // Pick the route with the most visible tape.
      std::size_t best = 0;
      double best_a = -1;
      for (std::size_t r = 0; r < visible_s.size(); ++r) {
        double a = 0;
        for (const auto& x : visible_s[r]) a += x.second;
        if (a > best_a) {
          best_a = a;
          best = r;
        }
      }
      auto bins = visible_s[best];
      std::sort(bins.begin(), bins.end());
      const double want = dg.occlusion * total;
      std::vector<double> cum(bins.size() + 1, 0);
      for (std::size_t k = 0; k < bins.size(); ++k) cum[k + 1] = cum[k] + bins[k].second;
      // Start bins from which `want` pixels fit; choose one at random.
      std::vector<std::size_t> starts;
      for (std::size_t k = 0; k < bins.size(); ++k)
        if (cum.back() - cum[k] >= want) starts.push_back(k);
      if (!starts.empty()) {
        const std::size_t k0 = starts[rng() % starts.size()];
        std::size_t k1 = k0;
        while (k1 < bins.size() && cum[k1 + 1] - cum[k0] < want) ++k1;
        // Interpolate the end inside bin k1.
        const double need = want - (cum[k1] - cum[k0]);
        const double frac = k1 < bins.size() && bins[k1].second > 0 ? need / bins[k1].second : 0;
        const double ds = bins.size() > 1 ? (bins.back().first - bins.front().first) / static_cast<double>(bins.size() - 1) : 20;
        const double s_from = bins[k0].first - ds / 2;
        const double s_to = (k1 < bins.size() ? bins[k1].first - ds / 2 : bins.back().first + ds / 2) + frac * ds;
        const auto& geom = layout.routes[best].geometry;
        std::vector<cv::Point2d> left, right;
        const double h = band / 2 + 40;
        const int n = std::max(2, static_cast<int>((s_to - s_from) / 5));
        for (int j = 0; j <= n; ++j) {
          const gen::Pose2 p = geom.pose_at(s_from + (s_to - s_from) * j / n);
          left.emplace_back(p.x_mm - h * std::sin(p.heading_rad), p.y_mm + h * std::cos(p.heading_rad));
          right.emplace_back(p.x_mm + h * std::sin(p.heading_rad), p.y_mm - h * std::cos(p.heading_rad));
        }
        std::vector<cv::Point2d> q = left;
        q.insert(q.end(), right.rbegin(), right.rend());
        if (proj.polygon(q, 1, poly)) polys.push_back(poly);
        occ_l.fill(polys);
        polys.clear();
      }
    }
  }

  // Compose at the output resolution.
  cv::Mat& img = sc.img;
  img.create(out_size, CV_32F);
  {
    const cv::Mat& tile = concrete_tile(o.clutter_seed * 131 + 3);
    cv::Mat& mx = sc.mx;
    cv::Mat& my = sc.my;
    mx.create(out_size, CV_32F);
    my.create(out_size, CV_32F);
    const double texel = 3.0;  // mm per tile pixel
    const float N = static_cast<float>(tile.cols);
    for (int v = 0; v < cam.height; ++v) {
      const float* fx = floor_x.ptr<float>(v);
      const float* fy = floor_y.ptr<float>(v);
      float* a = mx.ptr<float>(v);
      float* b = my.ptr<float>(v);
      for (int u = 0; u < cam.width; ++u) {
        const float x = static_cast<float>(fx[u] / texel), y = static_cast<float>(fy[u] / texel);
        a[u] = x - N * std::floor(x / N);
        b[u] = y - N * std::floor(y / N);
      }
    }
    cv::Mat& tex = sc.tex;
    cv::remap(tile, tex, mx, my, cv::INTER_LINEAR, cv::BORDER_WRAP);
    cv::addWeighted(tex, o.floor_texture, tex, 0, o.floor_grey, img);
  }
  auto blend = [&](const Layer& l, double grey) {
    const cv::Mat c = l.coverage(out_size, S);
    if (c.empty()) return c;
    // img = img (1 - c) + grey c, in place.
    for (int v = 0; v < img.rows; ++v) {
      float* a = img.ptr<float>(v);
      const float* k = c.ptr<float>(v);
      for (int u = 0; u < img.cols; ++u) a[u] += (static_cast<float>(grey) - a[u]) * k[u];
    }
    return c;
  };
  blend(paint_l, 215);
  blend(shape_l, 70);
  blend(marker_paper_l, o.paper_grey);
  blend(marker_ink_l, o.ink_grey);
  const double paper = light_on_dark ? o.ink_grey : o.paper_grey - 30 * dg.wear;
  const double ink = light_on_dark ? o.paper_grey : o.ink_grey + 90 * dg.wear;
  const cv::Mat band_c = blend(band_l, paper);
  {
    cv::Mat c = ink_l.coverage(out_size, S);
    if (!c.empty()) {
      const cv::Mat scr = scratch_l.coverage(out_size, S);
      for (int v = 0; v < img.rows; ++v) {
        float* a = img.ptr<float>(v);
        const float* k = c.ptr<float>(v);
        const float* q = scr.empty() ? nullptr : scr.ptr<float>(v);
        for (int u = 0; u < img.cols; ++u) {
          const float cov = q ? k[u] * (1 - q[u]) : k[u];
          a[u] += (static_cast<float>(ink) - a[u]) * cov;
        }
      }
    }
  }
  blend(dirt_l, 70);
  const cv::Mat occ_c = blend(occ_l, 45);
  if (!band_c.empty()) {
    st.tape_pixels = cv::sum(band_c)[0];
    if (!occ_c.empty()) st.occluded_tape_pixels = cv::sum(band_c.mul(occ_c))[0];
  }
  img.setTo(o.wall_grey, sky);

  // Illumination on the floor: shadow bands (floor coordinates), gradient
  // and specular spot (image coordinates).
  std::mt19937_64 rng(dg.seed);
  std::uniform_real_distribution<double> U(0, 1);
  if (dg.shadow_bands > 0) {
    const double ang = 2 * std::numbers::pi * U(rng);
    const double ca = std::cos(ang), sa = std::sin(ang);
    std::vector<double> centres;
    double hit[3];
    const bool centre_ok = view.floor_at_pixel(cam.cx, cam.cy, hit);
    const double c0 = centre_ok ? hit[0] * ca + hit[1] * sa : 0;
    for (int k = 0; k < dg.shadow_bands; ++k) centres.push_back(c0 + (U(rng) - 0.5) * 1500);
    cv::Mat shade(out_size, CV_32F);
    for (int v = 0; v < cam.height; ++v)
      for (int u = 0; u < cam.width; ++u) {
        const double t = floor_x.at<float>(v, u) * ca + floor_y.at<float>(v, u) * sa;
        double f = 1;
        for (double c : centres) {
          const double d = std::abs(t - c) - dg.shadow_width_mm / 2;
          const double edge = std::clamp(0.5 - d / 20.0, 0.0, 1.0);  // 20 mm penumbra
          f *= 1 - dg.shadow_depth * edge;
        }
        shade.at<float>(v, u) = static_cast<float>(f);
      }
    img = img.mul(shade);
  }
  if (dg.gradient > 0) {
    const double a = dg.gradient_deg * std::numbers::pi / 180, ca = std::cos(a), sa = std::sin(a);
    const double span = std::abs(ca) * cam.width + std::abs(sa) * cam.height;
    cv::Mat g(out_size, CV_32F);
    for (int v = 0; v < cam.height; ++v)
      for (int u = 0; u < cam.width; ++u) {
        const double t = ((u - cam.width / 2.0) * ca + (v - cam.height / 2.0) * sa) / span + 0.5;  // 0..1 along the direction
        g.at<float>(v, u) = static_cast<float>(1 - dg.gradient * t);
      }
    img = img.mul(g);
  }
  if (dg.specular > 0) {
    const double su = cam.width * (0.2 + 0.6 * U(rng)), sv = cam.height * (0.2 + 0.6 * U(rng));
    cv::Mat spot(out_size, CV_32F);
    const double r2 = dg.specular_radius_px * dg.specular_radius_px;
    for (int v = 0; v < cam.height; ++v)
      for (int u = 0; u < cam.width; ++u)
        spot.at<float>(v, u) = static_cast<float>(dg.specular * std::exp(-((u - su) * (u - su) + (v - sv) * (v - sv)) / (2 * r2)));
    img += spot;
  }
  // Optics.
  if (dg.blur_sigma_px > 0) cv::GaussianBlur(img, img, cv::Size(), dg.blur_sigma_px);
  if (dg.motion_blur_px > 0.5) cv::filter2D(img, img, -1, motion_blur_kernel(dg.motion_blur_px, dg.motion_blur_deg), cv::Point(-1, -1), 0, cv::BORDER_REFLECT);
  if (dg.vignetting > 0) {
    cv::Mat g(out_size, CV_32F);
    const double rc2 = (cam.width * cam.width + cam.height * cam.height) / 4.0;
    for (int v = 0; v < cam.height; ++v)
      for (int u = 0; u < cam.width; ++u) {
        const double r2 = (u - cam.cx) * (u - cam.cx) + (v - cam.cy) * (v - cam.cy);
        g.at<float>(v, u) = static_cast<float>(1 - dg.vignetting * std::min(1.0, r2 / rc2));
      }
    img = img.mul(g);
  }
  // Sensor.
  if (dg.gain != 1) img *= dg.gain;
  if (dg.noise_sigma > 0) {
    cv::Mat n(out_size, CV_32F);
    cv::RNG crng(dg.seed * 7919 + 1);
    crng.fill(n, cv::RNG::NORMAL, 0.0, dg.noise_sigma);
    img += n;
  }
  cv::max(img, 0.0, img);
  cv::min(img, 255.0, img);
  if (dg.gamma != 1) {
    img /= 255.0;
    cv::pow(img, dg.gamma, img);
    img *= 255.0;
  }
  cv::Mat out;
  img.convertTo(out, CV_8U);
  if (dg.jpeg_quality > 0) {
    std::vector<unsigned char> buf;
    cv::imencode(".jpg", out, buf, {cv::IMWRITE_JPEG_QUALITY, dg.jpeg_quality});
    out = cv::imdecode(buf, cv::IMREAD_GRAYSCALE);
  }
  st.time_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  if (stats) *stats = st;
  return out;
}

}  // namespace guidepath::render
