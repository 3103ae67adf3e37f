// The flat-earth model and the 3D track profile (track_profile.h).
#include "decode/track_profile.h"

#include <cmath>
#include <opencv2/calib3d.hpp>

#include "decode/thesis.h"

namespace guidepath::decode {

namespace {

cv::Vec2d normalized(const Camera& cam, const cv::Point2f& p) {
  double x, y;
  cam.normalized_from_pixel(p.x, p.y, x, y);
  return {x, y};
}

// Camera frame -> vehicle frame (x forward, y left, z up; origin on the
// floor under the camera) for a mount.
cv::Point3d vehicle_from_camera(const CameraMount& m, const cv::Vec3d& pc) {
  CameraPose pose;
  pose.z_mm = m.height_mm;
  pose.pitch_deg = m.pitch_deg;
  pose.roll_deg = m.roll_deg;
  const CameraFrame F(pose);
  const double d[3] = {pc[0], pc[1], pc[2]};
  double w[3];
  F.plant_dir_from_cam(d, w);
  return {F.C[0] + w[0], F.C[1] + w[1], F.C[2] + w[2]};
}

}  // namespace

std::optional<FlatEarthPose> flat_earth_pose(const ChainCorners& c, const Camera& camera) {
  if (!camera.mount || c.image_px.size() < 4) return std::nullopt;
  // Vehicle-frame floor points v_i of the corners, fitted to their layout
  // positions f_i: f = R(theta) v + t (2D Procrustes).
  std::vector<cv::Point2d> v, f;
  for (std::size_t i = 0; i < c.image_px.size(); ++i) {
    const cv::Vec2d n = normalized(camera, c.image_px[i]);
    cv::Point3d p;
    if (!thesis::flat_earth_point(*camera.mount, n[0], n[1], p)) continue;
    v.emplace_back(p.x, p.y);
    f.emplace_back(c.floor_mm[i].x, c.floor_mm[i].y);
  }
  if (v.size() < 4) return std::nullopt;
  cv::Point2d vm(0, 0), fm(0, 0);
  for (std::size_t i = 0; i < v.size(); ++i) {
    vm += v[i];
    fm += f[i];
  }
  vm *= 1.0 / static_cast<double>(v.size());
  fm *= 1.0 / static_cast<double>(v.size());
  double sxx = 0, sxy = 0;  // sum of dot and cross products of the centred pairs
  for (std::size_t i = 0; i < v.size(); ++i) {
    const cv::Point2d a = v[i] - vm, b = f[i] - fm;
    sxx += a.x * b.x + a.y * b.y;
    sxy += a.x * b.y - a.y * b.x;
  }
  const double th = std::atan2(sxy, sxx), cs = std::cos(th), sn = std::sin(th);
  FlatEarthPose out;
  out.heading_rad = th;
  out.x_mm = fm.x - (cs * vm.x - sn * vm.y);
  out.y_mm = fm.y - (sn * vm.x + cs * vm.y);
  double ss = 0;
  for (std::size_t i = 0; i < v.size(); ++i) {
    const double ex = out.x_mm + cs * v[i].x - sn * v[i].y - f[i].x, ey = out.y_mm + sn * v[i].x + cs * v[i].y - f[i].y;
    ss += ex * ex + ey * ey;
  }
  out.rms_mm = std::sqrt(ss / static_cast<double>(v.size()));
  return out;
}

std::vector<ProfilePoint> track_profile(const ChainCorners& c, const Camera& camera, int patch_glyphs, bool& vehicle_frame) {
  vehicle_frame = camera.mount.has_value();
  std::vector<ProfilePoint> out;
  const std::size_t glyphs = c.index.size();
  if (glyphs == 0 || c.image_px.size() != 4 * glyphs) return out;
  const cv::Matx33d K(camera.fx, 0, camera.cx, 0, camera.fy, camera.cy, 0, 0, 1);
  const cv::Mat D(1, 5, CV_64F, const_cast<double*>(camera.dist.data()));
  for (std::size_t g = 0; g < glyphs; ++g) {
    // The patch: glyphs of the chain within patch_glyphs indices of this one.
    const auto lo = c.index[g] >= static_cast<std::uint64_t>(patch_glyphs) ? c.index[g] - static_cast<std::uint64_t>(patch_glyphs) : 0;
    const auto hi = c.index[g] + static_cast<std::uint64_t>(patch_glyphs);
    std::vector<cv::Point3f> obj;
    std::vector<cv::Point2f> img;
    cv::Point2f centre(0, 0);
    for (int k = 0; k < 4; ++k) centre += c.floor_mm[4 * g + static_cast<std::size_t>(k)] * 0.25f;
    for (std::size_t h = 0; h < glyphs; ++h) {
      if (c.index[h] < lo || c.index[h] > hi) continue;
      for (int k = 0; k < 4; ++k) {
        const cv::Point2f p = c.floor_mm[4 * h + static_cast<std::size_t>(k)] - centre;
        obj.emplace_back(p.x, p.y, 0.f);
        img.push_back(c.image_px[4 * h + static_cast<std::size_t>(k)]);
      }
    }
    cv::Vec3d rvec, tvec;
    if (!cv::solvePnP(obj, img, K, D, rvec, tvec, false, cv::SOLVEPNP_IPPE)) continue;
    if (obj.size() > 4) cv::solvePnPRefineLM(obj, img, K, D, rvec, tvec);
    if (!(tvec[2] > 0)) continue;
    // The glyph's centre is the patch frame's origin: its camera-frame position is t.
    ProfilePoint pt;
    pt.index = c.index[g];
    pt.position_mm = vehicle_frame ? vehicle_from_camera(*camera.mount, tvec) : cv::Point3d(tvec[0], tvec[1], tvec[2]);
    if (vehicle_frame) {
      cv::Point2f ic(0, 0);
      for (int k = 0; k < 4; ++k) ic += c.image_px[4 * g + static_cast<std::size_t>(k)] * 0.25f;
      const cv::Vec2d n = normalized(camera, ic);
      cv::Point3d p;
      if (thesis::flat_earth_point(*camera.mount, n[0], n[1], p)) pt.flat_earth_mm = cv::Point2d(p.x, p.y);
    }
    out.push_back(pt);
  }
  return out;
}

}  // namespace guidepath::decode
