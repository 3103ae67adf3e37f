// The flat-earth model and the 3D track profile (track_profile.h).
#include "decode/track_profile.h"

#include <algorithm>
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

std::vector<ProfilePoint> track_profile(const ChainCorners& c, const Camera& camera, int patch_glyphs) {
  std::vector<ProfilePoint> out;
  const std::size_t glyphs = c.index.size();
  if (glyphs == 0 || c.image_px.size() != 4 * glyphs) return out;
  const cv::Matx33d K(camera.fx, 0, camera.cx, 0, camera.fy, camera.cy, 0, 0, 1);
  const cv::Mat D(1, 5, CV_64F, const_cast<double*>(camera.dist.data()));
  std::vector<cv::Vec3d> centre_cam, normal_cam;
  std::vector<std::size_t> which;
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
    cv::Matx33d R;
    cv::Rodrigues(rvec, R);
    // The glyph's centre is the patch frame's origin: its camera-frame position is t.
    centre_cam.push_back(tvec);
    normal_cam.emplace_back(R(0, 2), R(1, 2), R(2, 2));
    which.push_back(g);
  }
  if (centre_cam.empty()) return out;
  // The floor frame: the plane through the corners of the nearest third of
  // the glyphs (at least six: a 15 mm wide strip constrains its roll
  // poorly over fewer), z towards the camera, x the optical axis projected
  // on it, origin under the camera.
  std::vector<std::size_t> order(centre_cam.size());
  for (std::size_t k = 0; k < order.size(); ++k) order[k] = k;
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return cv::norm(centre_cam[a]) < cv::norm(centre_cam[b]); });
  const std::size_t take = std::min(order.size(), std::max<std::size_t>(6, order.size() / 3));
  std::vector<cv::Point3f> obj;
  std::vector<cv::Point2f> img;
  const cv::Point2f ref = c.floor_mm[4 * which[order[0]]];
  for (std::size_t k = 0; k < take; ++k)
    for (int j = 0; j < 4; ++j) {
      const std::size_t i = 4 * which[order[k]] + static_cast<std::size_t>(j);
      obj.emplace_back(c.floor_mm[i].x - ref.x, c.floor_mm[i].y - ref.y, 0.f);
      img.push_back(c.image_px[i]);
    }
  cv::Vec3d rvec, tvec;
  if (!cv::solvePnP(obj, img, K, D, rvec, tvec, false, cv::SOLVEPNP_IPPE)) return out;
  cv::solvePnPRefineLM(obj, img, K, D, rvec, tvec);
  cv::Matx33d Rn;
  cv::Rodrigues(rvec, Rn);
  cv::Vec3d z(Rn(0, 2), Rn(1, 2), Rn(2, 2));
  if (z.dot(-tvec) < 0) z = -z;
  const cv::Vec3d origin = z.dot(tvec) * z;  // the camera's foot on the plane
  cv::Vec3d x = cv::Vec3d(0, 0, 1) - z[2] * z;
  if (cv::norm(x) < 1e-9) x = cv::Vec3d(0, -1, 0) - z[1] * z;  // looking straight down: the image's up
  x = cv::normalize(x);
  const cv::Vec3d y = z.cross(x);
  for (std::size_t k = 0; k < centre_cam.size(); ++k) {
    const std::size_t g = which[k];
    const cv::Vec3d d = centre_cam[k] - origin;
    ProfilePoint pt;
    pt.index = c.index[g];
    pt.position_mm = {d.dot(x), d.dot(y), d.dot(z)};
    if (camera.mount) {
      cv::Point2f ic(0, 0);
      for (int j = 0; j < 4; ++j) ic += c.image_px[4 * g + static_cast<std::size_t>(j)] * 0.25f;
      const cv::Vec2d n = normalized(camera, ic);
      cv::Point3d p;
      if (thesis::flat_earth_point(*camera.mount, n[0], n[1], p)) pt.flat_earth_mm = cv::Point2d(p.x, p.y);
    }
    out.push_back(pt);
  }
  return out;
}

}  // namespace guidepath::decode
