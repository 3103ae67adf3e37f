#include "common/factor.h"

#include <gtest/gtest.h>

namespace guidepath {
namespace {

std::uint64_t product(const std::vector<PrimePower>& f) {
  std::uint64_t p = 1;
  for (const auto& x : f)
    for (int i = 0; i < x.exponent; ++i) p *= x.prime;
  return p;
}

TEST(Factor, PrimalityOnKnownValues) {
  EXPECT_FALSE(is_prime_u64(0));
  EXPECT_FALSE(is_prime_u64(1));
  EXPECT_TRUE(is_prime_u64(2));
  EXPECT_TRUE(is_prime_u64(2147483647ULL));
  EXPECT_TRUE(is_prime_u64(2305843009213693951ULL));  // 2^61 - 1
  EXPECT_FALSE(is_prime_u64(3215031751ULL));          // strong pseudoprime to bases 2, 3, 5, 7
  EXPECT_TRUE(is_prime_u64(18446744073709551557ULL)); // largest 64-bit prime
}

TEST(Factor, MersenneNumbersFactorCompletely) {
  for (int n = 1; n <= 64; ++n) {
    const auto& f = factor_mersenne(n);
    const std::uint64_t v = n == 64 ? ~0ULL : (1ULL << n) - 1;
    EXPECT_EQ(product(f), v) << "n=" << n;
    for (const auto& x : f) EXPECT_TRUE(is_prime_u64(x.prime)) << x.prime;
    for (std::size_t i = 1; i < f.size(); ++i) EXPECT_LT(f[i - 1].prime, f[i].prime);
  }
  // Spot checks: 2^63 - 1 = 7^2 * 73 * 127 * 337 * 92737 * 649657.
  const auto& f63 = factor_mersenne(63);
  ASSERT_EQ(f63.size(), 6u);
  EXPECT_EQ(f63[0].prime, 7u);
  EXPECT_EQ(f63[0].exponent, 2);
  EXPECT_EQ(f63[5].prime, 649657u);
  EXPECT_EQ(factor_mersenne(61).size(), 1u);
}

TEST(Factor, Totient) {
  EXPECT_EQ(euler_phi(15, factor_u64(15)), 8u);
  EXPECT_EQ(euler_phi(4095, factor_mersenne(12)), 1728u);  // 144 * 12
}

}  // namespace
}  // namespace guidepath
