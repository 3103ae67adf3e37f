#include "common/primitive.h"

#include <gtest/gtest.h>

#include <array>

#include "common/error.h"
#include "common/factor.h"

namespace guidepath {
namespace {

// phi(2^n - 1) / n for n = 2..24 (the list, OEIS A011260).
constexpr std::array<std::uint64_t, 23> kCounts = {1,    2,     2,     6,     6,      18,     16,     48,
                                                   60,   176,   144,   630,   756,    1800,   2048,   7710,
                                                   7776, 27594, 24000, 84672, 120032, 356960, 276480};

TEST(Primitive, ExpectedCountsFromTotient) {
  for (int n = 2; n <= 24; ++n) EXPECT_EQ(expected_primitive_count(n), kCounts[n - 2]) << "n=" << n;
}

// Enumeration of all 2^(n-1) candidates of each degree; n = 2..24 takes a
// few seconds in a Release build.
TEST(Primitive, EnumerationCountsMatchTotientUpTo24) {
  for (int n = 2; n <= 24; ++n) EXPECT_EQ(count_primitive(n), kCounts[n - 2]) << "n=" << n;
}

TEST(Primitive, EnumerationStreamsInIncreasingOrderAndStops) {
  std::vector<gf2::Poly> got;
  for_each_primitive(4, [&](gf2::Poly p) {
    got.push_back(p);
    return true;
  });
  EXPECT_EQ(got, (std::vector<gf2::Poly>{0x13, 0x19}));
  int seen = 0;
  for_each_primitive(20, [&](gf2::Poly) { return ++seen < 3; });
  EXPECT_EQ(seen, 3);
}

TEST(Primitive, ThesisTable1IsPrimitiveAndDefault) {
  // Thesis Table 1 (n = 4..10), SPEC §1.
  const std::array<gf2::Poly, 7> table1 = {0x13, 0x25, 0x43, 0x89, 0x11d, 0x211, 0x409};
  for (int n = 4; n <= 10; ++n) {
    EXPECT_TRUE(is_primitive(table1[n - 4])) << gf2::to_hex(table1[n - 4]);
    EXPECT_EQ(default_polynomial(n), table1[n - 4]);
  }
}

TEST(Primitive, DefaultsOutsideTable1AreLeastWeightSmallestMask) {
  EXPECT_EQ(default_polynomial(2), 0x7u);
  EXPECT_EQ(default_polynomial(3), 0xbu);
  EXPECT_EQ(default_polynomial(12), 0x1053u);   // DESIGN.md
  EXPECT_EQ(default_polynomial(16), 0x1002du);  // DESIGN.md
  for (int n = 2; n <= 63; ++n) {
    const gf2::Poly d = default_polynomial(n);
    ASSERT_TRUE(is_primitive(d)) << n;
    ASSERT_EQ(gf2::degree(d), n);
    if (n >= 4 && n <= 10) continue;
    // No primitive polynomial of smaller weight, or same weight and smaller mask.
    if (n <= 20) {
      for_each_primitive(n, [&](gf2::Poly p) {
        const int wp = __builtin_popcountll(p), wd = __builtin_popcountll(d);
        EXPECT_FALSE(wp < wd || (wp == wd && p < d)) << "n=" << n << " " << gf2::to_hex(p);
        return p < d;  // masks stream in increasing order
      });
    }
  }
  EXPECT_THROW(default_polynomial(1), std::invalid_argument);
  EXPECT_THROW(default_polynomial(64), std::invalid_argument);
}

TEST(Primitive, CheckSaysWhyNot) {
  const auto a = check_primitive(0x12);  // x^4 + x
  EXPECT_FALSE(a.primitive);
  EXPECT_FALSE(a.irreducible);
  EXPECT_EQ(a.factor, 2u);

  const auto b = check_primitive(0x15);  // x^4 + x^2 + 1 = (x^2+x+1)^2
  EXPECT_FALSE(b.irreducible);
  EXPECT_EQ(b.factor, 0x7u);

  const auto c = check_primitive(0x1f);  // x^4+x^3+x^2+x+1: irreducible, x^5 = 1
  EXPECT_TRUE(c.irreducible);
  EXPECT_FALSE(c.primitive);
  EXPECT_EQ(c.order_of_x, 5u);

  const auto d = check_primitive(0x1053);
  EXPECT_TRUE(d.primitive);
  EXPECT_EQ(d.order_of_x, 4095u);

  // A reducible polynomial with odd weight and square-free: (x^3+x+1)(x^4+x+1).
  const auto e = check_primitive(gf2::mul(0xb, 0x13));
  EXPECT_FALSE(e.irreducible);
  EXPECT_TRUE(e.factor == 0xb || e.factor == 0x13) << gf2::to_hex(e.factor);
}

TEST(Primitive, OrderChecksNameTheFlag) {
  EXPECT_NO_THROW(check_order(2, "--order"));
  EXPECT_NO_THROW(check_order(63, "--order"));
  try {
    check_order(70, "--order");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("--order: order 70", 0), 0u) << e.what();
  }
}

}  // namespace
}  // namespace guidepath
