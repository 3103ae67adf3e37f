#include "common/window_profile.h"

#include <algorithm>
#include <stdexcept>

#include "common/error.h"
#include "common/primitive.h"

namespace guidepath {

namespace {

// Weights of every k-window for several k at once, from one prefix-sum pass.
std::vector<int> profile(const MSequence& seq, const std::vector<int>& ks) {
  const int kmax = *std::max_element(ks.begin(), ks.end());
  const std::uint64_t N = seq.period();
  const auto words = seq.generate_packed(0, N + static_cast<std::uint64_t>(kmax));
  std::vector<int> prefix(N + static_cast<std::uint64_t>(kmax) + 1, 0);
  for (std::uint64_t j = 0; j < N + static_cast<std::uint64_t>(kmax); ++j) prefix[j + 1] = prefix[j] + MSequence::packed_bit(words, j);
  std::vector<int> d;
  for (int k : ks) {
    int best = k;
    for (std::uint64_t i = 0; i < N && best > 0; ++i) best = std::min(best, prefix[i + static_cast<std::uint64_t>(k)] - prefix[i]);
    d.push_back(best);
  }
  return d;
}

}  // namespace

std::vector<int> window_distances(const MSequence& seq, const std::vector<int>& ks) {
  if (ks.empty()) return {};
  std::vector<int> valid;
  for (int k : ks) valid.push_back(std::max(k, seq.order()));
  if (seq.order() > kMaxProfileOrder) return std::vector<int>(ks.size(), -1);
  auto d = profile(seq, valid);
  for (std::size_t i = 0; i < ks.size(); ++i)
    if (ks[i] < seq.order()) d[i] = -1;
  return d;
}

int window_distance(const MSequence& seq, int k) { return window_distances(seq, {k}).front(); }

gf2::Poly best_profile_polynomial(int n, int k) {
  if (n < kMinOrder || n > 16) throw_input_error("--best-for", "the profile search scans every primitive polynomial: orders 2..16");
  if (k < n || k > 4 * n + 64) throw_input_error("--best-for", "k must be between the order and 4n + 64");
  const std::vector<int> ks = {k, k + 2, k + 4, k + 6};
  gf2::Poly best = 0;
  std::vector<int> best_d;
  for_each_primitive(n, [&](gf2::Poly p) {
    const MSequence seq(p);
    const auto d = profile(seq, ks);
    if (best == 0 || d > best_d) {
      best = p;
      best_d = d;
    }
    return true;
  });
  return best;
}

}  // namespace guidepath
