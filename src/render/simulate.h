#pragma once
// Driving a camera along a route: poses per frame (speed, frame rate,
// lateral and yaw wander, pitch and roll rocking of the body), frames
// rendered with motion blur from speed and exposure, and truth.jsonl.
#include <filesystem>
#include <functional>
#include <opencv2/videoio.hpp>
#include <string>
#include <vector>

#include "common/atomic_file.h"
#include "render/render_view.h"
#include "render/track_pose.h"

namespace guidepath::render {

struct DriveOptions {
  std::string route;               // default: the layout's first route
  double from_mm = -1, to_mm = -1; // arc-length range (default: the whole route)
  double speed_mm_s = 1000;
  double fps = 30;
  double exposure_ms = 2;          // motion blur = speed x exposure
  double lateral_mm = 0, lateral_wander_mm = 0, lateral_period_mm = 4000;
  double yaw_deg = 0, yaw_wander_deg = 0, yaw_period_mm = 3000;
  double rock_pitch_deg = 0, rock_roll_deg = 0, rock_period_s = 0.8;
  double height_mm = 0, pitch_deg = 0, roll_deg = 0;  // 0: from the camera mount
  int max_frames = 100000;
  std::uint64_t seed = 1;
  void check() const;
};

struct DriveFrame {
  double t_s = 0;
  TrackPose track;
  CameraPose pose;
  double motion_blur_px = 0, motion_blur_deg = 0;
};

std::vector<DriveFrame> plan_drive(const gen::Layout& layout, const Camera& camera, const FloorShape& floor, const DriveOptions& o);

// A drive's output: frames as OUT/frame_000000.png (OUT a folder) or one
// video (OUT ending in .avi or .mp4), and truth.jsonl beside them, all put
// in place together by finish() (nothing half-written on an error).
class FrameWriter {
 public:
  FrameWriter(const std::string& out, cv::Size size, double fps);
  // Adds a frame; returns its name for the truth ("frame_000007.png" or "drive.avi#7").
  std::string add(const cv::Mat& grey);
  void finish(const std::string& truth_jsonl);
  int frames() const { return n_; }

 private:
  std::filesystem::path out_;
  bool video_ = false;
  FileBatch batch_;
  cv::VideoWriter writer_;
  int n_ = 0;
};

// Writes frames as OUT/frame_000000.png (OUT a folder) or one video (OUT ends
// in .avi or .mp4), and truth.jsonl beside them; returns the frame count.
int run_simulation(const Scene& scene, const Camera& camera, const RenderOptions& render, const DriveOptions& drive,
                   const std::string& out, const std::function<void(int, int)>& progress);

}  // namespace guidepath::render
