#include "render/plan.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "common/error.h"
#include "common/msequence.h"
#include "common/window_profile.h"
#include "render/truth.h"

namespace guidepath::render {

void PlanOptions::check() const {
  if (step_mm < 0) throw_input_error("--step-mm", "must be positive");
  if (!(target_module_px > 0 && target_module_px < 100)) throw_input_error("--target-px", "must be in (0, 100)");
  if (!(max_foreign_match > 0 && max_foreign_match < 1)) throw_input_error("--foreign-limit", "must be in (0, 1), as decode's");
  if (!(max_wrong_fix > 0 && max_wrong_fix < 1) || !(sure_glyph_error > 0 && sure_glyph_error < 1))
    throw_input_error("plan", "max_wrong_fix and sure_glyph_error must be in (0, 1)");
}

int window_distance(const gen::Layout& layout, int k) {
  if (k < layout.order) return -1;
  return guidepath::window_distance(layout.sequence(), k);
}

namespace {

TrackPose base_pose(const Camera& camera, const std::string& route, double s, const PlanOptions& o) {
  const CameraMount m = camera.mount.value_or(CameraMount{0, 90, 0});
  if (!camera.mount) throw_input_error(camera.source, "plan needs the camera's mount (height_mm, pitch_deg, roll_deg) in the camera file, or --height/--pitch");
  TrackPose t;
  t.route = route;
  t.s_mm = s;
  t.lateral_mm = o.lateral_mm;
  t.yaw_deg = o.yaw_deg;
  t.height_mm = m.height_mm;
  t.pitch_deg = m.pitch_deg;
  t.roll_deg = m.roll_deg;
  return t;
}

}  // namespace

PlanReport plan_camera(const Scene& scene, const Camera& camera, const FloorShape& floor, const PlanOptions& o) {
  o.check();
  const gen::Layout& layout = scene.layout();
  PlanReport rep;
  rep.order = layout.order;
  rep.module_mm = layout.tape.module_mm;
  rep.min_glyphs = 1 << 30;
  rep.min_module_px = 1e300;
  const double pitch = layout.tape.pitch_mm();
  // What the decoder's acceptance rule needs (window_match.cc): rule (b) over
  // the sequence's period, rule (c) over the layout's glyphs (a chain's
  // direction is known from its E glyphs, so each glyph is one placement).
  for (const auto& route : layout.routes) rep.glyphs_in_layout += route.count;
  rep.foreign_reads = foreign_min_reads(static_cast<double>(rep.glyphs_in_layout), o.max_foreign_match);
  rep.foreign_reads_one_error = foreign_min_reads(static_cast<double>(rep.glyphs_in_layout), o.max_foreign_match, 1);
  rep.wrong_fix_reads = wrong_fix_min_reads(layout.sequence(), o.sure_glyph_error, o.max_wrong_fix);
  rep.fix_reads = std::max(rep.wrong_fix_reads >= 0 ? rep.wrong_fix_reads : 2 * layout.order, rep.foreign_reads);
  for (std::size_t r = 0; r < layout.routes.size(); ++r) {
    const auto& route = layout.routes[r];
    if (!o.route.empty() && route.id != o.route) continue;
    RoutePlan rp;
    rp.id = route.id;
    rp.min_glyphs = 1 << 30;
    rp.min_module_px = 1e300;
    const double L = route.geometry.length_mm();
    // A quarter pitch by default, so that every phase of the glyphs under
    // the camera is met.
    const double step = std::max(o.step_mm > 0 ? o.step_mm : pitch / 4, L / 2000);
    for (double s = 0; s <= L; s += step) {
      const CameraPose pose = camera_pose_from_track(layout, floor, base_pose(camera, route.id, s, o), "plan");
      const ViewGeometry view(camera, pose, floor);
      // Skip positions whose view runs past an open route's end: there the
      // count reflects the end of the tape, not the mounting.
      if (!route.geometry.closed()) {
        bool past_end = false;
        for (const auto& q : view_footprint(view, 6)) {
          const gen::TrackPoint tp = route.geometry.project(q.x, q.y);
          if (tp.s_mm <= 1e-6 || tp.s_mm >= L - 1e-6) past_end = true;
        }
        if (past_end) continue;
      }
      // Cells left out at crossings are not the camera's fault: count cells.
      const VisibleGlyphs vis = visible_glyphs(scene, view, static_cast<int>(r), true);
      const int cells = static_cast<int>(vis.glyphs.size());
      // The decoder needs fix_reads glyphs: the module that matters is the
      // smallest among the fix_reads best-resolved ones.
      std::vector<double> px = vis.module_px;
      std::sort(px.rbegin(), px.rend());
      const double needed_px = px.empty() ? 0 : px[std::min(px.size(), static_cast<std::size_t>(rep.fix_reads)) - 1];
      if (cells > 0) rp.min_module_any_px = rp.min_module_any_px > 0 ? std::min(rp.min_module_any_px, vis.min_module_px) : vis.min_module_px;
      ++rp.positions;
      if (cells < rp.min_glyphs) {
        rp.min_glyphs = cells;
        rp.s_at_min_mm = s;
      }
      rp.max_glyphs = std::max(rp.max_glyphs, cells);
      if (cells > 0 && needed_px < rp.min_module_px) {
        rp.min_module_px = needed_px;
        rp.s_at_min_module_mm = s;
      }
    }
    if (rp.positions == 0) {
      // The route is shorter than the view: evaluate its middle.
      const CameraPose pose = camera_pose_from_track(layout, floor, base_pose(camera, route.id, L / 2, o), "plan");
      const VisibleGlyphs vis = visible_glyphs(scene, ViewGeometry(camera, pose, floor), static_cast<int>(r), true);
      rp.positions = 1;
      rp.min_glyphs = rp.max_glyphs = static_cast<int>(vis.glyphs.size());
      rp.s_at_min_mm = L / 2;
      rp.min_module_px = rp.min_module_any_px = vis.min_module_px;
    }
    if (rp.min_module_px > 1e299) rp.min_module_px = 0;
    if (rp.min_glyphs < rep.min_glyphs) {
      rep.min_glyphs = rp.min_glyphs;
      rep.worst_route = rp.id;
      rep.worst_s_mm = rp.s_at_min_mm;
    }
    if (rp.min_module_px > 0) rep.min_module_px = std::min(rep.min_module_px, rp.min_module_px);
    if (rp.min_module_any_px > 0)
      rep.min_module_any_px = rep.min_module_any_px > 0 ? std::min(rep.min_module_any_px, rp.min_module_any_px) : rp.min_module_any_px;
    rep.routes.push_back(rp);
  }
  if (rep.routes.empty()) throw_input_error("--route", "no route '" + o.route + "' in the layout");
  if (rep.min_module_px > 1e299) rep.min_module_px = 0;
  rep.sees_n = rep.min_glyphs >= layout.order;
  rep.sees_2n = rep.min_glyphs >= 2 * layout.order;
  rep.sees_fix = rep.min_glyphs >= rep.fix_reads;
  rep.d_k = window_distance(layout, rep.min_glyphs);
  // Module px grows with the module, glyphs in view shrink with it.
  if (rep.min_module_px > 0) rep.module_lo_mm = rep.module_mm * o.target_module_px / rep.min_module_px;
  if (rep.min_glyphs > 0) rep.module_hi_mm = rep.module_mm * rep.min_glyphs / static_cast<double>(rep.fix_reads);
  const CameraPose worst = camera_pose_from_track(layout, floor, base_pose(camera, rep.worst_route, rep.worst_s_mm, o), "plan");
  rep.footprint = view_footprint(ViewGeometry(camera, worst, floor));
  if (o.try_turned && camera.mount && camera.mount->pitch_deg >= 80) {
    PlanOptions turned = o;
    turned.try_turned = false;
    turned.yaw_deg = std::remainder(o.yaw_deg + 90, 360);
    const PlanReport t = plan_camera(scene, camera, floor, turned);
    if (t.min_glyphs > rep.min_glyphs) {
      rep.turned_yaw_deg = turned.yaw_deg;
      rep.turned_min_glyphs = t.min_glyphs;
      rep.turned_sees_fix = t.sees_fix;
    }
  }
  return rep;
}

nlohmann::json PlanReport::to_json() const {
  nlohmann::json routes_j = nlohmann::json::array();
  for (const auto& r : routes)
    routes_j.push_back({{"id", r.id}, {"min_glyphs", r.min_glyphs}, {"max_glyphs", r.max_glyphs}, {"s_at_min_mm", r.s_at_min_mm},
                        {"min_module_px", r.min_module_px}, {"min_module_any_px", r.min_module_any_px},
                        {"s_at_min_module_mm", r.s_at_min_module_mm}, {"positions", r.positions}});
  nlohmann::json fp = nlohmann::json::array();
  for (const auto& p : footprint) fp.push_back({p.x, p.y});
  return {{"format", "guidepath-plan/1"}, {"order", order}, {"module_mm", module_mm}, {"min_glyphs_in_view", min_glyphs},
          {"min_module_px", min_module_px}, {"min_module_any_px", min_module_any_px}, {"sees_n", sees_n}, {"sees_2n", sees_2n}, {"window_distance", d_k},
          {"glyphs_for_fix",
           {{"needed", fix_reads}, {"in_view", sees_fix}, {"wrong_fix_bound", wrong_fix_reads >= 0 ? nlohmann::json(wrong_fix_reads) : nlohmann::json(nullptr)},
            {"foreign_tape", foreign_reads}, {"foreign_tape_one_misread", foreign_reads_one_error}, {"glyphs_in_layout", glyphs_in_layout}}},
          {"turned", std::isnan(turned_yaw_deg) ? nlohmann::json(nullptr)
                                                 : nlohmann::json{{"yaw_deg", turned_yaw_deg}, {"min_glyphs_in_view", turned_min_glyphs}, {"sees_fix", turned_sees_fix}}},
          {"module_range_mm", {module_lo_mm, module_hi_mm}}, {"worst", {{"route", worst_route}, {"s_mm", worst_s_mm}}},
          {"routes", routes_j}, {"footprint_mm", fp}};
}

std::string PlanReport::summary() const {
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(2);
  s << "order " << order << ", module " << module_mm << " mm (pitch " << module_mm * 8 << " mm)\n";
  for (const auto& r : routes)
    s << "route " << r.id << ": " << r.min_glyphs << ".." << r.max_glyphs << " whole glyphs in view (fewest at s = " << r.s_at_min_mm
      << " mm), smallest module " << r.min_module_px << " px among the " << fix_reads << " best-resolved (at s = " << r.s_at_min_module_mm << " mm; "
      << r.min_module_any_px << " px over all), " << r.positions << " positions\n";
  s << "worst case: " << min_glyphs << " glyphs in view on route " << worst_route << " at s = " << worst_s_mm << " mm; smallest module "
    << min_module_px << " px among the " << fix_reads << " best-resolved glyphs (" << min_module_any_px << " px over all)\n";
  s << "a fix needs " << fix_reads << " glyphs read, none misread: ";
  if (wrong_fix_reads >= 0)
    s << wrong_fix_reads << " for the wrong-fix bound";
  else
    s << "2n = " << 2 * order << " (the wrong-fix bound is not computed above order " << kMaxExactBoundOrder << ")";
  s << " and " << foreign_reads << " to tell this tape from one not in the layout (" << glyphs_in_layout << " glyphs; "
    << foreign_reads_one_error << " with one misread)\n";
  s << "n = " << order << " in view: " << (sees_n ? "yes" : "NO") << "; 2n = " << 2 * order << " in view: " << (sees_2n ? "yes" : "no") << "; "
    << fix_reads << " for a fix in view: " << (sees_fix ? "yes" : "NO") << "\n";
  if (!std::isnan(turned_yaw_deg))
    s << "turned 90 degrees about the vertical (--yaw " << turned_yaw_deg << "): " << turned_min_glyphs << " glyphs in view, "
      << (turned_sees_fix ? "enough for a fix" : "still too few for a fix") << "\n";
  if (d_k >= 0)
    s << "window distance d(" << min_glyphs << ") = " << d_k << ": "
      << (d_k <= 1 ? "a single misread glyph can give a wrong fix; rely on per-glyph confidence"
                   : d_k == 2 ? "one misread glyph is detected" : "misread glyphs are corrected up to " + std::to_string((d_k - 1) / 2))
      << "\n";
  if (module_lo_mm > 0 && module_hi_mm > 0) {
    if (module_lo_mm <= module_hi_mm)
      s << "modules from " << module_lo_mm << " to " << module_hi_mm << " mm give >= the target px per module and the " << fix_reads
        << " glyphs a fix needs in view\n";
    else
      s << "no module gives both: >= the target px needs >= " << module_lo_mm << " mm, " << fix_reads << " glyphs in view need <= " << module_hi_mm
        << " mm; mount the camera higher, or use a lower order or a shorter layout\n";
  }
  return s.str();
}

cv::Mat plan_picture(const Scene& scene, const Camera& camera, const FloorShape& floor, const PlanReport& rep, const PlanOptions& o) {
  const gen::Layout& layout = scene.layout();
  const CameraPose pose = camera_pose_from_track(layout, floor, base_pose(camera, rep.worst_route, rep.worst_s_mm, o), "plan");
  const ViewGeometry view(camera, pose, floor);
  RenderOptions ro;
  ro.supersample = 2;
  cv::Mat v = render_view(scene, view, ro), left;
  cv::cvtColor(v, left, cv::COLOR_GRAY2BGR);
  // Outline the glyphs the plan counted: the fix_reads best-resolved in
  // green (those a fix needs), the rest in orange.
  const VisibleGlyphs vis = visible_glyphs(scene, view, route_index(layout, rep.worst_route, "plan"));
  const double h = layout.tape.glyph_mm() / 2;
  std::vector<std::size_t> by_px(vis.glyphs.size());
  for (std::size_t i = 0; i < by_px.size(); ++i) by_px[i] = i;
  std::stable_sort(by_px.begin(), by_px.end(), [&](std::size_t a, std::size_t b) { return vis.module_px[a] > vis.module_px[b]; });
  std::vector<char> needed(vis.glyphs.size(), 0);
  for (std::size_t i = 0; i < by_px.size() && i < static_cast<std::size_t>(rep.fix_reads); ++i) needed[by_px[i]] = 1;
  for (std::size_t i = 0; i < vis.glyphs.size(); ++i) {
    const auto& g = scene.glyphs()[static_cast<std::size_t>(vis.glyphs[i])];
    std::vector<cv::Point> q;
    const double ct = std::cos(g.pose.heading_rad), sn = std::sin(g.pose.heading_rad);
    const double du[4] = {-h, h, h, -h}, dv[4] = {h, h, -h, -h};
    for (int k = 0; k < 4; ++k) {
      double u, vv;
      view.pixel_of_floor(g.pose.x_mm + du[k] * ct - dv[k] * sn, g.pose.y_mm + du[k] * sn + dv[k] * ct, u, vv);
      q.emplace_back(static_cast<int>(std::lround(u)), static_cast<int>(std::lround(vv)));
    }
    cv::polylines(left, q, true, needed[i] ? cv::Scalar(0, 200, 0) : cv::Scalar(0, 140, 255), 1, cv::LINE_AA);
  }
  // Floor map of the footprint over the tape.
  const int H = left.rows, W = left.rows;
  cv::Mat right(H, W, CV_8UC3, cv::Scalar(255, 255, 255));
  double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
  for (const auto& p : rep.footprint) {
    x0 = std::min(x0, p.x);
    y0 = std::min(y0, p.y);
    x1 = std::max(x1, p.x);
    y1 = std::max(y1, p.y);
  }
  x0 = std::min(x0, pose.x_mm);
  x1 = std::max(x1, pose.x_mm);
  y0 = std::min(y0, pose.y_mm);
  y1 = std::max(y1, pose.y_mm);
  const double pad = 0.1 * std::max(x1 - x0, y1 - y0) + 50;
  x0 -= pad;
  y0 -= pad;
  x1 += pad;
  y1 += pad;
  const double sc = std::min(W / (x1 - x0), H / (y1 - y0));
  auto map = [&](double x, double y) { return cv::Point(static_cast<int>((x - x0) * sc), static_cast<int>(H - (y - y0) * sc)); };
  for (const auto& line : scene.centrelines()) {
    std::vector<cv::Point> pts;
    for (const auto& p : line)
      if (p.x_mm > x0 - 1000 && p.x_mm < x1 + 1000 && p.y_mm > y0 - 1000 && p.y_mm < y1 + 1000) pts.push_back(map(p.x_mm, p.y_mm));
    if (pts.size() > 1) cv::polylines(right, pts, false, cv::Scalar(210, 210, 210), std::max(1, static_cast<int>(layout.tape.band_mm() * sc)), cv::LINE_AA);
  }
  for (int gi : scene.glyphs_in(x0, y0, x1, y1)) {
    const auto& g = scene.glyphs()[static_cast<std::size_t>(gi)];
    cv::circle(right, map(g.pose.x_mm, g.pose.y_mm), std::max(1, static_cast<int>(h * sc)), g.bit ? cv::Scalar(40, 40, 40) : cv::Scalar(120, 120, 120), -1, cv::LINE_AA);
  }
  std::vector<cv::Point> fp;
  for (const auto& p : rep.footprint) fp.push_back(map(p.x, p.y));
  cv::polylines(right, fp, true, cv::Scalar(0, 0, 220), 2, cv::LINE_AA);
  cv::circle(right, map(pose.x_mm, pose.y_mm), 5, cv::Scalar(220, 80, 0), -1, cv::LINE_AA);
  cv::putText(right, "footprint (red), camera nadir (blue)", cv::Point(8, 20), cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  cv::putText(left, std::to_string(vis.glyphs.size()) + " glyphs in view, module >= " + std::to_string(vis.min_module_px).substr(0, 5) + " px",
              cv::Point(8, 24), cv::FONT_HERSHEY_SIMPLEX, 0.7, cv::Scalar(0, 160, 0), 2, cv::LINE_AA);
  cv::putText(left, "a fix needs " + std::to_string(rep.fix_reads) + (rep.sees_fix ? " (green): in view everywhere" : ": NOT in view everywhere"),
              cv::Point(8, 52), cv::FONT_HERSHEY_SIMPLEX, 0.7, rep.sees_fix ? cv::Scalar(0, 160, 0) : cv::Scalar(0, 0, 220), 2, cv::LINE_AA);
  cv::Mat both;
  cv::hconcat(left, right, both);
  return both;
}

}  // namespace guidepath::render
