#include "tests/blackbox/profile_suite.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

#include "common/json_file.h"
#include "decode/decoder.h"
#include "render/render_view.h"
#include "render/track_pose.h"
#include "render/truth.h"
#include "tests/blackbox/suite.h"

namespace guidepath::blackbox {

ProfileResult run_profile_suite(const std::string& root, const std::string& condition_name, double grade_percent, double ramp_ahead_mm,
                                int patch_glyphs, int frames, unsigned seed, double rock_deg, double s_from_mm, double s_to_mm) {
  const nlohmann::json j = read_json_file(root + "/tests/blackbox/conditions.json");
  const Camera cam = read_camera(root + "/examples/cameras/forward.json");
  const gen::Layout layout = gen::build_layout(gen::read_path_file(root + "/examples/warehouse.json"), gen::GenOptions{});
  const render::Scene scene(layout);
  decode::DecodeOptions dopt;
  dopt.profile = true;
  dopt.profile_patch_glyphs = patch_glyphs;
  const decode::Decoder decoder(layout, cam, dopt);
  ProfileResult r;
  r.name = condition_name + ", grade " + std::to_string(static_cast<int>(grade_percent)) + " %, patch " + std::to_string(patch_glyphs) +
           ", rocked " + std::to_string(rock_deg) + " deg, s " + std::to_string(static_cast<int>(s_from_mm)) + "-" + std::to_string(static_cast<int>(s_to_mm));
  const auto& route = layout.routes.front();  // main: a 10 m straight first
  const double pitch = layout.tape.pitch_mm();
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> us(s_from_mm, s_to_mm), ul(-10, 10), uy(-3, 3);
  double pz = 0, pxy = 0, pzr = 0, pxyr = 0, fz = 0, fxy = 0, fzr = 0, fxyr = 0, dz2 = 0, fnad = 0, pnad = 0, pxyn = 0;
  int ndz = 0, nnear = 0;
  std::vector<double> grades;
  for (int k = 0; k < frames; ++k) {
    render::RenderOptions ro = condition(j["conditions"].at(condition_name));
    const double s0 = us(rng);
    // The camera pitched rock_deg more than its mount says (the vehicle rocking on its undercarriage).
    const render::TrackPose t{route.id, s0, ul(rng), cam.mount->height_mm, uy(rng), cam.mount->pitch_deg + rock_deg, 0};
    if (grade_percent != 0) {
      const gen::Pose2 at = route.geometry.pose_at(s0 + ramp_ahead_mm);
      ro.floor.ramps.push_back({at.x_mm, at.y_mm, gen::deg(at.heading_rad), grade_percent / 100});
    }
    r.grade_true_percent = grade_percent;
    const CameraPose pose = render::camera_pose_from_track(layout, ro.floor, t, r.name);
    const render::ViewGeometry view(cam, pose, ro.floor);
    render::RenderOptions o = ro;
    o.degrade.seed = rng();
    const cv::Mat img = render::render_view(scene, view, o);
    const decode::Fix f = decoder.decode(img);
    ++r.frames;
    if (f.status != "fix") continue;
    ++r.fixes;
    // The profile follows the tape read, which is not the fix's route where
    // the principal point's floor point lies nearer another (a branch
    // diverging ahead: SPEC §4's fix is on the nearest route): each point's
    // index is looked up on the route that holds it.
    auto route_of = [&](std::uint64_t index) -> const gen::RouteLayout& {
      for (const auto& r : layout.routes)
        if (r.holds(index)) return r;
      return layout.routes[static_cast<std::size_t>(f.route_index)];
    };
    // The vehicle frame: x forward (the camera's heading), y left, z up, on
    // the floor under the camera.
    const double h = pose.heading_deg * std::numbers::pi / 180, ch = std::cos(h), sh = std::sin(h);
    auto vehicle = [&](double x, double y) { return cv::Point2d(ch * (x - pose.x_mm) + sh * (y - pose.y_mm), -sh * (x - pose.x_mm) + ch * (y - pose.y_mm)); };
    if (f.flat_earth) fnad += std::pow(f.flat_earth->x_mm - pose.x_mm, 2) + std::pow(f.flat_earth->y_mm - pose.y_mm, 2);
    if (f.camera) pnad += std::pow(f.camera->x_mm - pose.x_mm, 2) + std::pow(f.camera->y_mm - pose.y_mm, 2);
    double last_err_z = 0;
    std::uint64_t last_index = 0;
    bool have_last = false;
    std::vector<std::pair<double, double>> ramp_xz;
    for (const auto& p : f.profile) {
      const gen::RouteLayout& fr = route_of(p.index);
      const gen::Pose2 g = fr.geometry.pose_at(fr.s_of(p.index, pitch));
      const cv::Point2d v = vehicle(g.x_mm, g.y_mm);
      const double z = ro.floor.height_at(g.x_mm, g.y_mm);
      const double ez = p.z_mm - z, exy = std::hypot(p.x_mm - v.x, p.y_mm - v.y);
      const bool on_ramp = z > 0.5;
      ++r.points;
      pz += ez * ez;
      pxy += exy * exy;
      if (v.x < 600) {
        pxyn += exy * exy;
        ++nnear;
      }
      if (have_last && p.index == last_index + 1) {
        dz2 += (ez - last_err_z) * (ez - last_err_z);
        ++ndz;
      }
      have_last = true;
      last_index = p.index;
      last_err_z = ez;
      double fe_xy = 0;
      if (p.flat_earth_mm) {
        fe_xy = std::hypot(p.flat_earth_mm->x - v.x, p.flat_earth_mm->y - v.y);
        fxy += fe_xy * fe_xy;
        fz += z * z;  // the flat-earth model puts every glyph at z = 0
      }
      if (on_ramp) {
        ++r.points_on_ramp;
        pzr += ez * ez;
        pxyr += exy * exy;
        fxyr += fe_xy * fe_xy;
        fzr += z * z;
        ramp_xz.emplace_back(p.x_mm, p.z_mm);
      }
    }
    if (ramp_xz.size() >= 4) {
      double mx = 0, mz = 0;
      for (const auto& [x, z] : ramp_xz) {
        mx += x;
        mz += z;
      }
      mx /= static_cast<double>(ramp_xz.size());
      mz /= static_cast<double>(ramp_xz.size());
      double sxz = 0, sxx = 0;
      for (const auto& [x, z] : ramp_xz) {
        sxz += (x - mx) * (z - mz);
        sxx += (x - mx) * (x - mx);
      }
      if (sxx > 0) grades.push_back(100 * sxz / sxx);
    }
  }
  auto rms = [](double s, int n) { return n > 0 ? std::sqrt(s / n) : 0.0; };
  r.profile_rms_z = rms(pz, r.points);
  r.profile_rms_xy = rms(pxy, r.points);
  r.profile_rms_xy_near = rms(pxyn, nnear);
  r.profile_rms_z_ramp = rms(pzr, r.points_on_ramp);
  r.profile_rms_xy_ramp = rms(pxyr, r.points_on_ramp);
  r.flat_rms_z = rms(fz, r.points);
  r.flat_rms_xy = rms(fxy, r.points);
  r.flat_rms_z_ramp = rms(fzr, r.points_on_ramp);
  r.flat_rms_xy_ramp = rms(fxyr, r.points_on_ramp);
  r.profile_rms_dz = rms(dz2, ndz);
  r.flat_nadir_rms_mm = rms(fnad, r.fixes);
  r.pnp_nadir_rms_mm = rms(pnad, r.fixes);
  if (!grades.empty()) {
    std::sort(grades.begin(), grades.end());
    r.grade_read_percent = grades[grades.size() / 2];
  }
  return r;
}

}  // namespace guidepath::blackbox
