// libFuzzer: the rectangle solvers on arbitrary corners (8 doubles). No
// crash; a solution said to be ok has finite, positive numbers; check_quad
// and the solvers agree on what is a valid quad.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>

#include "common/rectangle.h"

namespace gr = guidepath::rect;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 8 * sizeof(double)) return 0;
  double v[8];
  std::memcpy(v, data, sizeof v);
  gr::Quad q;
  for (int i = 0; i < 4; ++i) q[static_cast<std::size_t>(i)] = cv::Vec2d(v[2 * i], v[2 * i + 1]);
  gr::SolveOptions o;
  o.principal_point = {640, 480};
  const bool valid = gr::check_quad(q).empty();
  for (const gr::Solution& s : {gr::solve_clc(q, o), gr::solve_vp(q, o), gr::solve_known_focal(q, 1000, o)}) {
    if (!valid && s.status != gr::Status::invalid_quad) std::abort();
    if (s.ok() && (!std::isfinite(s.f_px) || !(s.f_px > 0) || !std::isfinite(s.aspect) || !(s.aspect > 0) || !std::isfinite(s.camera_rect[0]))) std::abort();
  }
  if (valid) (void)gr::predicted_sigma_f(q, o, 0.5);
  (void)gr::cyclic_order(q);
  return 0;
}
