// Glyph corner bias (issue 5/6 diagnosis): the decoder's glyph corners
// against the rendered truth on clean forward-camera views, per glyph type
// and corner, split along and across the track (image pixels; positive
// along = towards column 5, across = towards row 5). Usage: corner_bias [blur_px=0]
#include "decode/decoder.h"
#include "render/render_view.h"
#include "render/track_pose.h"
#include "common/templates.h"
#include "gen/path_file.h"
#include "common/camera.h"
#include <cstdio>
#include <random>
using namespace guidepath;
int main(int argc, char** argv) {
  const double blur = argc > 1 ? atof(argv[1]) : 0;
  gen::Layout layout = gen::build_layout(gen::read_path_file(GUIDEPATH_SOURCE_DIR "/examples/warehouse.json"), gen::GenOptions{});
  render::Scene scene(layout);
  Camera cam = read_camera(GUIDEPATH_SOURCE_DIR "/examples/cameras/forward.json");
  decode::Decoder dec(layout, std::nullopt);
  double sum[2][4][2] = {}; int cnt[2][4] = {};
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> us(500, 9000);
  const double m = layout.tape.module_mm, half = 2.5;
  for (int k = 0; k < 20; ++k) {
    render::TrackPose t{"main", us(rng), 0, 400, 0, 40, 0};
    render::RenderOptions ro; ro.degrade.blur_sigma_px = blur;
    render::ViewGeometry view(cam, render::camera_pose_from_track(layout, ro.floor, t, "x"), ro.floor);
    cv::Mat img = render::render_view(scene, view, ro);
    decode::Fix f = dec.decode(img);
    for (const auto& g : f.glyphs) {
      if (g.sampled || g.confidence < 0.75) continue;
      // nearest truth glyph
      double best = 1e9; const gen::Glyph* bg = nullptr;
      for (const auto& tg : scene.glyphs()) {
        double u, v; if (!view.pixel_of_floor(tg.pose.x_mm, tg.pose.y_mm, u, v)) continue;
        double d = std::hypot(u - g.centre.x, v - g.centre.y); if (d < best) { best = d; bg = &tg; }
      }
      if (!bg || best > 3) continue;
      const double ct = std::cos(bg->pose.heading_rad), sn = std::sin(bg->pose.heading_rad);
      static const double cc[4][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
      cv::Point2d tc[4];
      for (int c = 0; c < 4; ++c) {
        const double u = (cc[c][0] * 2 * half - half) * m, w = (half - cc[c][1] * 2 * half) * m;
        double px, py; view.pixel_of_floor(bg->pose.x_mm + u * ct - w * sn, bg->pose.y_mm + u * sn + w * ct, px, py); tc[c] = {px, py};
      }
      // match detected corner order: try 4 rotations and reversal via min error
      double be = 1e9; int brot = 0;
      for (int r = 0; r < 4; ++r) { double e = 0; for (int c = 0; c < 4; ++c) e += cv::norm(g.corners[(c + r) % 4] - tc[c]); if (e < be) { be = e; brot = r; } }
      const cv::Point2d along = (tc[1] - tc[0]) / cv::norm(tc[1] - tc[0]), across = (tc[3] - tc[0]) / cv::norm(tc[3] - tc[0]);
      for (int c = 0; c < 4; ++c) {
        cv::Point2d e = g.corners[(c + brot) % 4] - tc[c];
        sum[bg->bit][c][0] += e.dot(along); sum[bg->bit][c][1] += e.dot(across); cnt[bg->bit][c]++;
      }
    }
  }
  for (int b = 0; b < 2; ++b) for (int c = 0; c < 4; ++c) printf("bit %d (%s) corner %d: along %+.3f across %+.3f px (n %d)\n", b, b ? "E" : "H", c, sum[b][c][0] / cnt[b][c], sum[b][c][1] / cnt[b][c], cnt[b][c]);
}
