#pragma once
// `simulate --rect`: the source paper's moving logistics robot, a camera on
// a vehicle driving towards one rectangle on the floor (a filled rectangle
// or a dock marker's bold frame) among clutter, with the ground truth the
// rectangle solvers are measured against (focal length, corners, the
// camera's pose in the rectangle's frame).
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "common/rect_scene.h"
#include "render/render_view.h"

namespace guidepath::render {

struct RectDriveOptions {
  double rect_width_mm = 600, rect_height_mm = 400, frame_mm = 0;  // the rectangle; frame 0: filled
  double from_mm = 3000, to_mm = 1200;   // distance of the camera's nadir from the rectangle's centre
  double approach_deg = 30;              // approach direction from the rectangle's -Y axis (0: square on, f unobservable)
  double lateral_mm = 0, lateral_wander_mm = 0, wander_period_mm = 2000;
  double yaw_deg = 0, yaw_wander_deg = 0;
  double speed_mm_s = 500, fps = 10;
  double height_mm = 0, pitch_deg = 0, roll_deg = 0;  // 0: from the camera mount
  int max_frames = 100000;
  void check() const;  // throws InputError naming the flag
};

// A layout with no routes and one marker, id "rect", centred at the plant
// origin with its X axis along +x: the rectangle frame is the plant frame.
gen::Layout rect_layout(double width_mm, double height_mm, double frame_mm);

std::vector<CameraPose> plan_rect_drive(const Camera& camera, const RectDriveOptions& o);

// Ground truth of one view of a marker (its outer edge): the rectangle
// solvers' scene in the marker's frame, in mm, and the imaged corners
// (through the camera's distortion).
struct RectTruth {
  rect::Scene scene;
  rect::Quad quad;
  bool in_view = false;  // all four corners in front and inside the image
  nlohmann::json to_json() const;
};
RectTruth rect_truth(const Camera& camera, const CameraPose& pose, const gen::Marker& marker);

// Frames as OUT/frame_000000.png (or one video) and truth.jsonl beside them.
int run_rect_simulation(const Scene& scene, const Camera& camera, const RenderOptions& render, const RectDriveOptions& drive, const std::string& out,
                        const std::function<void(int, int)>& progress);

}  // namespace guidepath::render
