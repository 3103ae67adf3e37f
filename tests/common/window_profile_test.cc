#include "common/window_profile.h"

#include <gtest/gtest.h>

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

}  // namespace
}  // namespace guidepath
