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
  std::vector<int> glyphs;     // positions in scene.glyphs()
  double min_module_px = 0;    // smallest projected module edge among them
};
VisibleGlyphs visible_glyphs(const Scene& scene, const ViewGeometry& view, int route = -1);

}  // namespace guidepath::render
