#pragma once
// One image of one scene rectangle, aspect ratio unknown, camera a pinhole
// with its principal point known (the image centre) and focal length
// unknown: the focal length, the rectangle's shape and the camera's pose,
// analytically (docs: ../shared/docs/CLC.md, the coupled line cameras of
// J.-H. Lee, as re-derived there). Frames and names as CLC.md §0:
//   pixels x right, y down; camera X right, Y down, Z forward;
//   rectangle frame at its centre, V0 = (-w/2,-h/2), V1 = (w/2,-h/2),
//   V2 = (w/2,h/2), V3 = (-w/2,h/2), X along V0->V1, Y along V1->V2, Z = X x Y;
//   aspect r = |V0V1| / |V1V2|.
// The problem is exactly determined (8 numbers in, 8 unknowns), so the CLC
// solver and the vanishing-point solver compute the same function of the
// four corners (CLC.md §5); both are here, CLC as the default with the VP
// formula as its fallback where CLC is singular.
//
// Files, one per problem: line_camera.cc (§1), clc_centered.cc (§2),
// clc_proxy.cc (§4: the centered proxy and the way back), rect_vanishing.cc
// (§5), rect_known_focal.cc (f known: back-projection, IPPE), rect_quad.cc
// (input checks, §6 degeneracies, rectification §4.5), rect_uncertainty.cc
// (§9: predicted sigma of f).
#include <array>
#include <opencv2/core.hpp>
#include <string>

namespace guidepath::rect {

using Quad = std::array<cv::Vec2d, 4>;  // image corners q0..q3 in cyclic order (pixels)

enum class Status {
  ok,
  invalid_quad,            // not four distinct corners of a convex quadrilateral, or collinear corners
  fronto_parallel,         // image is a rectangle: f unobservable (CLC.md §6)
  side_parallel,           // one side direction parallel to the image plane: f unobservable
  parallelogram,           // image a non-rectangular parallelogram: an affine view, f infinite
  principal_ray_parallel,  // the principal ray parallel to the plane: CLC singular (VP still works)
  not_a_rectangle,         // Delta <= 0: no rectangle with this principal point (or f^2 <= 0)
  uncertain,               // solved, but the predicted sigma of f is above the gate
};
const char* to_string(Status s);
// A sentence for a user: what the status means and what to do.
std::string explain(Status s);

// -- §1: one line camera --------------------------------------------------
// A segment A+A- whose midpoint M is on the principal axis, at distance D
// (in units of the half-length s = 1), angle theta between the segment and
// the axis. a, b: the image half-lengths of A+ and A-.
struct LineCamera {
  double a = 0, b = 0;  // image half-lengths
  double rho() const { return (b - a) / (a + b); }   // asymmetry
  double harmonic() const { return 2 * a * b / (a + b); }
  // (L1) cot(theta) = f rho / H, (L2) D/s = f sin(theta) / H, (L3) cos(theta) = (D/s) rho.
  double cot_theta(double f) const;
  double distance(double f) const;  // D/s from (L2)
  // Camera centre (x, y) on the locus circle x^2 + y^2 + x/rho = 0 (segment
  // frame at M, x along e, y towards the camera) for a given theta.
  cv::Vec2d centre_on_locus(double theta) const;
};
// The forward model of §1: image half-lengths of a segment of half-length s
// at distance D, angle theta, focal f.
LineCamera project_line_camera(double f, double D, double theta, double s = 1);

// -- §2: coupled line cameras, centered quad -------------------------------
struct CenteredClc {
  Status status = Status::invalid_quad;
  double H0 = 0, H1 = 0, rho0 = 0, rho1 = 0;  // per diagonal (k = 0: u0u2, k = 1: u1u3)
  double delta = 0;                           // the rectangle test (H0^2 - H1^2)(rho1^2 - rho0^2)
  double f = 0;                               // focal length, in the units of u
  double D = 0;                               // distance to the rectangle centre, half-diagonals
  double theta0 = 0, theta1 = 0;              // tilt of each scene diagonal (rad)
  double phi = 0;                             // angle between the scene diagonals (rad)
  double aspect = 0;                          // tan(phi / 2)
  cv::Vec3d e0, e1;                           // unit directions M -> V0, M -> V1 (camera frame)
};
// u: the quad's corners relative to the principal point, with its
// diagonals meeting there (u0, u2 and u1, u3 on opposite sides).
CenteredClc solve_centered(const Quad& u);

// -- §4: the centered proxy ------------------------------------------------
struct Proxy {
  Status status = Status::invalid_quad;
  Quad u;              // proxy corners, normalised units relative to the principal point
  double kappa = 1;    // homothety about O' (1: a pure translation of the rectangle)
  bool behind = false; // the principal ray meets the plane behind the camera (reflected proxy)
  cv::Vec3d wa, wb, ell, m;  // side vanishing points, vanishing line, diagonal intersection
};
// g: homogeneous normalised corners ((q - c)/scale, 1).
Proxy centered_proxy(const std::array<cv::Vec3d, 4>& g);

// -- solutions -------------------------------------------------------------
struct Solution {
  Status status = Status::invalid_quad;
  std::string method;                 // "clc", "vp", "known_f", "ippe"
  double f_px = 0;                    // focal length (pixels)
  double aspect = 0;                  // |V0V1| / |V1V2|
  double width = 0, height = 0;       // |V0V1|, |V1V2| in output units
  double units = 0;                   // output length unit: 1 = half-diagonal, else mm with width_mm given
  cv::Matx33d R = cv::Matx33d::eye(); // rectangle -> camera rotation, columns X Y Z
  cv::Vec3d centre_cam;               // rectangle centre in the camera frame (M_c)
  cv::Vec3d camera_rect;              // camera centre in the rectangle frame (C_r = -R^T M_c)
  std::array<cv::Vec3d, 4> corners_cam{};  // V0..V3 in the camera frame
  double sigma_f_px = -1;             // predicted standard deviation of f (rect_uncertainty.cc), -1: not computed
  CenteredClc clc;                    // the core's intermediates (CLC only)
  Proxy proxy;                        // the proxy (CLC only)
  bool ok() const { return status == Status::ok; }
  double distance() const { return cv::norm(centre_cam); }
};

struct SolveOptions {
  cv::Vec2d principal_point{0, 0};
  double width_mm = 0;      // |V0V1| when known: lengths in mm; else half-diagonal = 1
  double norm_scale = 0;    // pixel normalisation (0: 1000)
  bool vp_fallback = true;  // CLC: the VP formula where the principal ray is parallel to the plane
};

// CLC (§4.2 + §2 + §4.4), with the VP formula as fallback (vp_fallback).
Solution solve_clc(const Quad& q, const SolveOptions& o);
// The vanishing-point solver (§5).
Solution solve_vp(const Quad& q, const SolveOptions& o);
// f known (pixels): the normal from the vanishing line and K, back-projection
// and a least-squares rectangle fit refined over the 8 reprojection residuals
// (7 parameters: rotation, translation, aspect; the scale from width_mm or a
// half-diagonal of 1). With aspect > 0 known too: planar PnP, IPPE, refined.
Solution solve_known_focal(const Quad& q, double f_px, const SolveOptions& o, double aspect = 0);

// Checks the input: four finite, distinct corners of a strictly convex
// quadrilateral in cyclic order, no three collinear. Empty when good, else
// the reason (for a message naming the corner).
std::string check_quad(const Quad& q);
// Reorders four corners (any order) into the cyclic order around their centroid, q0 first.
Quad cyclic_order(const Quad& q);

// §9: first-order standard deviation of f for an isotropic corner noise of
// sigma_px, by central differences on the quad itself (16 solves). Returns
// infinity where a perturbed solve fails.
double predicted_sigma_f(const Quad& q, const SolveOptions& o, double sigma_px);

// §4.5: input pixel <- output pixel homography of a rectified view
// out_width wide (height out_width / aspect), for cv::warpPerspective with
// WARP_INVERSE_MAP.
cv::Matx33d rectification(const Solution& s, const SolveOptions& o, int out_width);

// Rotation error between two rotations (degrees), as CLC.md §6 recommends.
double rotation_error_deg(const cv::Matx33d& a, const cv::Matx33d& b);

// Reconstruction from a plane normal and the focal length, shared by the
// solvers (§4.4 step 2-3): intersects the rays of the normalised corners
// g_i (f_norm = f / norm_scale) with the plane n.X = 1, fixes the sign, and
// fills f, aspect, R, centre and the camera centre.
Solution reconstruct(const std::array<cv::Vec3d, 4>& g, double f_norm, const cv::Vec3d& n, const SolveOptions& o, double norm_scale);
// §6: the views where f is unobservable whatever the solver, from the two
// side vanishing points (unit, homogeneous): fronto_parallel, side_parallel,
// parallelogram, else ok.
Status classify_views(const cv::Vec3d& wa, const cv::Vec3d& wb, const std::array<cv::Vec3d, 4>& g);
// Homogeneous normalised corners ((q - c)/scale, 1).
std::array<cv::Vec3d, 4> normalised(const Quad& q, const SolveOptions& o, double& scale);

}  // namespace guidepath::rect
