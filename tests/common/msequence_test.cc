#include "common/msequence.h"

#include <gtest/gtest.h>

#include <array>
#include <random>
#include <vector>

#include "common/error.h"
#include "common/primitive.h"

namespace guidepath {
namespace {

// a(0..count-1) straight from the SPEC §1 recurrence and fill.
std::vector<int> reference_bits(gf2::Poly p, std::size_t count) {
  const int n = gf2::degree(p);
  std::vector<int> a(std::max<std::size_t>(count, static_cast<std::size_t>(n)), 0);
  a[static_cast<std::size_t>(n - 1)] = 1;
  for (std::size_t i = 0; i + static_cast<std::size_t>(n) < a.size(); ++i) {
    int v = 0;
    for (int k = 0; k < n; ++k)
      if ((p >> k) & 1u) v ^= a[i + static_cast<std::size_t>(k)];
    a[i + static_cast<std::size_t>(n)] = v;
  }
  a.resize(count);
  return a;
}

TEST(MSequence, SpecExampleOrder4) {
  const MSequence seq(0x13);
  EXPECT_EQ(seq.period(), 15u);
  EXPECT_EQ(seq.bits(0, 15), "000100110101111");
  EXPECT_EQ(seq.bits(0, 19), "0001001101011110001");  // wraps after one period
  EXPECT_EQ(seq.window_at(0), 1u);
  EXPECT_EQ(seq.window_string(seq.window_at(0)), "0001");
  EXPECT_EQ(seq.window_string(seq.window_at(3)), "1001");
}

TEST(MSequence, PackedGenerationMatchesRecurrence) {
  std::mt19937_64 rng(3);
  for (int n : {2, 3, 4, 7, 8, 12, 16, 20, 31, 32, 33, 40, 63}) {
    const gf2::Poly p = default_polynomial(n);
    const MSequence seq(p);
    const std::size_t len = 5000;
    const auto ref = reference_bits(p, len + 700);
    for (int t = 0; t < 10; ++t) {
      const std::uint64_t start = rng() % 600;
      const std::uint64_t count = 1 + rng() % (len - 1);
      const auto words = seq.generate_packed(start, count);
      ASSERT_EQ(words.size(), (count + 63) / 64);
      for (std::uint64_t j = 0; j < count; ++j) {
        const std::uint64_t idx = (start + j) % seq.period();
        if (idx >= ref.size()) continue;
        ASSERT_EQ(MSequence::packed_bit(words, j), ref[idx]) << "n=" << n << " start=" << start << " j=" << j;
      }
    }
  }
}

TEST(MSequence, JumpAheadMatchesStepping) {
  for (int n : {5, 12, 24, 32, 48, 63}) {
    const MSequence seq(default_polynomial(n));
    Window w = 1;
    for (std::uint64_t i = 0; i < 3000; ++i) {
      ASSERT_EQ(seq.window_at(i), w) << "n=" << n << " i=" << i;
      w = seq.forward(w);
    }
    // Far jumps compose: W(i + j) = forward^j(W(i)).
    std::mt19937_64 rng(static_cast<unsigned>(n));
    for (int t = 0; t < 50; ++t) {
      const std::uint64_t i = rng() % seq.period();
      Window v = seq.window_at(i);
      for (int j = 0; j < 100; ++j) v = seq.forward(v);
      ASSERT_EQ(v, seq.window_at((i + 100) % seq.period()));
      ASSERT_EQ(seq.coordinates_of(seq.window_of_coordinates(i & seq.window_mask())), i & seq.window_mask());
    }
  }
}

// Thesis Table 1: the reverse feedback runs the sequence backwards.
TEST(MSequence, ThesisTable1ReverseFeedbackRunsBackwards) {
  const std::array<gf2::Poly, 7> table1 = {0x13, 0x25, 0x43, 0x89, 0x11d, 0x211, 0x409};
  for (gf2::Poly p : table1) {
    const MSequence seq(p);
    const auto a = reference_bits(p, static_cast<std::size_t>(seq.period()) + 64);
    // Backwards from W(0) visits W(N-1), W(N-2), ... and a(i-1) = first bit.
    Window w = 1;
    for (std::uint64_t k = 1; k <= seq.period(); ++k) {
      w = seq.backward(w);
      const std::uint64_t i = seq.period() - k;
      ASSERT_EQ(w, seq.window_at(i)) << gf2::to_hex(p) << " i=" << i;
      ASSERT_EQ(static_cast<int>(w >> (seq.order() - 1)), a[i]);
    }
    EXPECT_EQ(w, 1u);
    // And it is the inverse of the forward feedback on every window.
    for (Window v = 1; v <= seq.window_mask(); ++v) ASSERT_EQ(seq.backward(seq.forward(v)), v);
  }
  // n = 4: forward a(i+4) = a(i+1) + a(i); reverse a(i) = a(i+4) + a(i+1).
  const MSequence s4(0x13);
  EXPECT_EQ(s4.forward_taps(), 0b1100u);  // a(i), a(i+1) at bits 3, 2
  EXPECT_EQ(s4.backward_taps(), 0b1001u); // a(i+3), a(i) of W(i) give a(i-1)
}

// Every default polynomial n <= 24 has the window property over its period.
TEST(MSequence, WindowPropertyForDefaultsUpTo24) {
  for (int n = 2; n <= 24; ++n) {
    const MSequence seq(default_polynomial(n));
    std::vector<bool> seen(std::size_t{1} << n, false);
    Window w = 1;
    std::uint64_t ones = 0;
    for (std::uint64_t i = 0; i < seq.period(); ++i) {
      ASSERT_NE(w, 0u);
      ASSERT_FALSE(seen[w]) << "n=" << n << " window repeats at " << i;
      seen[w] = true;
      ones += w >> (n - 1);
      w = seq.forward(w);
    }
    EXPECT_EQ(w, 1u) << "n=" << n << ": not back at W(0) after one period";
    EXPECT_FALSE(seen[0]);
    EXPECT_EQ(ones, std::uint64_t{1} << (n - 1)) << "balance";
  }
}

TEST(MSequence, RefusesNonPrimitive) {
  EXPECT_THROW(MSequence(0x12), InputError);
  EXPECT_THROW(MSequence(0x1f), InputError);
  EXPECT_THROW(MSequence(0x3), InputError);  // degree 1
  try {
    MSequence bad(0x15, "layout.json: sequence.polynomial");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("layout.json: sequence.polynomial:", 0), 0u) << e.what();
  }
}

}  // namespace
}  // namespace guidepath
