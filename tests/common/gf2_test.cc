#include "common/gf2.h"

#include <gtest/gtest.h>

#include <random>

#include "common/error.h"

namespace guidepath::gf2 {
namespace {

// Schoolbook product with reduction after each shift, the slow reference.
Poly reference_mulmod(Poly a, Poly b, Poly m) {
  const int n = degree(m);
  Poly r = 0;
  a = mod(a, m);
  for (int i = 0; i < 64; ++i) {
    if ((b >> i) & 1u) r ^= a;
    a <<= 1;
    if ((a >> n) & 1u) a ^= m;
  }
  return r;
}

TEST(Gf2, DegreeAndFormatting) {
  EXPECT_EQ(degree(0), -1);
  EXPECT_EQ(degree(1), 0);
  EXPECT_EQ(degree(0x13), 4);
  EXPECT_EQ(degree(0x8000000000000003ULL), 63);
  EXPECT_EQ(to_hex(0x1053), "0x1053");
  EXPECT_EQ(to_algebraic(0x13), "x^4+x+1");
  EXPECT_EQ(taps(0x1053), (std::vector<int>{12, 6, 4, 1, 0}));
  EXPECT_EQ(from_taps({12, 6, 4, 1, 0}), 0x1053u);
}

TEST(Gf2, ProductsAndRemainders) {
  EXPECT_EQ(mul(0x3, 0x3), 0x5u);            // (x+1)^2 = x^2+1
  EXPECT_EQ(mul(0x7, 0x3), 0x9u);            // (x^2+x+1)(x+1) = x^3+1
  EXPECT_EQ(mod(0x9, 0x7), 0u);
  EXPECT_EQ(mod(0x13, 0x7), mod(0x13 ^ (0x7 << 2), 0x7));
  Poly q, r;
  divmod(0x9, 0x3, q, r);
  EXPECT_EQ(q, 0x7u);
  EXPECT_EQ(r, 0u);
  EXPECT_EQ(gcd(mul(0x7, 0xb), mul(0x7, 0xd)), 0x7u);
  EXPECT_EQ(gcd(0x13, 0x25), 1u);
  EXPECT_EQ(derivative(0x13), 0x1u);   // d/dx (x^4+x+1) = 1
  EXPECT_EQ(derivative(0xf), 0x5u);    // x^3+x^2+x+1 -> x^2+1
  EXPECT_THROW(mul(Poly{1} << 40, Poly{1} << 30), std::overflow_error);
}

TEST(Gf2, WideProductMatchesShiftAndAdd) {
  std::mt19937_64 rng(1);
  for (int t = 0; t < 2000; ++t) {
    const Poly a = rng(), b = rng();
    Wide ref;
    for (int i = 0; i < 64; ++i)
      if ((b >> i) & 1u) {
        ref.lo ^= a << i;
        if (i) ref.hi ^= a >> (64 - i);
      }
    const Wide w = clmul(a, b);
    ASSERT_EQ(w.lo, ref.lo);
    ASSERT_EQ(w.hi, ref.hi);
  }
}

TEST(Gf2, BarrettRingMatchesReference) {
  std::mt19937_64 rng(2);
  for (int n : {1, 2, 3, 7, 8, 12, 31, 32, 33, 48, 62, 63}) {
    for (int trial = 0; trial < 20; ++trial) {
      const Poly m = (Poly{1} << n) | (rng() & ((Poly{1} << n) - 1));
      const Ring ring(m);
      for (int k = 0; k < 50; ++k) {
        const Poly a = rng() & ((Poly{1} << n) - 1), b = rng() & ((Poly{1} << n) - 1);
        ASSERT_EQ(ring.mul(a, b), reference_mulmod(a, b, m)) << "n=" << n << " m=" << to_hex(m);
      }
      // 128-bit reduce agrees with the ring product.
      const Poly a = rng() & ((Poly{1} << n) - 1), b = rng() & ((Poly{1} << n) - 1);
      ASSERT_EQ(reduce(clmul(a, b), m), ring.mul(a, b));
    }
  }
}

TEST(Gf2, PowersOfX) {
  const Ring ring(0x13);  // x^4 + x + 1, primitive: x^15 = 1
  EXPECT_EQ(ring.x_pow(0), 1u);
  EXPECT_EQ(ring.x_pow(4), 0x3u);  // x^4 = x + 1
  EXPECT_EQ(ring.x_pow(15), 1u);
  EXPECT_NE(ring.x_pow(5), 1u);
  EXPECT_EQ(ring.pow(ring.x_pow(7), 2), ring.x_pow(14));
}

TEST(Gf2, ParsesEveryNotation) {
  EXPECT_EQ(parse_poly("0x1053", "--poly"), 0x1053u);
  EXPECT_EQ(parse_poly("[12,6,4,1,0]", "--poly"), 0x1053u);
  EXPECT_EQ(parse_poly("12, 6, 4, 1, 0", "--poly"), 0x1053u);
  EXPECT_EQ(parse_poly("x^12+x^6+x^4+x+1", "--poly"), 0x1053u);
  for (const char* bad : {"", "0x", "0xzz", "12", "[4,1,0", "x^4+y+1", "4,1,99", "4,4,0", "0x11112222333344445"}) {
    try {
      parse_poly(bad, "--poly");
      ADD_FAILURE() << "accepted '" << bad << "'";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("--poly"), std::string::npos) << e.what();
      EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos);
    }
  }
}

}  // namespace
}  // namespace guidepath::gf2
