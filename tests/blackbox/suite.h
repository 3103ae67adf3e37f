#pragma once
// The black-box suite runner, shared by the CI test (few frames per suite)
// and bench/decode_suite (many): conditions are data (conditions.json).
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "common/camera.h"
#include "decode/decoder.h"
#include "gen/layout.h"
#include "render/render_view.h"

namespace guidepath::blackbox {

// Render options of one condition of conditions.json ("clean", "moderate", ...).
render::RenderOptions condition(const nlohmann::json& c);

struct SuiteResult {
  std::string name;
  int frames = 0, fixes = 0, wrong = 0;
  int other_tape = 0;  // right floor position, reported on another tape than the nearest
  double rms_s_mm = 0, rms_lateral_mm = 0;
  double median_ms = 0;
  double min_read_rate = 0;
  std::map<std::string, int> reasons;  // no_fix reasons (first 48 characters)
  // Glyph reads that count in the acceptance rule (confidence at least the
  // decoder's minimum), against the printed glyph under them: [sampled][bin]
  // with confidence bins [min, 0.5), [0.5, 0.75), [0.75, 1].
  long glyph_reads[5][3] = {}, glyph_errors[5][3] = {};  // [detected, sampled, read past a scratch or an occluder's edge, cut by the image border][confidence < 0.5, < 0.75, more];
  // [read by its pixels (matched)][statistic < 1024, < 4096, more]
  long matched_reads[16] = {}, matched_errors[16] = {};  // matched reads by log2 of their statistic
  double read_rate() const { return frames ? static_cast<double>(fixes) / frames : 0; }
};

// Runs every suite of conditions.json (below `root`, the source tree) with
// `frames` frames each (0: the suite's ci_frames); with `filter`, only the
// suites whose name contains it.
// `options` configure the decoder (e.g. the thesis' pipeline); with
// `calibrated`, each suite's camera is given to the decoder as its camera
// file (the same frames: the renderer's camera, lens included).
std::vector<SuiteResult> run_suites(const std::string& root, int frames, unsigned seed, const std::string& filter = "",
                                    const decode::DecodeOptions& options = {}, bool calibrated = false);

// The camera's pose from decode (issue 6): self-calibrated (no camera file)
// or calibrated, against the truth, at one yaw.
struct CameraPoseResult {
  std::string name;
  int frames = 0, fixes = 0, with_camera = 0;  // with_camera: fixes that carry the camera pose
  std::vector<double> focal_err, height_err, nadir_mm, yaw_err_deg, pitch_err_deg;  // relative; mm; degrees
  std::vector<double> focal_sigma;             // predicted sigma_f / f (self-calibrated)
  std::vector<double> focal_signed;            // (f - truth) / truth
  std::vector<double> flat_nadir_mm, flat_yaw_err_deg;  // calibrated with a mount: the flat-earth model's nadir and yaw
  double median_ms = 0;
};
CameraPoseResult run_camera_pose_suite(const std::string& root, const std::string& camera_file, const std::string& condition_name, double yaw_deg,
                                       int frames, unsigned seed, bool calibrated);

}  // namespace guidepath::blackbox
