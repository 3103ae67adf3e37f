// Thesis step 7 (chapter IV): the 3D position of each recognised glyph.
//  - Flat-earth model (section IV.3, eq IV.5-IV.7): the floor point where
//    the ray through the glyph's centroid meets the floor plane, given the
//    camera's height and tilt (its mount). Fast; wrong where the floor is
//    not flat or the vehicle rocks.
//  - Model-based pose by iterative least squares (section IV.4.3,
//    Algorithm IV.1, Haralick and Joo): minimise
//      sum_i | R p_i + T - d_i u_i |^2   (eq IV.25, u_i the unit ray of q_i)
//    alternating (a) R, T for fixed depths d_i by the least-squares fit of
//    two 3D point sets (Arun, Huang and Blostein), in its closed form for a
//    planar model (section IV.4.3.3.3.2: no iterative SVD), and (b) the
//    depths for fixed R, T: d_i = u_i . (R p_i + T) (eq IV.27). Depths start
//    at f * model perimeter / scene perimeter (eq IV.29). The residual never
//    grows (eq IV.30); 3 to 5 iterations.
#include <cmath>

#include "decode/thesis.h"

namespace guidepath::decode::thesis {

bool flat_earth_point(const CameraMount& mount, double xn, double yn, cv::Point3d& floor) {
  CameraPose pose;
  pose.z_mm = mount.height_mm;
  pose.heading_deg = 0;
  pose.pitch_deg = mount.pitch_deg;
  pose.roll_deg = mount.roll_deg;
  const CameraFrame F(pose);
  const double d_cam[3] = {xn, yn, 1};
  double d[3];
  F.plant_dir_from_cam(d_cam, d);
  // The floor plane z = 0 (a x + b y + c z = d with the camera at the origin
  // of eq IV.6): P = C + t d with C_z + t d_z = 0.
  if (!(d[2] < -1e-12)) return false;
  const double t = -mount.height_mm / d[2];
  floor = {t * d[0], t * d[1], 0};
  return true;
}

bool fit_rigid_planar(const std::vector<cv::Point2d>& p, const std::vector<cv::Vec3d>& r, cv::Matx33d& R, cv::Vec3d& T) {
  const std::size_t n = p.size();
  if (n < 3 || r.size() != n) return false;
  cv::Point2d pm(0, 0);
  cv::Vec3d rm(0, 0, 0);
  for (std::size_t i = 0; i < n; ++i) {
    pm += p[i];
    rm += r[i];
  }
  pm *= 1.0 / static_cast<double>(n);
  rm *= 1.0 / static_cast<double>(n);
  // A = sum t_i s_i^T (3 x 2): the correlation matrix of eq IV.45 without its
  // zero third column (the model lies in z = 0).
  cv::Matx32d A = cv::Matx32d::zeros();
  for (std::size_t i = 0; i < n; ++i) {
    const cv::Point2d s = p[i] - pm;
    const cv::Vec3d t = r[i] - rm;
    for (int a = 0; a < 3; ++a) {
      A(a, 0) += t[a] * s.x;
      A(a, 1) += t[a] * s.y;
    }
  }
  // The first two columns of R maximise trace(R2^T A): R2 = A (A^T A)^(-1/2),
  // with A^T A a symmetric 2 x 2 matrix diagonalised in closed form.
  const cv::Matx22d AtA = A.t() * A;
  const double a = AtA(0, 0), b = AtA(0, 1), c = AtA(1, 1);
  const double th = 0.5 * std::atan2(2 * b, a - c), cs = std::cos(th), sn = std::sin(th);
  const double l1 = a * cs * cs + 2 * b * sn * cs + c * sn * sn, l2 = a * sn * sn - 2 * b * sn * cs + c * cs * cs;
  if (!(l1 > 1e-18 && l2 > 1e-18 * std::max(1.0, l1))) return false;
  const cv::Matx22d V(cs, -sn, sn, cs);
  const cv::Matx22d inv_sqrt = V * cv::Matx22d(1 / std::sqrt(l1), 0, 0, 1 / std::sqrt(l2)) * V.t();
  const cv::Matx32d R2 = A * inv_sqrt;
  const cv::Vec3d c1(R2(0, 0), R2(1, 0), R2(2, 0)), c2(R2(0, 1), R2(1, 1), R2(2, 1));
  const cv::Vec3d c3 = c1.cross(c2);  // right-handed: no reflection case
  R = cv::Matx33d(c1[0], c2[0], c3[0], c1[1], c2[1], c3[1], c1[2], c2[2], c3[2]);
  T = rm - R * cv::Vec3d(pm.x, pm.y, 0);
  return true;
}

int least_squares_pose(const std::vector<cv::Point2d>& model, const std::vector<cv::Point2d>& rays, int max_iterations, cv::Matx33d& R, cv::Vec3d& T,
                       double* residual) {
  const std::size_t n = model.size();
  if (n < 4 || rays.size() != n) return -1;
  std::vector<cv::Vec3d> u(n);
  for (std::size_t i = 0; i < n; ++i) u[i] = cv::normalize(cv::Vec3d(rays[i].x, rays[i].y, 1));
  // Eq IV.29: one depth for all points from the perimeters (f = 1 in normalised coordinates).
  double pm = 0, ps = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t j = (i + 1) % n;
    pm += cv::norm(model[j] - model[i]);
    ps += cv::norm(rays[j] - rays[i]);
  }
  if (!(ps > 1e-12)) return -1;
  const double d0 = pm / ps;
  std::vector<double> d(n);
  for (std::size_t i = 0; i < n; ++i) d[i] = d0 * std::sqrt(1 + rays[i].x * rays[i].x + rays[i].y * rays[i].y);
  double last = 1e300;
  std::vector<cv::Vec3d> r(n);
  for (int it = 1; it <= max_iterations; ++it) {
    for (std::size_t i = 0; i < n; ++i) r[i] = d[i] * u[i];
    if (!fit_rigid_planar(model, r, R, T)) return -1;
    double z = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const cv::Vec3d q = R * cv::Vec3d(model[i].x, model[i].y, 0) + T;
      d[i] = u[i].dot(q);  // eq IV.27
      z += cv::norm(q - d[i] * u[i], cv::NORM_L2SQR);
    }
    if (residual) *residual = z;
    if (last - z <= 1e-12 * std::max(1.0, z) || z < 1e-18) return it;
    last = z;
  }
  return max_iterations;
}

}  // namespace guidepath::decode::thesis
