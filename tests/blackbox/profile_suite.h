#pragma once
// The 3D track profile (`decode --profile`) and the flat-earth model on
// rendered views of the forward example camera driving towards a ramp:
// each glyph's profile point against the rendered floor, beside the
// flat-earth model's point for the same glyph. Shared by the CI test and
// bench/profile_suite.
#include <string>
#include <vector>

namespace guidepath::blackbox {

struct ProfileResult {
  std::string name;
  int frames = 0, fixes = 0, points = 0, points_on_ramp = 0;
  // Errors (mm) in the frame of the floor under the camera (x along its
  // heading, z up) of the profile points and of the flat-earth
  // points, RMS over all glyphs read and over those on the ramp.
  double profile_rms_z = 0, profile_rms_xy = 0, profile_rms_z_ramp = 0, profile_rms_xy_ramp = 0;
  double profile_rms_xy_near = 0;  // glyphs less than 600 mm ahead of the camera
  double flat_rms_xy = 0, flat_rms_z = 0, flat_rms_xy_ramp = 0, flat_rms_z_ramp = 0;
  // The largest step of the profile's z between neighbouring glyphs, minus
  // the truth's (mm, RMS): saw-tooth shows here.
  double profile_rms_dz = 0;
  // Grade read from the profile points on the ramp (least-squares slope of z
  // over x, percent), median over frames; the truth's grade.
  double grade_read_percent = 0, grade_true_percent = 0;
  // The camera's nadir by the flat-earth fit and by PnP against the truth (RMS mm).
  double flat_nadir_rms_mm = 0, pnp_nadir_rms_mm = 0;
};

// grade_percent 0: a flat floor. The ramp starts ramp_ahead_mm ahead of the
// camera's nadir, across the track. rock_deg: the camera pitched that much
// more than its mount says (a vehicle rocking on its undercarriage). The
// camera's nadir lies between s_from_mm and s_to_mm along the main route
// (1000-7000: its straight; 9700-10900: into and along its 1 m radius bend).
ProfileResult run_profile_suite(const std::string& root, const std::string& condition_name, double grade_percent, double ramp_ahead_mm,
                                int patch_glyphs, int frames, unsigned seed, double rock_deg = 0, double s_from_mm = 1000, double s_to_mm = 7000);

}  // namespace guidepath::blackbox
