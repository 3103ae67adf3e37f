// `guidepath render`, `simulate` and `plan` (issue 4): flags to options.
#include <filesystem>
#include <iostream>
#include <memory>
#include <opencv2/imgcodecs.hpp>

#include "app/commands.h"
#include "app/inputs.h"
#include "common/atomic_file.h"
#include "common/camera.h"
#include "common/error.h"
#include "gen/layout.h"
#include "render/plan.h"
#include "render/rect_sim.h"
#include "render/render_view.h"
#include "render/installation.h"
#include "render/simulate.h"
#include "render/track_pose.h"
#include "render/truth.h"

namespace guidepath::app {

namespace {

struct SceneFlags {
  std::string layout, camera;
  std::vector<std::string> ramps, bumps;
  bool clutter = false;
  int supersample = 3;
  render::Degradations d;
};

void add_scene_flags(CLI::App* sub, SceneFlags& f, bool layout_required = true) {
  auto* opt = sub->add_option("--layout", f.layout, layout_required ? "layout.json written by gen" : "layout.json written by gen (not with --rect)");
  if (layout_required) opt->required();
  sub->add_option("--camera", f.camera, "camera.json, OpenCV calibration YAML/XML or ROS camera_info YAML")->required();
  sub->add_option("--ramp", f.ramps, "Floor ramp: route=ID,s=MM,grade=PERCENT or x=,y=,heading=,grade= (repeatable)");
  sub->add_option("--bump", f.bumps, "Floor bump: route=ID,s=MM[,lateral=MM],height=MM,radius=MM or x=,y=,height=,radius= (repeatable)");
  sub->add_flag("--clutter", f.clutter, "Painted lines, marks and stray shapes on the floor");
  sub->add_option("--supersample", f.supersample, "Coverage samples per pixel side (1..8, default 3)");
  auto* g = "Degradations (all seedable)";
  sub->add_option("--blur", f.d.blur_sigma_px, "Gaussian blur sigma, px")->group(g);
  sub->add_option("--motion-blur", f.d.motion_blur_px, "Linear motion blur length, px")->group(g);
  sub->add_option("--motion-blur-deg", f.d.motion_blur_deg, "Motion blur direction in the image, degrees")->group(g);
  sub->add_option("--noise", f.d.noise_sigma, "Gaussian noise sigma, grey levels")->group(g);
  sub->add_option("--gain", f.d.gain, "Gain (default 1)")->group(g);
  sub->add_option("--gamma", f.d.gamma, "Gamma: out = 255 (in/255)^gamma (default 1)")->group(g);
  sub->add_option("--vignetting", f.d.vignetting, "Corner darkening 0..1")->group(g);
  sub->add_option("--gradient", f.d.gradient, "Illumination falls by this fraction across the image, 0..1")->group(g);
  sub->add_option("--gradient-deg", f.d.gradient_deg, "Direction of the fall, degrees")->group(g);
  sub->add_option("--shadows", f.d.shadow_bands, "Number of shadow bands on the floor")->group(g);
  sub->add_option("--shadow-depth", f.d.shadow_depth, "Light a shadow takes away, 0..1 (default 0.5)")->group(g);
  sub->add_option("--shadow-width-mm", f.d.shadow_width_mm, "Shadow band width on the floor (default 120)")->group(g);
  sub->add_option("--specular", f.d.specular, "Peak brightness of a specular spot, grey levels")->group(g);
  sub->add_option("--specular-radius-px", f.d.specular_radius_px, "Its radius, px (default 60)")->group(g);
  sub->add_option("--jpeg", f.d.jpeg_quality, "JPEG quality 1..100 (0: none)")->group(g);
  sub->add_option("--occlusion", f.d.occlusion, "Fraction of the visible tape covered by an occluder, 0..1")->group(g);
  sub->add_option("--dirt", f.d.dirt, "Dirt spots per 100x100 mm")->group(g);
  sub->add_option("--damage", f.d.damage, "Probability that an inked module is erased, 0..1")->group(g);
  sub->add_option("--wear", f.d.wear, "Worn tape 0..1: ink contrast lost, scratches")->group(g);
  sub->add_option("--seed", f.d.seed, "Seed of every random degradation (default 1)")->group(g);
}

struct LoadedScene {
  gen::Layout layout;
  Camera camera;
  render::RenderOptions options;
};

std::unique_ptr<LoadedScene> load_scene(const SceneFlags& f, const gen::Layout* given = nullptr) {
  auto s = std::make_unique<LoadedScene>();
  s->layout = given ? *given : gen::read_layout(f.layout);
  s->camera = read_camera(f.camera);
  for (const auto& r : f.ramps) s->options.floor.ramps.push_back(render::parse_ramp(r, s->layout, "--ramp"));
  for (const auto& b : f.bumps) s->options.floor.bumps.push_back(render::parse_bump(b, s->layout, "--bump"));
  s->options.clutter = f.clutter;
  s->options.supersample = f.supersample;
  s->options.degrade = f.d;
  s->options.check();
  return s;
}

void write_image(const std::string& path, const cv::Mat& img) {
  const std::string ext = std::filesystem::path(path).extension().string();
  if (ext != ".png" && ext != ".jpg" && ext != ".jpeg" && ext != ".pgm" && ext != ".tif" && ext != ".tiff" && ext != ".bmp")
    throw_input_error("-o", "'" + path + "': give an image name ending in .png, .jpg, .pgm, .tif or .bmp");
  std::vector<unsigned char> buf;
  if (!cv::imencode(ext, img, buf)) throw_input_error(path, "OpenCV cannot encode this image type");
  const auto parent = std::filesystem::path(path).parent_path();
  if (!parent.empty()) ensure_directory(parent, "-o");
  write_file_atomic(path, std::string(buf.begin(), buf.end()));
}

}  // namespace

Command add_render_command(CLI::App& parent) {
  auto f = std::make_shared<SceneFlags>();
  auto pose = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  auto truth = std::make_shared<std::string>();
  CLI::App* sub = parent.add_subcommand("render", "One camera view of a layout, with ground truth");
  add_scene_flags(sub, *f);
  sub->add_option("--pose", *pose, "route=ID,s=MM[,lateral=MM,height=MM,yaw=DEG,pitch=DEG,roll=DEG] or x=,y=,z=,heading=,pitch=,roll=")->required();
  sub->add_option("-o,--out", *out, "Output image (.png, .jpg, .pgm, .tif)")->required();
  sub->add_option("--truth", *truth, "Also write the view's ground truth (decode's fields) as JSON");
  sub->footer(
      "Examples:\n"
      "  guidepath render --layout out/wh/layout.json --camera examples/cameras/forward.json --pose route=main,s=3000 -o view.png\n"
      "  guidepath render --layout out/wh/layout.json --camera examples/cameras/head.json --pose route=main,s=500 --blur 1 --noise 4 -o head.png");
  return {sub, [f, pose, out, truth] {
            const auto s = load_scene(*f);
            const render::Scene scene(s->layout);
            const CameraPose p = render::parse_pose(*pose, s->layout, s->camera, s->options.floor, "--pose");
            const render::ViewGeometry view(s->camera, p, s->options.floor);
            const auto fp = render::view_footprint(view, 4);
            double hit[3];
            bool any = false;
            for (double u : {0.0, s->camera.width / 2.0, s->camera.width - 1.0})
              for (double v : {0.0, s->camera.height / 2.0, s->camera.height - 1.0}) any = any || view.floor_at_pixel(u, v, hit);
            if (!any) throw_input_error("--pose", "the camera sees no floor from this pose (it looks above the horizon); pitch it down");
            render::RenderStats st;
            const cv::Mat img = render::render_view(scene, view, s->options, &st);
            write_image(*out, img);
            const auto t = render::view_truth(scene, view, std::filesystem::path(*out).filename().string());
            if (!truth->empty()) write_file_atomic(*truth, t.dump(1) + "\n");
            std::cout << "wrote " << *out << " (" << img.cols << "x" << img.rows << ", " << st.glyphs_drawn << " glyphs drawn, "
                      << st.time_ms << " ms)\n";
            if (t.value("status", "") == "fix")
              std::cout << "principal point: route " << t["route"].get<std::string>() << ", index " << t["index"] << ", s = " << t["s_mm"].get<double>()
                        << " mm, lateral = " << t["lateral_mm"].get<double>() << " mm; " << t["symbols"] << " whole glyphs in view\n";
            else
              std::cout << "principal point: " << t.value("reason", "") << "\n";
            return 0;
          }};
}

Command add_simulate_command(CLI::App& parent) {
  auto f = std::make_shared<SceneFlags>();
  auto d = std::make_shared<render::DriveOptions>();
  auto out = std::make_shared<std::string>();
  auto install = std::make_shared<std::string>();
  auto rect = std::make_shared<std::string>();
  auto approach = std::make_shared<double>(30);
  CLI::App* sub = parent.add_subcommand("simulate", "Drive a camera along a route (or towards a rectangle): frames (PNG folder or video) and truth.jsonl");
  add_scene_flags(sub, *f, false);
  sub->add_option("--rect", *rect, "W,H[,FRAME] mm: drive towards one rectangle (a filled one, or a dock marker's frame FRAME mm wide) instead of a layout; "
                                   "--from/--to are then distances from its centre (default 3000 to 1200)");
  sub->add_option("--approach", *approach, "With --rect: approach direction from the rectangle's -Y axis, degrees (default 30; 0 looks square on and f is unobservable)");
  sub->add_option("--route", d->route, "Route id (default: the first)");
  sub->add_option("--from", d->from_mm, "Start arc length, mm (default 0)");
  sub->add_option("--to", d->to_mm, "End arc length, mm (default: the route's end)");
  sub->add_option("--speed", d->speed_mm_s, "Speed, mm/s (default 1000)");
  sub->add_option("--fps", d->fps, "Frame rate (default 30)");
  sub->add_option("--exposure-ms", d->exposure_ms, "Exposure: motion blur = speed x exposure (default 2)");
  sub->add_option("--lateral", d->lateral_mm, "Lateral offset of the camera's nadir, mm");
  sub->add_option("--lateral-wander", d->lateral_wander_mm, "Amplitude of lateral wander, mm");
  sub->add_option("--yaw", d->yaw_deg, "Yaw relative to the track, degrees");
  sub->add_option("--yaw-wander", d->yaw_wander_deg, "Amplitude of yaw wander, degrees");
  sub->add_option("--rock-pitch", d->rock_pitch_deg, "Body rocking in pitch, degrees");
  sub->add_option("--rock-roll", d->rock_roll_deg, "Body rocking in roll, degrees");
  sub->add_option("--height", d->height_mm, "Camera height, mm (default: the camera's mount)");
  sub->add_option("--frames", d->max_frames, "At most this many frames");
  sub->add_option("--install", *install,
                  "Install file (guidepath-install/1): strips reversed, swapped, foreign, missing or shifted and glyphs damaged, as laid "
                  "differently from the layout; the truth stays the layout's");
  sub->add_option("-o,--out", *out, "Folder for frame_NNNNNN.png + truth.jsonl, or a video name (.avi) with truth.jsonl beside it")->required();
  sub->footer(
      "Example:\n"
      "  guidepath simulate --layout out/wh/layout.json --camera examples/cameras/forward.json --route main --from 1000 --to 3000 \\\n"
      "      --speed 1500 --lateral-wander 20 --rock-pitch 1 -o out/drive\n"
      "  guidepath simulate --layout out/wh/layout.json --camera examples/cameras/cart.json --install examples/install-faulty.json \\\n"
      "      --route main --from 1500 --to 5500 -o out/faulty-drive\n"
      "  guidepath simulate --rect 600,400,50 --camera examples/cameras/forward.json --clutter --from 2500 --to 900 -o out/dock-drive");
  return {sub, [f, d, out, install, rect, approach] {
            if (!rect->empty()) {
              if (!f->layout.empty()) throw_input_error("--rect", "drives towards a rectangle without a layout; leave out --layout");
              const std::vector<double> v = parse_numbers(*rect, "--rect", "give W,H or W,H,FRAME in mm");
              if (v.size() != 2 && v.size() != 3) throw_input_error("--rect", "give W,H or W,H,FRAME in mm");
              render::RectDriveOptions ro;
              ro.rect_width_mm = v[0];
              ro.rect_height_mm = v[1];
              ro.frame_mm = v.size() == 3 ? v[2] : 0;
              ro.from_mm = d->from_mm >= 0 ? d->from_mm : 3000;
              ro.to_mm = d->to_mm >= 0 ? d->to_mm : 1200;
              ro.approach_deg = *approach;
              ro.lateral_mm = d->lateral_mm;
              ro.lateral_wander_mm = d->lateral_wander_mm;
              ro.yaw_deg = d->yaw_deg;
              ro.yaw_wander_deg = d->yaw_wander_deg;
              ro.speed_mm_s = d->speed_mm_s;
              ro.fps = d->fps;
              ro.height_mm = d->height_mm;
              ro.max_frames = d->max_frames;
              ro.check();
              const gen::Layout layout = render::rect_layout(ro.rect_width_mm, ro.rect_height_mm, ro.frame_mm);
              const auto s = load_scene(*f, &layout);
              const render::Scene scene(s->layout);
              const int n = render::run_rect_simulation(scene, s->camera, s->options, ro, *out, [](int k, int total) {
                if (k % 10 == 0 || k == total) std::cerr << "simulate: frame " << k << "/" << total << "\r" << (k == total ? "\n" : "") << std::flush;
              });
              std::cout << "wrote " << n << " frames and truth.jsonl to " << *out << "\n";
              return 0;
            }
            if (f->layout.empty()) throw_input_error("--layout", "is required (or --rect W,H[,FRAME] for a drive towards a rectangle)");
            const auto s = load_scene(*f);
            d->seed = f->d.seed;
            const render::Installation inst = install->empty() ? render::Installation{} : render::read_installation(*install, s->layout);
            const render::Scene scene(s->layout, render::lay_tape(s->layout, inst));
            const int n = render::run_simulation(scene, s->camera, s->options, *d, *out, [](int k, int total) {
              if (k % 25 == 0 || k == total) std::cerr << "simulate: frame " << k << "/" << total << "\r" << (k == total ? "\n" : "") << std::flush;
            });
            std::cout << "wrote " << n << " frames and truth.jsonl to " << *out << "\n";
            return 0;
          }};
}

Command add_plan_command(CLI::App& parent) {
  auto layout = std::make_shared<std::string>();
  auto camera = std::make_shared<std::string>();
  auto o = std::make_shared<render::PlanOptions>();
  auto out = std::make_shared<std::string>();
  auto mount_h = std::make_shared<double>(0), mount_p = std::make_shared<double>(-1000), mount_r = std::make_shared<double>(0);
  CLI::App* sub = parent.add_subcommand("plan", "Will this camera and mounting read this tape? Glyphs in view, module px, the module to use");
  sub->add_option("--layout", *layout, "layout.json written by gen")->required();
  sub->add_option("--camera", *camera, "Camera file with a mount (height_mm, pitch_deg, roll_deg)")->required();
  sub->add_option("--height", *mount_h, "Override the mount height, mm");
  sub->add_option("--pitch", *mount_p, "Override the mount pitch below the horizontal, degrees");
  sub->add_option("--roll", *mount_r, "Override the mount roll, degrees");
  sub->add_option("--route", o->route, "Only this route");
  sub->add_option("--step-mm", o->step_mm, "Evaluate every this many mm (default one pitch; at most 2000 positions per route)");
  sub->add_option("--target-px", o->target_module_px, "Smallest module the decoder should see, px (default 3)");
  sub->add_option("--lateral", o->lateral_mm, "Lateral offset of the vehicle from the track, mm");
  sub->add_option("--yaw", o->yaw_deg, "Yaw of the vehicle relative to the track, degrees");
  sub->add_option("--foreign-limit", o->max_foreign_match,
                  "The limit decode will run with (its --foreign-limit, default 1e-4): how often a tape not in the layout may fix; it sets how many glyphs a fix needs");
  sub->add_option("-o,--out", *out, "Folder for plan.json and plan.png")->required();
  sub->footer(
      "Examples:\n"
      "  guidepath plan --layout out/wh/layout.json --camera examples/cameras/forward.json -o out/plan-forward\n"
      "  guidepath plan --layout out/wh/layout.json --camera examples/cameras/head.json -o out/plan-head");
  return {sub, [layout, camera, o, out, mount_h, mount_p, mount_r] {
            const gen::Layout l = gen::read_layout(*layout);
            Camera c = read_camera(*camera);
            if (*mount_h > 0 || *mount_p > -999) {
              CameraMount m = c.mount.value_or(CameraMount{});
              if (*mount_h > 0) m.height_mm = *mount_h;
              if (*mount_p > -999) m.pitch_deg = *mount_p;
              m.roll_deg = *mount_r;
              c.mount = m;
              c.check();
            }
            const render::Scene scene(l);
            const render::FloorShape floor;
            const render::PlanReport rep = render::plan_camera(scene, c, floor, *o);
            const cv::Mat pic = render::plan_picture(scene, c, floor, rep, *o);
            ensure_directory(*out, "-o");
            FileBatch batch(*out);
            std::vector<unsigned char> buf;
            cv::imencode(".png", pic, buf);
            batch.add("plan.png", std::string(buf.begin(), buf.end()));
            batch.add("plan.json", rep.to_json().dump(1) + "\n");
            batch.commit();
            std::cout << rep.summary() << "wrote " << *out << "/plan.json, plan.png\n";
            return 0;
          }};
}

}  // namespace guidepath::app
