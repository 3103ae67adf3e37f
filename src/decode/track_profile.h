#pragma once
// With a calibrated camera, two more outputs of a fix (issue 5, the thesis'
// chapter IV):
//  - the flat-earth model (thesis IV.3): with the camera file's mount
//    (height, pitch, roll above a level floor) every glyph corner's ray meets
//    the floor plane at a point of the vehicle frame; a 2D rigid fit of those
//    points to the corners' layout positions gives the camera's nadir and
//    heading. Three unknowns instead of PnP's six, so it is steady where the
//    floor is flat and the mount holds, and wrong by the floor's rise or the
//    vehicle's rocking where they do not.
//  - the 3D profile of the visible track (`--profile`): each glyph's 3D
//    position from the pose of the glyph and its neighbours (a patch of
//    2 * patch_glyphs + 1 glyphs along the chain, planar PnP: no flat-floor
//    assumption beyond the patch), joined into a polyline from which slopes
//    and turns ahead are read, in the frame of the floor nearest the
//    camera. patch_glyphs = 0 is the thesis' way, each
//    glyph from its own pose; corners biased differently for E and H make
//    that saw-toothed (bench/corner_bias, docs/DECISIONS.md).
#include <cstdint>
#include <opencv2/core.hpp>
#include <optional>
#include <vector>

#include "common/camera.h"

namespace guidepath::decode {

// Corners of a fix's chain, four per glyph in GlyphRead order: image pixels
// as read (distorted), floor positions relative to the fix (mm), the glyph's
// sequence index.
struct ChainCorners {
  std::vector<cv::Point2f> image_px;
  std::vector<cv::Point2f> floor_mm;
  std::vector<std::uint64_t> index;  // one per glyph
};

// The camera's nadir (relative to the fix, mm) and heading (plant, radians)
// by the flat-earth model, with the RMS of the fitted corners on the floor.
struct FlatEarthPose {
  double x_mm = 0, y_mm = 0, heading_rad = 0, rms_mm = 0;
};
std::optional<FlatEarthPose> flat_earth_pose(const ChainCorners& c, const Camera& camera);

struct ProfilePoint {
  std::uint64_t index = 0;
  cv::Point3d position_mm;                   // floor frame: x forward, y left, z up, origin on the floor under the camera
  std::optional<cv::Point2d> flat_earth_mm;  // the same glyph by the flat-earth model (the mount's frame; with a mount)
};
// Glyphs in chain order. The floor frame is the plane PnP fits to the
// corners of the nearest third of the glyphs (at least six: the floor the
// vehicle stands on), x the optical axis projected on it: a vehicle that rocks on its undercarriage still reads the slopes
// ahead relative to that floor, with or without a mount.
std::vector<ProfilePoint> track_profile(const ChainCorners& c, const Camera& camera, int patch_glyphs);

}  // namespace guidepath::decode
