#include "common/window_index.h"

#include <gtest/gtest.h>

#include <random>

#include "common/error.h"
#include "common/primitive.h"

namespace guidepath {
namespace {

std::vector<std::uint64_t> random_indices(std::uint64_t period, std::size_t count, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::vector<std::uint64_t> v(count);
  for (auto& i : v) i = rng() % period;
  v.front() = 0;
  v.back() = period - 1;
  return v;
}

// All methods agree with jump-ahead on random indices. The serial method costs
// O(N) per lookup, so it runs on every index for n = 8 and 16 and on a few
// for n = 24 and 32.
void check_all_methods(int n, std::size_t count, std::size_t serial_count, std::uint64_t milestone_t) {
  const MSequence seq(default_polynomial(n));
  IndexerOptions options;
  options.milestone_period = milestone_t;
  std::vector<std::unique_ptr<WindowIndexer>> methods;
  if (n <= options.max_table_order) methods.push_back(make_indexer(seq, IndexMethod::table, options));
  methods.push_back(make_indexer(seq, IndexMethod::milestone, options));
  methods.push_back(make_indexer(seq, IndexMethod::dlog, options));
  const auto serial = make_indexer(seq, IndexMethod::serial, options);
  const auto indices = random_indices(seq.period(), count, static_cast<unsigned>(n));
  for (std::size_t k = 0; k < indices.size(); ++k) {
    const std::uint64_t i = indices[k];
    const Window w = seq.window_at(i);
    for (const auto& m : methods) {
      ASSERT_EQ(m->index_of(w), i) << "n=" << n << " method " << to_string(m->method());
    }
    if (k < serial_count) {
      ASSERT_EQ(serial->index_of(w), i) << "n=" << n << " serial";
    }
  }
}

TEST(WindowIndex, AllMethodsAgreeOrder8) { check_all_methods(8, 100000, 100000, 16); }
TEST(WindowIndex, AllMethodsAgreeOrder16) { check_all_methods(16, 100000, 100000, 64); }
TEST(WindowIndex, AllMethodsAgreeOrder24) { check_all_methods(24, 100000, 100, 64); }
TEST(WindowIndex, AllMethodsAgreeOrder32) { check_all_methods(32, 100000, 2, 256); }

TEST(WindowIndex, DiscreteLogAgreesWithJumpAheadAtLargeOrders) {
  for (int n : {40, 48, 63}) {
    const MSequence seq(default_polynomial(n));
    const auto dlog = make_indexer(seq, IndexMethod::dlog);
    for (std::uint64_t i : random_indices(seq.period(), 100000, static_cast<unsigned>(n)))
      ASSERT_EQ(dlog->index_of(seq.window_at(i)), i) << "n=" << n;
  }
}

TEST(WindowIndex, DiscreteLogEveryWindowSmallOrders) {
  for (int n = 2; n <= 12; ++n) {
    const MSequence seq(default_polynomial(n));
    const auto dlog = make_indexer(seq, IndexMethod::dlog);
    Window w = 1;
    for (std::uint64_t i = 0; i < seq.period(); ++i, w = seq.forward(w)) ASSERT_EQ(dlog->index_of(w), i);
  }
}

TEST(WindowIndex, MilestonePeriodsThatDoNotDivideThePeriod) {
  const MSequence seq(default_polynomial(10));  // N = 1023
  for (std::uint64_t t : {1u, 2u, 7u, 100u, 1023u, 5000u}) {
    IndexerOptions o;
    o.milestone_period = t;
    const auto m = make_indexer(seq, IndexMethod::milestone, o);
    Window w = 1;
    for (std::uint64_t i = 0; i < seq.period(); ++i, w = seq.forward(w)) ASSERT_EQ(m->index_of(w), i) << "t=" << t;
  }
}

TEST(WindowIndex, ImpossibleRequestsAreErrors) {
  const MSequence seq(default_polynomial(8));
  for (IndexMethod method : {IndexMethod::table, IndexMethod::milestone, IndexMethod::serial, IndexMethod::dlog}) {
    const auto m = make_indexer(seq, method);
    EXPECT_THROW(m->index_of(0), InputError) << to_string(method);
    EXPECT_THROW(m->index_of(0x100), InputError) << to_string(method);
    EXPECT_GT(m->memory_bytes() + (method == IndexMethod::serial ? 1 : 0), 0u);
  }
  const MSequence big(default_polynomial(30));
  EXPECT_THROW(make_indexer(big, IndexMethod::table), InputError);
  IndexerOptions o;
  o.milestone_period = 0;
  EXPECT_THROW(make_indexer(seq, IndexMethod::milestone, o), InputError);
  const MSequence s61(default_polynomial(61));
  EXPECT_THROW(make_indexer(s61, IndexMethod::dlog), InputError);
  EXPECT_EQ(parse_index_method("dlog", "--method"), IndexMethod::dlog);
  EXPECT_THROW(parse_index_method("fast", "--method"), InputError);
}

}  // namespace
}  // namespace guidepath
