// Sequence engine benchmarks (issue 2): generation throughput, window->index
// lookup per method and order, table memory. Run by hand:
//   cmake -S . -B build -DGUIDEPATH_BUILD_BENCH=ON && cmake --build build
//   ./build/bench/bench_sequence --benchmark_counters_tabular=true
// Each lookup benchmark cycles through 4096 random windows, so the timing
// includes the cache misses a real stream of readings would see.
#include <benchmark/benchmark.h>

#include <map>
#include <memory>
#include <random>
#include <vector>

#include "common/error.h"
#include "common/msequence.h"
#include "common/primitive.h"
#include "common/window_index.h"

namespace {

using namespace guidepath;

const MSequence& sequence_of(int n) {
  static std::map<int, std::unique_ptr<MSequence>> cache;
  auto& s = cache[n];
  if (!s) s = std::make_unique<MSequence>(default_polynomial(n));
  return *s;
}

std::vector<Window> random_windows(const MSequence& seq, std::size_t count) {
  std::mt19937_64 rng(42);
  std::vector<Window> w(count);
  for (auto& x : w) x = seq.window_at(rng() % seq.period());
  return w;
}

void BM_GenerateFullPeriod(benchmark::State& state) {
  const MSequence& seq = sequence_of(static_cast<int>(state.range(0)));
  for (auto _ : state) {
    auto words = seq.generate_packed(0, seq.period());
    benchmark::DoNotOptimize(words.data());
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) * static_cast<std::int64_t>(seq.period()));
  state.counters["bits"] = static_cast<double>(seq.period());
}
BENCHMARK(BM_GenerateFullPeriod)->Arg(16)->Arg(20)->Arg(24)->Arg(28)->Unit(benchmark::kMillisecond);

void BM_StepForward(benchmark::State& state) {
  const MSequence& seq = sequence_of(static_cast<int>(state.range(0)));
  Window w = 1;
  for (auto _ : state) {
    w = seq.forward(w);
    benchmark::DoNotOptimize(w);
  }
}
BENCHMARK(BM_StepForward)->Arg(24)->Arg(63);

void BM_JumpAhead(benchmark::State& state) {
  const MSequence& seq = sequence_of(static_cast<int>(state.range(0)));
  std::mt19937_64 rng(1);
  std::vector<std::uint64_t> idx(4096);
  for (auto& i : idx) i = rng() % seq.period();
  std::size_t k = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(seq.window_at(idx[k++ & 4095]));
  }
}
BENCHMARK(BM_JumpAhead)->Arg(8)->Arg(16)->Arg(24)->Arg(32)->Arg(48)->Arg(63);

void run_lookup(benchmark::State& state, IndexMethod method, std::uint64_t t) {
  const MSequence& seq = sequence_of(static_cast<int>(state.range(0)));
  IndexerOptions options;
  options.milestone_period = t;
  std::unique_ptr<WindowIndexer> indexer;
  try {
    indexer = make_indexer(seq, method, options);
  } catch (const InputError& e) {
    state.SkipWithError(e.what());
    return;
  }
  const auto windows = random_windows(seq, 4096);
  std::size_t k = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(indexer->index_of(windows[k++ & 4095]));
  }
  state.counters["memory_MiB"] = static_cast<double>(indexer->memory_bytes()) / (1024.0 * 1024.0);
}

void BM_LookupTable(benchmark::State& s) { run_lookup(s, IndexMethod::table, 1); }
BENCHMARK(BM_LookupTable)->Arg(8)->Arg(16)->Arg(24)->Unit(benchmark::kNanosecond);

void BM_LookupMilestone(benchmark::State& s) { run_lookup(s, IndexMethod::milestone, static_cast<std::uint64_t>(s.range(1))); }
BENCHMARK(BM_LookupMilestone)
    ->ArgsProduct({{8, 16, 24, 32}, {16, 64, 256}})
    ->Args({48, 16})  // refused: 2^48/16 milestones
    ->Unit(benchmark::kNanosecond);

void BM_LookupSerial(benchmark::State& s) { run_lookup(s, IndexMethod::serial, 1); }
BENCHMARK(BM_LookupSerial)->Arg(8)->Arg(16)->Arg(24)->Unit(benchmark::kMicrosecond);

void BM_LookupDlog(benchmark::State& s) { run_lookup(s, IndexMethod::dlog, 1); }
BENCHMARK(BM_LookupDlog)->Arg(8)->Arg(16)->Arg(24)->Arg(32)->Arg(40)->Arg(48)->Arg(63)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
