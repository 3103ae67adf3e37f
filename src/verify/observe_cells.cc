// verify, per frame: the fix's homography refitted on the glyphs that sit on
// their cells, then every layout cell in view read where it must be.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "common/error.h"
#include "render/installation.h"
#include "verify/verify_impl.h"

namespace guidepath::verify {

namespace {

cv::Point2d apply(const cv::Matx33d& H, const cv::Point2d& p) {
  const cv::Vec3d v = H * cv::Vec3d(p.x, p.y, 1);
  return {v[0] / v[2], v[1] / v[2]};
}

std::int64_t grid_key(double x, double y, double cell) {
  const auto cx = static_cast<std::int64_t>(std::floor(x / cell)), cy = static_cast<std::int64_t>(std::floor(y / cell));
  return (cx << 32) ^ (cy & 0xffffffff);
}

}  // namespace

const char* cell_code_name(CellCode c) {
  switch (c) {
    case CellCode::ok: return "ok";
    case CellCode::misread: return "misread";
    case CellCode::turned: return "turned";
    case CellCode::unreadable: return "unreadable";
    case CellCode::no_tape: return "no tape";
  }
  return "?";
}

void VerifyOptions::check() const {
  if (!(shift_tolerance_mm > 0 && shift_tolerance_mm < 50)) throw_input_error("--shift-tolerance-mm", "must be in (0, 50) mm");
  if (!(min_tape_contrast > 0 && min_tape_contrast < 200)) throw_input_error("min_tape_contrast", "must be in (0, 200)");
  if (min_views < 1 || min_views > 1000) throw_input_error("--min-views", "must be 1..1000");
  if (max_frames_listed < 1) throw_input_error("max_frames_listed", "must be at least 1");
}

std::array<cv::Point2d, 4> Verifier::Impl::floor_corners(const Cell& c, double inflate_modules) const {
  const double m = layout.tape.module_mm, half = layout.tape.glyph_modules / 2.0 + inflate_modules;
  static const double cc[4][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  const double ct = std::cos(c.pose.heading_rad), sn = std::sin(c.pose.heading_rad);
  std::array<cv::Point2d, 4> out;
  for (int k = 0; k < 4; ++k) {
    const double u = (cc[k][0] * 2 * half - half) * m, v = (half - cc[k][1] * 2 * half) * m;
    out[static_cast<std::size_t>(k)] = {c.pose.x_mm + u * ct - v * sn, c.pose.y_mm + u * sn + v * ct};
  }
  return out;
}

bool Verifier::Impl::pixel_of(const cv::Matx33d& image_from_floor, const cv::Point2d& floor, cv::Point2d& px) const {
  const cv::Vec3d v = image_from_floor * cv::Vec3d(floor.x, floor.y, 1);
  if (v[2] <= 0) return false;
  px = {v[0] / v[2], v[1] / v[2]};
  if (camera && camera->distorted()) {
    const double x = (px.x - camera->cx) / camera->fx, y = (px.y - camera->cy) / camera->fy;
    camera->pixel_from_normalized(x, y, px.x, px.y);
  }
  return true;
}

Verifier::Verifier(const gen::Layout& layout, std::optional<Camera> camera, VerifyOptions options) : impl_(std::make_unique<Impl>()) {
  options.check();
  impl_->layout = layout;
  impl_->camera = std::move(camera);
  impl_->options = options;
  // The tape read, not the nearest one: verify observes the cells of the
  // tape whose glyphs it read, near a crossing too.
  decode::DecodeOptions dopt;
  dopt.nearest_route = false;
  // Fixes from the tape in full view: a defect at the image's edge read
  // through the border cells only adds disagreements to the frame (the
  // faulty drive's frame 177 lost its fix so, and with it the view of a
  // foreign strip's far end); verify reads every cell in view itself.
  dopt.fill_clipped_min_differ = 0;
  impl_->decoder = std::make_unique<decode::Decoder>(impl_->layout, impl_->camera, dopt);
  const double pitch = layout.tape.pitch_mm();
  const auto glyphs = gen::layout_glyphs(impl_->layout);
  for (std::size_t r = 0; r < impl_->layout.routes.size(); ++r) {
    const auto& route = impl_->layout.routes[r];
    impl_->route_first.push_back(impl_->cells.size());
    for (std::uint64_t k = 0; k < route.count; ++k) {
      Cell c;
      c.route = static_cast<int>(r);
      c.index = route.first_index + k;
      c.s_mm = route.s_of(c.index, pitch);
      c.pose = route.geometry.pose_at(c.s_mm);
      c.printed = !route.is_omitted(c.index);
      impl_->cells.push_back(c);
    }
  }
  for (const auto& g : glyphs) {
    Cell& c = impl_->cells[impl_->route_first[static_cast<std::size_t>(g.route)] + (g.index - impl_->layout.routes[static_cast<std::size_t>(g.route)].first_index)];
    c.bit = g.bit;
  }
  impl_->grid_mm = std::max(100.0, 4 * pitch);
  for (std::size_t k = 0; k < impl_->cells.size(); ++k)
    impl_->grid[grid_key(impl_->cells[k].pose.x_mm, impl_->cells[k].pose.y_mm, impl_->grid_mm)].push_back(k);
  impl_->strips = render::layout_strips(impl_->layout, options.page);
}

Verifier::~Verifier() = default;

const gen::Layout& Verifier::layout() const { return impl_->layout; }

std::vector<std::pair<int, decode::Decoder::Prior>> Verifier::priors(const std::vector<FrameResult>& frames) const {
  std::vector<const FrameResult*> order;
  for (const auto& f : frames) order.push_back(&f);
  std::sort(order.begin(), order.end(), [](const FrameResult* a, const FrameResult* b) { return a->frame < b->frame; });
  const double pitch = impl_->layout.tape.pitch_mm();
  std::vector<std::pair<int, decode::Decoder::Prior>> out;
  for (std::size_t k = 0; k < order.size(); ++k) {
    if (order[k]->fix) continue;
    const FrameResult *a = nullptr, *b = nullptr;
    for (std::size_t j = k; j-- > 0;)
      if (order[j]->fix) {
        a = order[j];
        break;
      }
    for (std::size_t j = k + 1; j < order.size(); ++j)
      if (order[j]->fix) {
        b = order[j];
        break;
      }
    const int f = order[k]->frame;
    decode::Decoder::Prior p;
    if (a && b && a->route == b->route) {
      // Between two fixes: linear in frame number, the radius grows with
      // the distance to the nearer fix (speed changes) but stays tight.
      const double t = static_cast<double>(f - a->frame) / (b->frame - a->frame);
      const double step = std::abs(b->s_mm - a->s_mm) / (b->frame - a->frame);
      p.route = impl_->layout.routes[static_cast<std::size_t>(a->route)].id;
      p.s_mm = a->s_mm + t * (b->s_mm - a->s_mm);
      p.radius_mm = 2 * pitch + 0.25 * step * std::min(f - a->frame, b->frame - f);
    } else if (a || b) {
      // At an end of the drive (or across a change of route): from the
      // nearer fix and the speed its neighbours show, with a wider radius.
      const FrameResult* n = a && b ? (f - a->frame <= b->frame - f ? a : b) : a ? a : b;
      // The speed from another fix within ten frames of it.
      double step = 0;
      const auto at = std::lower_bound(order.begin(), order.end(), n, [](const FrameResult* x, const FrameResult* y) { return x->frame < y->frame; });
      const std::ptrdiff_t i0 = at - order.begin();
      for (std::ptrdiff_t d = 1; d <= 10 && step == 0; ++d)
        for (const std::ptrdiff_t j : {i0 - d, i0 + d}) {
          if (j < 0 || j >= static_cast<std::ptrdiff_t>(order.size())) continue;
          const FrameResult* m = order[static_cast<std::size_t>(j)];
          if (m->fix && m->route == n->route && m->frame != n->frame) {
            step = (m->s_mm - n->s_mm) / (m->frame - n->frame);
            break;
          }
        }
      p.route = impl_->layout.routes[static_cast<std::size_t>(n->route)].id;
      p.s_mm = n->s_mm + step * (f - n->frame);
      p.radius_mm = 2 * pitch + 0.5 * std::abs(step * (f - n->frame));
    } else {
      continue;
    }
    if (p.radius_mm > 20 * pitch) continue;  // too far from any fix to help
    out.push_back({f, p});
  }
  return out;
}

FrameResult Verifier::observe(int frame, const std::string& name, const cv::Mat& image, const decode::Decoder::Prior* prior) const {
  const Impl& I = *impl_;
  const gen::Layout& layout = I.layout;
  FrameResult out;
  out.frame = frame;
  out.name = name;
  const auto t0 = std::chrono::steady_clock::now();
  const decode::Fix fix = prior ? I.decoder->decode_near(image, *prior) : I.decoder->decode(image);
  out.decode_ms = fix.time_ms;
  struct Stopwatch {
    std::chrono::steady_clock::time_point t0;
    double& out;
    ~Stopwatch() { out = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count(); }
  } stopwatch{t0, out.observe_ms};
  if (fix.status != "fix") {
    out.reason = fix.reason;
    return out;
  }
  out.fix = true;
  out.from_prior = prior != nullptr;
  out.route = fix.route_index;
  out.s_mm = fix.s_mm;
  // The frame's grey as the decoder read it; inverted into a buffer of its
  // own (an 8-bit grey frame's grey is the caller's pixels).
  cv::Mat grey;
  if (!decode::frame_grey(image, grey)) {
    out.reason = "image with " + std::to_string(image.channels()) + " channels";
    return out;
  }
  if (layout.tape.polarity == "light-on-dark") {
    cv::Mat inverted;
    cv::bitwise_not(grey, inverted);
    grey = inverted;
  }
  const double pitch = layout.tape.pitch_mm(), band = layout.tape.band_mm(), m = layout.tape.module_mm;
  auto undistort = [&](const cv::Point2d& p) {
    if (!I.camera) return p;
    double xn, yn;
    I.camera->normalized_from_pixel(p.x, p.y, xn, yn);
    return cv::Point2d(I.camera->fx * xn + I.camera->cx, I.camera->fy * yn + I.camera->cy);
  };
  // The cell a floor point lies in: nearest route within half a band.
  auto cell_at = [&](const cv::Point2d& f, double& delta_mm) -> const Cell* {
    const Cell* best = nullptr;
    double best_lat = band / 2;
    for (std::size_t r = 0; r < layout.routes.size(); ++r) {
      const auto& route = layout.routes[r];
      const gen::TrackPoint tp = route.geometry.project(f.x, f.y);
      if (std::abs(tp.lateral_mm) >= best_lat) continue;
      const double k = std::round((tp.s_mm - route.offset_mm) / pitch);
      if (k < 0 || k >= static_cast<double>(route.count)) continue;
      const Cell& c = I.cell(static_cast<int>(r), route.first_index + static_cast<std::uint64_t>(k));
      best = &c;
      best_lat = std::abs(tp.lateral_mm);
      delta_mm = tp.s_mm - c.s_mm;
    }
    return best;
  };
  // Refit on the detected glyphs' corners, each paired with its cell's.
  const cv::Matx33d H = fix.floor_from_image, Hinv = H.inv();
  std::vector<cv::Point2d> img_pts, floor_pts;
  struct Paired {
    const Cell* cell;
    cv::Point2d centre;
  };
  std::vector<Paired> paired;
  for (const auto& g : fix.glyphs) {
    if (g.sampled) continue;
    const cv::Point2d c = undistort(g.centre);
    double delta = 0;
    const Cell* cell = cell_at(apply(H, c), delta);
    if (!cell || std::abs(delta) > 0.3 * pitch) continue;
    const auto fc = I.floor_corners(*cell);
    std::array<cv::Point2d, 4> pred, gc;
    for (int k = 0; k < 4; ++k) {
      pred[static_cast<std::size_t>(k)] = apply(Hinv, fc[static_cast<std::size_t>(k)]);
      gc[static_cast<std::size_t>(k)] = undistort(g.corners[static_cast<std::size_t>(k)]);
    }
    int rot = 0;
    double best = 1e300;
    for (int r = 0; r < 4; ++r) {
      double d = 0;
      for (int k = 0; k < 4; ++k) d += cv::norm(gc[static_cast<std::size_t>((k + r) % 4)] - pred[static_cast<std::size_t>(k)]);
      if (d < best) {
        best = d;
        rot = r;
      }
    }
    for (int k = 0; k < 4; ++k) {
      img_pts.push_back(gc[static_cast<std::size_t>((k + rot) % 4)]);
      floor_pts.push_back(fc[static_cast<std::size_t>(k)]);
    }
    paired.push_back({cell, c});
  }
  cv::Matx33d Hr = H;
  if (img_pts.size() >= 16) {
    std::vector<unsigned char> inliers;
    const cv::Mat R = cv::findHomography(img_pts, floor_pts, cv::RANSAC, std::min(0.15 * m, 1.0), inliers, 5000, 0.999);
    if (!R.empty()) {
      std::vector<cv::Point2d> fi, ii;
      for (std::size_t k = 0; k < inliers.size(); ++k)
        if (inliers[k]) {
          ii.push_back(img_pts[k]);
          fi.push_back(floor_pts[k]);
        }
      if (ii.size() >= 8) {
        const cv::Mat G = cv::findHomography(ii, fi, 0);
        if (!G.empty()) Hr = cv::Matx33d(G);
      }
    }
  }
  out.floor_from_image = Hr;
  double s_lo = 1e300, s_hi = -1e300;
  for (const auto& p : paired)
    if (p.cell->route == fix.route_index) {
      s_lo = std::min(s_lo, p.cell->s_mm);
      s_hi = std::max(s_hi, p.cell->s_mm);
    }
  // Each detected glyph's offset along the track from its cell.
  for (const auto& p : paired) {
    double delta = 0;
    const Cell* cell = cell_at(apply(Hr, p.centre), delta);
    if (cell && std::abs(delta) < 0.45 * pitch) out.shifts.push_back({cell->route, cell->index, delta});
  }
  // Every printed cell in view, read where the layout puts it.
  const cv::Matx33d Hf = Hr.inv();
  std::vector<cv::Point2d> fp;
  for (const auto& c : {cv::Point2d(0, 0), cv::Point2d(grey.cols - 1.0, 0), cv::Point2d(grey.cols - 1.0, grey.rows - 1.0), cv::Point2d(0, grey.rows - 1.0)})
    fp.push_back(apply(Hr, undistort(c)));
  double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
  for (const auto& p : fp) {
    x0 = std::min(x0, p.x);
    y0 = std::min(y0, p.y);
    x1 = std::max(x1, p.x);
    y1 = std::max(y1, p.y);
  }
  // A forward view reaches far: cells farther than 3 m are too small anyway.
  const cv::Point2d centre = apply(Hr, undistort(cv::Point2d(grey.cols / 2.0, grey.rows / 2.0)));
  x0 = std::max(x0, centre.x - 3000);
  y0 = std::max(y0, centre.y - 3000);
  x1 = std::min(x1, centre.x + 3000);
  y1 = std::min(y1, centre.y + 3000);
  struct Read {
    const Cell* cell;
    decode::CellRead r;
    bool tape;
  };
  std::vector<Read> reads;
  std::vector<double> contrasts;
  const int M = layout.tape.glyph_modules;
  for (double gx = std::floor(x0 / I.grid_mm) * I.grid_mm; gx <= x1; gx += I.grid_mm)
    for (double gy = std::floor(y0 / I.grid_mm) * I.grid_mm; gy <= y1; gy += I.grid_mm) {
      const auto it = I.grid.find(grid_key(gx + 1e-6, gy + 1e-6, I.grid_mm));
      if (it == I.grid.end()) continue;
      for (std::size_t ci : it->second) {
        const Cell& c = I.cells[ci];
        if (!c.printed) continue;
        // Only the route the frame was fixed on, and only as far as the
        // glyphs it was fitted on (plus two cells): elsewhere the one-tape
        // homography extrapolates (other tapes in view get their own frames).
        if (c.route != fix.route_index || c.s_mm < s_lo - 2 * pitch || c.s_mm > s_hi + 2 * pitch) continue;
        const auto fc = I.floor_corners(c);
        std::array<cv::Point2d, 4> q;
        bool ok = true;
        for (int k = 0; k < 4 && ok; ++k) {
          ok = I.pixel_of(Hf, fc[static_cast<std::size_t>(k)], q[static_cast<std::size_t>(k)]);
          const auto& p = q[static_cast<std::size_t>(k)];
          ok = ok && p.x >= 2 && p.y >= 2 && p.x <= grey.cols - 3 && p.y <= grey.rows - 3;
        }
        if (!ok) continue;
        const double module_px = std::min(cv::norm(q[1] - q[0]), cv::norm(q[3] - q[0])) / M;
        if (module_px < 2) continue;
        // A module's margin inside the image: cut or vignetted cells are not judged.
        bool inside = true;
        for (const auto& p : q) inside = inside && p.x >= module_px && p.y >= module_px && p.x <= grey.cols - 1 - module_px && p.y <= grey.rows - 1 - module_px;
        if (!inside) continue;
        // The refitted homography puts cells within a fraction of a module: align within half a module.
        Read rd{&c, I.decoder->read_cell(grey, q, 0, 2), false};
        // Tape test: the band's paper margins against the floor beside the band.
        const std::vector<cv::Point2f> canon = {{0, 0}, {static_cast<float>(M), 0}, {static_cast<float>(M), static_cast<float>(M)}, {0, static_cast<float>(M)}};
        std::vector<cv::Point2f> qi(q.begin(), q.end());
        const cv::Matx33d G = cv::getPerspectiveTransform(canon, qi);
        const double margin_rows = (layout.tape.band_modules - M) / 2.0;
        double in = 0, outside = 0;
        int ni = 0, no = 0;
        for (double u = 0.5; u < M; u += 1) {
          for (double v : {-margin_rows / 2, M + margin_rows / 2}) {
            const cv::Point2d p = apply(G, cv::Point2d(u, v));
            if (p.x < 1 || p.y < 1 || p.x >= grey.cols - 2 || p.y >= grey.rows - 2) continue;
            in += grey.at<unsigned char>(static_cast<int>(p.y), static_cast<int>(p.x));
            ++ni;
          }
          for (double v : {-margin_rows - 2.0, M + margin_rows + 2.0}) {
            const cv::Point2d p = apply(G, cv::Point2d(u, v));
            if (p.x < 1 || p.y < 1 || p.x >= grey.cols - 2 || p.y >= grey.rows - 2) continue;
            outside += grey.at<unsigned char>(static_cast<int>(p.y), static_cast<int>(p.x));
            ++no;
          }
        }
        rd.tape = ni > 0 && no > 0 && in / ni - outside / no >= I.options.min_tape_contrast;
        if (rd.r.present && rd.r.glyph.confidence >= 0.5) contrasts.push_back(rd.r.contrast);
        reads.push_back(rd);
      }
    }
  double typical = 60;
  if (!contrasts.empty()) {
    std::nth_element(contrasts.begin(), contrasts.begin() + static_cast<std::ptrdiff_t>(contrasts.size() / 2), contrasts.end());
    typical = contrasts[contrasts.size() / 2];
  }
  const double min_contrast = std::max(15.0, 0.35 * typical);
  const double min_conf = decode::DecodeOptions{}.min_confidence;
  bool any_bad = false;
  for (const auto& rd : reads) {
    CellObservation o{rd.cell->route, rd.cell->index, CellCode::ok, -1};
    const bool glyph = rd.r.present && rd.r.contrast >= min_contrast;
    if (!glyph && !rd.tape) o.code = CellCode::no_tape;
    else if (glyph && rd.r.turned) o.code = CellCode::turned;
    else if (!glyph || rd.r.glyph.confidence < min_conf) o.code = CellCode::unreadable;
    else {
      o.bit = rd.r.glyph.bit;
      o.code = o.bit == rd.cell->bit ? CellCode::ok : CellCode::misread;
    }
    any_bad = any_bad || o.code != CellCode::ok;
    out.cells.push_back(o);
  }
  if (any_bad) {
    out.thumb_scale = std::min(1.0, 640.0 / std::max(grey.cols, grey.rows));
    cv::resize(grey, out.thumbnail, cv::Size(), out.thumb_scale, out.thumb_scale, cv::INTER_AREA);
  }
  return out;
}

}  // namespace guidepath::verify
