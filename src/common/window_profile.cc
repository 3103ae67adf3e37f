#include "common/window_profile.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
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

int foreign_max_errors(double positions, int k, double max_foreign_match) {
  // The chance grows with the errors allowed: the last e that passes.
  double tail = 0, c = 1;  // sum_{j <= e} C(k, j), C(k, e)
  int most = -1;
  for (int e = 0; e <= k; ++e) {
    if (e > 0) c = c * (k - e + 1) / e;
    tail += c;
    if (positions * tail * std::ldexp(1.0, -k) > max_foreign_match) break;
    most = e;
  }
  return most;
}

int foreign_min_reads(double positions, double max_foreign_match, int errors) {
  if (!(positions >= 1) || !(max_foreign_match > 0 && max_foreign_match < 1) || errors < 0)
    throw std::invalid_argument("foreign_min_reads: positions >= 1, max_foreign_match in (0, 1), errors >= 0");
  // The chance for `errors` falls as k grows (P(Binomial(k, 1/2) <= errors)):
  // the first k that passes is the answer.
  for (int k = std::max(errors, 1);; ++k)
    if (foreign_max_errors(positions, k, max_foreign_match) >= errors) return k;
}

int wrong_fix_min_reads(const MSequence& seq, double eps, double max_wrong_fix, int max_k) {
  if (!(eps > 0 && eps < 1) || !(max_wrong_fix > 0 && max_wrong_fix < 1) || max_k > 255)
    throw std::invalid_argument("wrong_fix_min_reads: eps and max_wrong_fix in (0, 1), max_k <= 255");
  const int n = seq.order();
  if (n > kMaxExactBoundOrder || max_k < n) return -1;
  const std::uint64_t N = seq.period();
  const auto words = seq.generate_packed(0, N + static_cast<std::uint64_t>(max_k));
  // w[i] = weight of the k-window at i, grown one glyph at a time.
  std::vector<std::uint8_t> w(N, 0);
  for (int k = 1; k <= max_k; ++k) {
    for (std::uint64_t i = 0; i < N; ++i) w[i] = static_cast<std::uint8_t>(w[i] + MSequence::packed_bit(words, i + static_cast<std::uint64_t>(k) - 1));
    if (k < n) continue;
    // Shifts by weight, then the bound: eps^w for each.
    std::vector<std::uint64_t> count(static_cast<std::size_t>(k) + 1, 0);
    for (std::uint64_t i = 0; i < N; ++i) ++count[w[i]];
    double B = 0;
    for (int d = 0; d <= k; ++d)
      if (count[static_cast<std::size_t>(d)]) B += static_cast<double>(count[static_cast<std::size_t>(d)]) * std::pow(eps, d);
    if (B <= max_wrong_fix) return k;
  }
  return -1;
}

}  // namespace guidepath
