#pragma once
// Ground truth of a view, with exactly the fields `decode` outputs (SPEC §4),
// computed from geometry: the ray through the principal point meets the
// floor; that point's (s, lateral) on the nearest route; the camera's nadir,
// height and angles relative to the track there.
#include <nlohmann/json.hpp>
#include <string>

#include "render/render_view.h"

namespace guidepath::render {

nlohmann::json view_truth(const Scene& scene, const ViewGeometry& view, const std::string& image_name);

// Printed glyphs whose four corners all project inside the image.
struct VisibleGlyphs {
  std::vector<int> glyphs;         // positions in scene.glyphs()
  std::vector<double> module_px;   // each one's smallest projected module edge
  double min_module_px = 0;        // the smallest of them
};
// With include_omitted, glyph cells left out at crossings count too.
VisibleGlyphs visible_glyphs(const Scene& scene, const ViewGeometry& view, int route = -1, bool include_omitted = false);

}  // namespace guidepath::render
