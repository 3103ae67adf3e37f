#include "common/window_index.h"

#include <bit>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

#include "common/error.h"
#include "common/factor.h"
#include "common/int128.h"

namespace guidepath {

std::string_view to_string(IndexMethod m) {
  switch (m) {
    case IndexMethod::table: return "table";
    case IndexMethod::milestone: return "milestone";
    case IndexMethod::serial: return "serial";
    case IndexMethod::dlog: return "dlog";
  }
  return "?";
}

IndexMethod parse_index_method(const std::string& text, const std::string& where) {
  if (text == "table") return IndexMethod::table;
  if (text == "milestone") return IndexMethod::milestone;
  if (text == "serial") return IndexMethod::serial;
  if (text == "dlog") return IndexMethod::dlog;
  throw_input_error(where, "unknown method '" + text + "'; use table, milestone, serial or dlog");
}

void IndexerOptions::check() const {
  if (milestone_period < 1)
    throw_input_error("milestone_period", "must be at least 1 (got " + std::to_string(milestone_period) + ")");
  if (max_table_order < 2 || max_table_order > 32)
    throw_input_error("max_table_order", "must be 2..32 (got " + std::to_string(max_table_order) + ")");
}

void WindowIndexer::check_window(Window w) const {
  if (w == 0)
    throw InputError("the all-zero window never occurs in an m-sequence; check the reading");
  if ((w & ~seq_.window_mask()) != 0)
    throw InputError("window " + gf2::to_hex(w) + " has bits above order " + std::to_string(seq_.order()));
}

namespace {

// Open addressing with linear probing; key 0 marks an empty slot (the
// all-zero window and the zero field element never need storing).
template <typename Key, typename Value>
class FlatMap {
 public:
  explicit FlatMap(std::uint64_t entries) {
    std::uint64_t cap = 16;
    while (cap < entries + entries / 2 + 1) cap <<= 1;  // load <= 2/3
    shift_ = 64 - std::countr_zero(cap);
    mask_ = cap - 1;
    keys_.assign(cap, 0);
    values_.assign(cap, 0);
  }
  void insert(Key key, Value value) {
    std::uint64_t slot = slot_of(key);
    while (keys_[slot] != 0 && keys_[slot] != key) slot = (slot + 1) & mask_;
    keys_[slot] = key;
    values_[slot] = value;
  }
  bool find(Key key, Value& value) const {
    std::uint64_t slot = slot_of(key);
    for (;;) {
      const Key k = keys_[slot];
      if (k == key) {
        value = values_[slot];
        return true;
      }
      if (k == 0) return false;
      slot = (slot + 1) & mask_;
    }
  }
  std::size_t memory_bytes() const { return keys_.size() * (sizeof(Key) + sizeof(Value)); }

 private:
  std::uint64_t slot_of(Key key) const {
    return (static_cast<std::uint64_t>(key) * 0x9E3779B97F4A7C15ULL) >> shift_;
  }
  int shift_;
  std::uint64_t mask_;
  std::vector<Key> keys_;
  std::vector<Value> values_;
};

// Parallel conversion: table[W] = i, filled by stepping through one period.
class TableIndexer final : public WindowIndexer {
 public:
  TableIndexer(const MSequence& seq, const IndexerOptions& options) : WindowIndexer(seq) {
    if (seq.order() > options.max_table_order)
      throw InputError("a full table for order " + std::to_string(seq.order()) + " would need " +
                       std::to_string((std::uint64_t{4} << seq.order()) >> 20) +
                       " MiB; use --method milestone or dlog (full tables go up to order " +
                       std::to_string(options.max_table_order) + ")");
    table_.assign(std::size_t{1} << seq.order(), 0);
    Window w = 1;
    for (std::uint64_t i = 0; i < seq.period(); ++i) {
      table_[w] = static_cast<std::uint32_t>(i);
      w = seq.forward(w);
    }
  }
  IndexMethod method() const override { return IndexMethod::table; }
  std::uint64_t index_of(Window w) const override {
    check_window(w);
    return table_[w];
  }
  std::size_t memory_bytes() const override { return table_.size() * sizeof(table_[0]); }

 private:
  std::vector<std::uint32_t> table_;
};

// Hybrid conversion, thesis Flowchart II.1: p = 0; while the window is not a
// milestone, apply the reverse feedback and p += 1; position = milestone + p.
// Most steps meet no milestone, so a bitmap answers "not a milestone" first:
// indexed by the window itself up to order 27 (exact), else by a hash (a few
// per cent false positives, settled by the hash table). Above order 27 the
// Above order 27 the hashed bitmap misses cache, so windows are produced in
// batches and their bitmap words prefetched before they are tested (batching
// the direct bitmap as well was measured slower at t = 16).
template <typename Key, typename Value>
class MilestoneIndexer final : public WindowIndexer {
 public:
  static constexpr int kDirectMaxOrder = 27;

  MilestoneIndexer(const MSequence& seq, std::uint64_t t)
      : WindowIndexer(seq), t_(t), map_((seq.period() + t - 1) / t) {
    const std::uint64_t count = (seq.period() + t - 1) / t;
    direct_ = seq.order() <= kDirectMaxOrder;
    int bits = seq.order();
    if (!direct_) {
      bits = 9;
      while ((std::uint64_t{1} << bits) < 32 * count) ++bits;
    }
    filter_bits_ = bits;
    filter_.assign(std::max<std::uint64_t>(1, (std::uint64_t{1} << bits) / 64), 0);
    batched_ = !direct_;  // hashed bitmaps are large and random: prefetch
    // Milestone k is W(k t); successive milestones by the t-step jump map
    // A^t (one byte-table pass per milestone instead of t single steps).
    std::vector<std::uint64_t> col(seq.order());
    for (int b = 0; b < seq.order(); ++b) {
      // A^t e_b: e_b = r(A) W(0) with r its coordinates, so A^t e_b has
      // coordinates x^t r mod p.
      const gf2::Poly r = seq.coordinates_of(Window{1} << b);
      col[b] = seq.window_of_coordinates(seq.ring().mul(r, seq.ring().x_pow(t)));
    }
    const ByteLinearMap jump(col);
    Window w = 1;
    for (std::uint64_t k = 0; k < count; ++k) {
      map_.insert(static_cast<Key>(w), static_cast<Value>(k));
      const std::uint64_t f = filter_slot(w);
      filter_[f >> 6] |= std::uint64_t{1} << (f & 63);
      w = jump.apply(w);
    }
  }
  IndexMethod method() const override { return IndexMethod::milestone; }
  std::uint64_t index_of(Window w) const override {
    check_window(w);
    Value k;
    if (!batched_) {
      for (std::uint64_t p = 0; p < t_; ++p) {
        if (((filter_[w >> 6] >> (w & 63)) & 1u) && map_.find(static_cast<Key>(w), k))
          return static_cast<std::uint64_t>(k) * t_ + p;
        w = seq_.backward(w);
      }
    } else {
      constexpr int kBatch = 16;
      Window batch[kBatch];
      std::uint64_t slot[kBatch];
      for (std::uint64_t p0 = 0; p0 < t_; p0 += kBatch) {
        for (int j = 0; j < kBatch; ++j) {
          batch[j] = w;
          slot[j] = filter_slot(w);
          __builtin_prefetch(&filter_[slot[j] >> 6]);
          w = seq_.backward(w);
        }
        for (int j = 0; j < kBatch && p0 + static_cast<std::uint64_t>(j) < t_; ++j) {
          if (((filter_[slot[j] >> 6] >> (slot[j] & 63)) & 1u) && map_.find(static_cast<Key>(batch[j]), k))
            return static_cast<std::uint64_t>(k) * t_ + p0 + static_cast<std::uint64_t>(j);
        }
      }
    }
    throw std::logic_error("milestone indexer: no milestone within t steps");
  }
  std::size_t memory_bytes() const override { return map_.memory_bytes() + filter_.size() * 8; }

 private:
  std::uint64_t filter_slot(Window w) const {
    return direct_ ? w : (w * 0xD6E8FEB86659FD93ULL) >> (64 - filter_bits_);
  }
  std::uint64_t t_;
  FlatMap<Key, Value> map_;
  bool direct_ = true;
  bool batched_ = false;
  int filter_bits_ = 0;
  std::vector<std::uint64_t> filter_;
};

// Serial conversion: reverse-shift to W(0) = 0...01, counting.
class SerialIndexer final : public WindowIndexer {
 public:
  explicit SerialIndexer(const MSequence& seq) : WindowIndexer(seq) {}
  IndexMethod method() const override { return IndexMethod::serial; }
  std::uint64_t index_of(Window w) const override {
    check_window(w);
    std::uint64_t p = 0;
    while (w != 1) {
      w = seq_.backward(w);
      ++p;
    }
    return p;
  }
  std::size_t memory_bytes() const override { return 0; }
};

// Discrete logarithm: W = sum_k r_k W(k) and W(i) has coordinates x^i mod p,
// so i = log_x r in GF(2^n)*. Pohlig-Hellman splits the group order
// 2^n - 1 = prod q^e; each digit is a baby-step giant-step log in the order-q
// subgroup generated by gamma = x^((2^n - 1)/q).
class DlogIndexer final : public WindowIndexer {
 public:
  static constexpr std::uint64_t kMaxBabySteps = std::uint64_t{1} << 22;

  explicit DlogIndexer(const MSequence& seq) : WindowIndexer(seq) {
    const gf2::Ring& ring = seq.ring();
    const std::uint64_t N = seq.period();
    for (const PrimePower& f : factor_mersenne(seq.order())) {
      Factor F;
      F.q = f.prime;
      F.e = f.exponent;
      F.qe = 1;
      for (int i = 0; i < F.e; ++i) F.qe *= F.q;
      F.cofactor = N / F.qe;
      F.g = ring.x_pow(F.cofactor);            // order q^e
      const gf2::Poly gamma = ring.x_pow(N / F.q);  // order q
      F.m = static_cast<std::uint64_t>(std::ceil(std::sqrt(static_cast<double>(F.q))));
      while (F.m * F.m < F.q) ++F.m;
      if (F.m > kMaxBabySteps)
        throw InputError("discrete log for order " + std::to_string(seq.order()) + " is not available: 2^" +
                         std::to_string(seq.order()) + " - 1 has the prime factor " + std::to_string(F.q) +
                         ", which would need " + std::to_string(F.m) +
                         " baby steps; tables are out of reach at this order too: use another order");
      F.baby = std::make_unique<FlatMap<std::uint64_t, std::uint32_t>>(F.m);
      gf2::Poly a = 1;
      for (std::uint64_t j = 0; j < F.m; ++j) {
        F.baby->insert(a, static_cast<std::uint32_t>(j));
        a = ring.mul(a, gamma);
      }
      F.giant = ring.pow(gamma, F.q - F.m % F.q);  // gamma^(-m)
      memory_ += F.baby->memory_bytes();
      factors_.push_back(std::move(F));
    }
  }
  IndexMethod method() const override { return IndexMethod::dlog; }

  std::uint64_t index_of(Window w) const override {
    check_window(w);
    const gf2::Ring& ring = seq_.ring();
    const gf2::Poly beta = seq_.coordinates_of(w);
    const std::uint64_t N = seq_.period();
    // Chinese remainder: accumulate x = x mod M, M = product so far.
    u128 x = 0, M = 1;
    for (const Factor& F : factors_) {
      const gf2::Poly b = ring.pow(beta, F.cofactor);  // in the subgroup of order q^e
      std::uint64_t xj = 0, qk = 1;
      for (int k = 0; k < F.e; ++k) {
        // h = (b * g^(-xj))^(q^(e-1-k)) has order dividing q.
        gf2::Poly h = ring.mul(b, ring.pow(F.g, (F.qe - xj) % F.qe));
        std::uint64_t expo = 1;
        for (int i = 0; i < F.e - 1 - k; ++i) expo *= F.q;
        h = ring.pow(h, expo);
        xj += bsgs(F, h) * qk;
        qk *= F.q;
      }
      // Combine x mod M with xj mod qe.
      const u128 qe = F.qe;
      u128 t = (static_cast<u128>(xj) + qe - x % qe) % qe;
      t = t * static_cast<u128>(inverse_mod(static_cast<std::uint64_t>(M % qe), F.qe)) % qe;
      x += M * t;
      M *= qe;
    }
    return static_cast<std::uint64_t>(x % N);
  }
  std::size_t memory_bytes() const override { return memory_; }

 private:
  struct Factor {
    std::uint64_t q = 0, qe = 0, cofactor = 0, m = 0;
    int e = 0;
    gf2::Poly g = 0, giant = 0;
    std::unique_ptr<FlatMap<std::uint64_t, std::uint32_t>> baby;
  };

  // log_gamma h for h in the order-q subgroup: h gamma^(-m i) = gamma^j.
  std::uint64_t bsgs(const Factor& F, gf2::Poly h) const {
    const gf2::Ring& ring = seq_.ring();
    std::uint32_t j;
    for (std::uint64_t i = 0; i <= F.m; ++i) {
      if (F.baby->find(h, j)) return (i * F.m + j) % F.q;
      h = ring.mul(h, F.giant);
    }
    throw std::logic_error("dlog: element not in the subgroup");
  }

  static std::uint64_t inverse_mod(std::uint64_t a, std::uint64_t m) {
    // Extended Euclid on signed 128-bit values.
    i128 t = 0, nt = 1, r = m, nr = a % m;
    while (nr != 0) {
      const i128 q = r / nr;
      i128 tmp = t - q * nt;
      t = nt;
      nt = tmp;
      tmp = r - q * nr;
      r = nr;
      nr = tmp;
    }
    if (t < 0) t += m;
    return static_cast<std::uint64_t>(t);
  }

  std::vector<Factor> factors_;
  std::size_t memory_ = 0;
};

}  // namespace

std::unique_ptr<WindowIndexer> make_indexer(const MSequence& seq, IndexMethod method, const IndexerOptions& options) {
  options.check();
  switch (method) {
    case IndexMethod::table: return std::make_unique<TableIndexer>(seq, options);
    case IndexMethod::milestone: {
      const std::uint64_t t = options.milestone_period;
      const std::uint64_t count = (seq.period() + t - 1) / t;
      if (count > (std::uint64_t{1} << 27))
        throw InputError("a milestone table for order " + std::to_string(seq.order()) + " every " +
                         std::to_string(t) + " would hold " + std::to_string(count) +
                         " entries; raise the milestone period or use --method dlog");
      if (seq.order() <= 32) return std::make_unique<MilestoneIndexer<std::uint32_t, std::uint32_t>>(seq, t);
      return std::make_unique<MilestoneIndexer<std::uint64_t, std::uint32_t>>(seq, t);
    }
    case IndexMethod::serial: return std::make_unique<SerialIndexer>(seq);
    case IndexMethod::dlog: return std::make_unique<DlogIndexer>(seq);
  }
  throw std::logic_error("make_indexer: unknown method");
}

}  // namespace guidepath
