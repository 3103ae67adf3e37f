// Uses the installed library: default polynomial, jump-ahead, discrete log.
#include <common/msequence.h>
#include <common/primitive.h>
#include <common/window_index.h>

#include <cstdio>

int main() {
  const guidepath::MSequence seq(guidepath::default_polynomial(12));
  const auto dlog = guidepath::make_indexer(seq, guidepath::IndexMethod::dlog);
  const std::uint64_t i = dlog->index_of(seq.window_at(1234));
  std::printf("%llu\n", static_cast<unsigned long long>(i));
  return i == 1234 ? 0 : 1;
}
