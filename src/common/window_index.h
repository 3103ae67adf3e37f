#pragma once
// Window -> index, every way the thesis describes (section II.4) and one more,
// behind one interface (DESIGN "Sequence"):
//   table      parallel conversion: one entry per window, O(1), O(N) memory (n <= 26)
//   milestone  hybrid (thesis Flowchart II.1): milestones every t positions,
//              reverse-shift until one is met, <= t - 1 steps, N / t memory
//   serial     reverse-shift to the index-0 window, counting, O(N) time
//   dlog       discrete logarithm of the window's coordinates in GF(2^n)
//              (Pohlig-Hellman + baby-step giant-step), no table
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>

#include "common/msequence.h"

namespace guidepath {

enum class IndexMethod { table, milestone, serial, dlog };

std::string_view to_string(IndexMethod m);
// "table", "milestone", "serial", "dlog"; throws InputError naming `where`.
IndexMethod parse_index_method(const std::string& text, const std::string& where);

struct IndexerOptions {
  std::uint64_t milestone_period = 64;  // t: every t-th window is a milestone
  int max_table_order = 26;             // refuse a full table above this order
  void check() const;                   // throws InputError
};

class WindowIndexer {
 public:
  virtual ~WindowIndexer() = default;
  virtual IndexMethod method() const = 0;
  // The index i in [0, N) with W(i) = w. Throws InputError for the all-zero
  // window and for bits above the order.
  virtual std::uint64_t index_of(Window w) const = 0;
  // Bytes held by the method's tables.
  virtual std::size_t memory_bytes() const = 0;
  const MSequence& sequence() const { return seq_; }

 protected:
  explicit WindowIndexer(const MSequence& seq) : seq_(seq) {}
  void check_window(Window w) const;
  const MSequence& seq_;
};

// The indexer keeps a reference to seq: seq must outlive it. Throws
// InputError when the method cannot serve this order (a table above
// max_table_order, discrete log where 2^n - 1 has a prime factor too large
// for baby-step giant-step, i.e. n = 61).
std::unique_ptr<WindowIndexer> make_indexer(const MSequence& seq, IndexMethod method,
                                            const IndexerOptions& options = {});

}  // namespace guidepath
