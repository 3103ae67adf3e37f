// CLC.md §9, uncertainty gating: a first-order standard deviation of f
// from central differences on the (noisy) quad itself, 16 solves. Its
// ratio to f is the trust test: the f error of kept views tracks it.
#include <cmath>
#include <limits>

#include "common/rectangle.h"

namespace guidepath::rect {

double predicted_sigma_f(const Quad& q, const SolveOptions& o, double sigma_px) {
  const double inf = std::numeric_limits<double>::infinity();
  const double h = 1e-3 * std::max(1.0, sigma_px);
  double var = 0;
  for (int i = 0; i < 4; ++i)
    for (int c = 0; c < 2; ++c) {
      Quad a = q, b = q;
      a[static_cast<std::size_t>(i)][c] += h;
      b[static_cast<std::size_t>(i)][c] -= h;
      const Solution sa = solve_clc(a, o), sb = solve_clc(b, o);
      if (!sa.ok() || !sb.ok()) return inf;
      const double d = (sa.f_px - sb.f_px) / (2 * h);
      var += d * d;
    }
  return sigma_px * std::sqrt(var);
}

}  // namespace guidepath::rect
