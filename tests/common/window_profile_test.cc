#include "common/window_profile.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "common/primitive.h"

namespace guidepath {
namespace {

// DESIGN.md "Trust": the measured profiles of the SPEC default polynomials.
TEST(WindowProfile, MatchesDesignTable) {
  EXPECT_EQ(window_distances(MSequence(0x11d), {8, 10, 12, 14, 16, 20, 24}), (std::vector<int>{1, 1, 2, 3, 4, 5, 7}));
  EXPECT_EQ(window_distances(MSequence(0x1053), {12, 14, 16, 18, 20, 24, 30, 36}), (std::vector<int>{1, 1, 1, 2, 3, 4, 6, 8}));
  EXPECT_EQ(window_distances(MSequence(0x1002d), {16, 20, 24, 28, 30, 32, 40, 48}), (std::vector<int>{1, 1, 1, 2, 3, 5, 6, 9}));
  EXPECT_EQ(window_distance(MSequence(0x1053), 11), -1);  // shorter than the order
}

TEST(WindowProfile, BestPolynomialBeatsTheDefault) {
  // DESIGN: of the 144 primitive polynomials of order 12 the best reach
  // d(16) = 2, d(18) = 3, d(20) = 4, d(24) = 5 (e.g. 0x17ad).
  const gf2::Poly p = best_profile_polynomial(12, 16);
  ASSERT_TRUE(is_primitive(p));
  const auto d = window_distances(MSequence(p), {16, 18, 20, 24});
  EXPECT_GE(d[0], 2);
  EXPECT_GE(d[1], 3);
  const auto d17ad = window_distances(MSequence(0x17ad), {16, 18, 20, 24});
  EXPECT_EQ(d17ad, (std::vector<int>{2, 3, 4, 5}));
  EXPECT_GE(d, window_distances(MSequence(0x1053), {16, 18, 20, 24}));
}

// The decoder's rules (b) and (c) as plan counts them. (b): the bound
// sum_i eps^w_k(i) summed here window by window from the bits, for the
// order-8 default: the first k whose bound passes is the answer and the one
// before it does not. (c): positions 2^-k <= limit, and with one misread
// positions (1 + k) 2^-k <= limit.
TEST(WindowProfile, FewestReadsForTheAcceptanceRule) {
  const MSequence seq(0x11d);
  const std::uint64_t N = seq.period();
  auto bound = [&](int k) {
    const auto bits = seq.generate_packed(0, N + static_cast<std::uint64_t>(k));
    double B = 0;
    for (std::uint64_t i = 0; i < N; ++i) {
      int w = 0;
      for (int j = 0; j < k; ++j) w += MSequence::packed_bit(bits, i + static_cast<std::uint64_t>(j));
      B += std::pow(1e-4, w);
    }
    return B;
  };
  const int k = wrong_fix_min_reads(seq, 1e-4, 1e-9);
  ASSERT_GT(k, 8);
  EXPECT_LE(bound(k), 1e-9);
  EXPECT_GT(bound(k - 1), 1e-9);
  EXPECT_GT(wrong_fix_min_reads(seq, 1e-3, 1e-9), k);  // glyphs misread more often need more
  EXPECT_EQ(wrong_fix_min_reads(seq, 1e-4, 1e-9, k - 1), -1);
  EXPECT_EQ(wrong_fix_min_reads(MSequence(default_polynomial(23)), 1e-4, 1e-9), -1);  // not computed
  EXPECT_THROW(wrong_fix_min_reads(seq, 0, 1e-9), std::invalid_argument);
  EXPECT_EQ(foreign_min_reads(1000, 1e-4), 24);  // 1000 / 2^24 = 6e-5, / 2^23 = 1.2e-4
  EXPECT_EQ(foreign_min_reads(1024, 1.0 / 1024), 20);  // exactly at the limit
  const int one = foreign_min_reads(1000, 1e-4, 1);
  EXPECT_LE(1000.0 * (1 + one) * std::pow(0.5, one), 1e-4);
  EXPECT_GT(1000.0 * one * std::pow(0.5, one - 1), 1e-4);
  EXPECT_THROW(foreign_min_reads(1000, 1.5), std::invalid_argument);
}

}  // namespace
}  // namespace guidepath
