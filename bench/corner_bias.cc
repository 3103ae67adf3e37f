// Glyph corner error (issue 5/6 diagnosis): the decoder's glyph corners
// against the rendered truth on forward-camera views, per glyph type and
// corner, split along and across the track (image pixels; positive along =
// towards column 5, across = towards row 5), mean and RMS; the outline's
// corners (glyph_detect.cc) and the refined ones (corner_refine.cc, what the
// position and the pose use), and the refined corners' RMS by module size
// (decoder.cc's corner_sigma_px). Glyphs cut by the image border left out.
// Usage: corner_bias [blur_px=0 [motion_blur_px=0]] (the motion blur along
// the image's columns, about the tape's direction in these views)
#include <cmath>
#include <cstdio>
#include <random>

#include "common/camera.h"
#include "common/templates.h"
#include "decode/decoder.h"
#include "gen/path_file.h"
#include "render/render_view.h"
#include "render/track_pose.h"
using namespace guidepath;
int main(int argc, char** argv) {
  const double blur = argc > 1 ? atof(argv[1]) : 0, motion = argc > 2 ? atof(argv[2]) : 0;
  gen::Layout layout = gen::build_layout(gen::read_path_file(GUIDEPATH_SOURCE_DIR "/examples/warehouse.json"), gen::GenOptions{});
  render::Scene scene(layout);
  Camera cam = read_camera(GUIDEPATH_SOURCE_DIR "/examples/cameras/forward.json");
  decode::Decoder dec(layout, cam);  // with a camera file the fix's corners are refined
  double sum[2][2][4][2] = {}, sq[2][2][4][2] = {};
  int cnt[2][2][4] = {};
  const double bins[] = {1.5, 2, 2.5, 3, 4, 6, 1e9};
  double bin_sq[7] = {};
  int bin_n[7] = {};
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> us(500, 9000);
  const double m = layout.tape.module_mm, half = 2.5;
  for (int k = 0; k < 20; ++k) {
    render::TrackPose t{"main", us(rng), 0, 400, 0, 40, 0};
    render::RenderOptions ro;
    ro.degrade.blur_sigma_px = blur;
    ro.degrade.motion_blur_px = motion;
    ro.degrade.motion_blur_deg = 90;
    render::ViewGeometry view(cam, render::camera_pose_from_track(layout, ro.floor, t, "x"), ro.floor);
    cv::Mat img = render::render_view(scene, view, ro);
    decode::Fix f = dec.decode(img);
    for (const auto& g : f.glyphs) {
      if (g.sampled || g.confidence < 0.75 || !g.fine || g.clipped) continue;
      // The nearest truth glyph.
      double best = 1e9;
      const gen::Glyph* bg = nullptr;
      for (const auto& tg : scene.glyphs()) {
        double u, v;
        if (!view.pixel_of_floor(tg.pose.x_mm, tg.pose.y_mm, u, v)) continue;
        double d = std::hypot(u - g.centre.x, v - g.centre.y);
        if (d < best) {
          best = d;
          bg = &tg;
        }
      }
      if (!bg || best > 3) continue;
      const double ct = std::cos(bg->pose.heading_rad), sn = std::sin(bg->pose.heading_rad);
      static const double cc[4][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
      cv::Point2d tc[4];
      for (int c = 0; c < 4; ++c) {
        const double u = (cc[c][0] * 2 * half - half) * m, w = (half - cc[c][1] * 2 * half) * m;
        double px, py;
        view.pixel_of_floor(bg->pose.x_mm + u * ct - w * sn, bg->pose.y_mm + u * sn + w * ct, px, py);
        tc[c] = {px, py};
      }
      // The detected corners' order: the rotation nearest the truth.
      double be = 1e9;
      int brot = 0;
      for (int r = 0; r < 4; ++r) {
        double e = 0;
        for (int c = 0; c < 4; ++c) e += cv::norm(g.fine_corners[(c + r) % 4] - tc[c]);
        if (e < be) {
          be = e;
          brot = r;
        }
      }
      const cv::Point2d along = (tc[1] - tc[0]) / cv::norm(tc[1] - tc[0]), across = (tc[3] - tc[0]) / cv::norm(tc[3] - tc[0]);
      int bin = 0;
      while (g.module_px >= bins[bin]) ++bin;
      for (int which = 0; which < 2; ++which)
        for (int c = 0; c < 4; ++c) {
          const cv::Point2d e = (which ? g.fine_corners : g.corners)[(c + brot) % 4] - tc[c];
          const double a = e.dot(along), x = e.dot(across);
          sum[which][bg->bit][c][0] += a;
          sum[which][bg->bit][c][1] += x;
          sq[which][bg->bit][c][0] += a * a;
          sq[which][bg->bit][c][1] += x * x;
          cnt[which][bg->bit][c]++;
          if (which) {
            bin_sq[bin] += 0.5 * (a * a + x * x);
            bin_n[bin]++;
          }
        }
    }
  }
  for (int which = 0; which < 2; ++which) {
    std::printf("%s corners:\n", which ? "refined" : "outline");
    for (int b = 0; b < 2; ++b)
      for (int c = 0; c < 4; ++c) {
        const int n = std::max(1, cnt[which][b][c]);
        std::printf("  %s corner %d: along %+.3f across %+.3f px, RMS %.3f / %.3f (n %d)\n", b ? "E" : "H", c, sum[which][b][c][0] / n,
                    sum[which][b][c][1] / n, std::sqrt(sq[which][b][c][0] / n), std::sqrt(sq[which][b][c][1] / n), cnt[which][b][c]);
      }
  }
  std::printf("refined corners' RMS error per axis by module size:\n");
  for (int k = 0; k < 7; ++k) {
    if (bin_n[k] == 0) continue;
    std::printf("  modules %4.1f-%-4.1f px: %.3f px (n %d)\n", k ? bins[k - 1] : 0.0, bins[k] > 1e8 ? 99.0 : bins[k], std::sqrt(bin_sq[k] / bin_n[k]), bin_n[k]);
  }
}
