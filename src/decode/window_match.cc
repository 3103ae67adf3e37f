// Stage 3: the window decoder. The chain's k read glyphs (erasures where a
// glyph was missed or doubtful) are matched against the sequence:
//
// Candidates: every n consecutive cells holding at most max_window_erasures
// erasures give a window for each filling of them, and so a position (table
// or discrete log). Each candidate i is scored over all k
// glyphs: e(i) = glyphs that disagree with a(i + offset) (a glyph read where
// the layout left one out counts as a disagreement); candidates must lie in
// one route's index range.
//
// Acceptance rule: accept the best candidate i* iff e(i*) <= E and no other
// candidate has e <= E, where E is the largest e with
//   (a) e < R, R = the number of disjoint n-windows with at most
//       max_window_erasures erasures the chain holds (then every position
//       with e <= E has one free of errors, and one of its fillings is the
//       true window, so it is among the candidates: the search is
//       complete), and
//   (b) B(d, e) = N * C(d, d - e) * eps^(d - e) <= max_wrong_fix, and
//   (c) G * sum_{j <= e} C(k, j) 2^-k <= max_foreign_match, G the layout's
//       glyph count (random glyphs,
//       such as a tape of another layout, rarely pass),
// with N the period, eps the probability that a confident glyph is misread,
// and d a lower bound on the Hamming distance between the read pattern at
// two different positions (DESIGN "Trust": d(L) - erasures for a span of L,
// or d of the longest erasure-free run). A wrong position is accepted only if
// at least d - e of the glyphs where it differs from the truth were all
// misread: B bounds that probability (union over positions). Where the
// period is small enough (orders <= 22) the bound is computed exactly over
// the read pattern's weight distribution instead (WindowMatcher::weight_histogram, bound_over),
// which counts the few shifts at distance d rather than assuming all N are,
// and there glyphs read with confidence >= sure_confidence count with their
// own, smaller eps (both measured by bench/decode_suite: docs/DECISIONS.md).
#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdio>
#include <map>
#include <utility>

#include "common/window_profile.h"
#include "decode/stages.h"

namespace guidepath::decode {

WindowMatcher::WindowMatcher(const gen::Layout& layout, const DecodeOptions& o)
    : layout_(layout), o_(o), seq_(layout.sequence()) {
  IndexerOptions io;
  io.max_table_order = 22;
  indexer_ = make_indexer(seq_, layout.order <= 22 ? IndexMethod::table : IndexMethod::dlog, io);
  // Prefix sums of one period (for weight_histogram) and the distance profile
  // d(k), k = n .. kmax (for the looser bound), orders up to 22.
  for (const auto& r : layout.routes) glyphs_ += static_cast<double>(r.count);
  const int n = layout.order;
  const int kmax = 160;
  d_.assign(kmax + 1, 0);
  if (layout.order <= 22) {
    const std::uint64_t N = seq_.period();
    const auto words = seq_.generate_packed(0, N + kmax);
    prefix_.assign(N + kmax + 1, 0);
    for (std::uint64_t j = 0; j < N + kmax; ++j) prefix_[j + 1] = prefix_[j] + MSequence::packed_bit(words, j);
    std::vector<int> ks;
    for (int k = n; k <= kmax; ++k) ks.push_back(k);
    const std::vector<int> d = window_distances(seq_, ks);
    for (std::size_t i = 0; i < ks.size(); ++i) d_[static_cast<std::size_t>(ks[i])] = d[i];
  } else {
    for (int k = n; k <= kmax; ++k) d_[static_cast<std::size_t>(k)] = 1;  // not computed: assume the least
  }
}

int WindowMatcher::distance(int span, int erasures, int longest_run) const {
  auto d = [&](int k) { return k < layout_.order ? 0 : d_[std::min<std::size_t>(static_cast<std::size_t>(k), d_.size() - 1)]; };
  return std::max(d(span) - erasures, d(longest_run));
}

double WindowMatcher::bound(int d, int e) const {
  if (d - e <= 0) return 1;
  double c = 1;  // C(d, d - e) = C(d, e)
  for (int k = 1; k <= e; ++k) c = c * (d - e + k) / k;
  return std::min(1.0, static_cast<double>(seq_.period()) * c * std::pow(o_.assumed_glyph_error, d - e));
}

double WindowMatcher::class_error(int cls) const {
  return cls == kSure ? o_.assumed_sure_glyph_error
         : cls == kWeak ? o_.assumed_weak_glyph_error
         : cls == kMasked ? o_.assumed_masked_glyph_error
                          : o_.assumed_glyph_error;
}

void WindowMatcher::symmetric_sums(const std::array<int, kClasses>& w, std::vector<double>& out) const {
  // sum_{a_0 + ... + a_3 = m} prod_c C(w_c, a_c) eps_c^a_c: the polynomial
  // prod_c (1 + eps_c x)^w_c, one class's factor at a time.
  out.assign(1, 1.0);
  thread_local std::vector<double> next;
  for (int c = 0; c < kClasses; ++c) {
    const int wc = w[static_cast<std::size_t>(c)];
    if (wc <= 0) continue;
    const double eps = class_error(c);
    next.assign(out.size() + static_cast<std::size_t>(wc), 0.0);
    double t = 1;  // C(wc, a) eps^a
    for (int a = 0; a <= wc; ++a) {
      if (a > 0) t = t * (wc - a + 1) / a * eps;
      for (std::size_t i = 0; i < out.size(); ++i) next[i + static_cast<std::size_t>(a)] += out[i] * t;
    }
    out.swap(next);
  }
}

double WindowMatcher::misread_bound(const std::array<int, kClasses>& w, int E) const {
  // P(at least m = sum(w) - E of the differing glyphs misread) <= the
  // elementary symmetric sum of degree m over their error probabilities:
  //   sum_{a_0 + ... + a_3 = m} prod_c C(w_c, a_c) eps_c^a_c.
  const int m = weight(w) - E;
  if (m <= 0) return 1;
  thread_local std::vector<double> sums;
  symmetric_sums(w, sums);
  return static_cast<std::size_t>(m) < sums.size() ? sums[static_cast<std::size_t>(m)] : 0.0;
}

std::vector<std::pair<std::array<int, WindowMatcher::kClasses>, std::uint64_t>> WindowMatcher::weight_histogram(const std::vector<int>& sym,
                                                                                                              const std::vector<int>& cls) const {
  std::vector<std::pair<std::array<int, kClasses>, std::uint64_t>> out;
  if (!scans_period(sym.size())) return out;
  // Runs of read glyphs of one class, erasures excluded.
  std::vector<std::pair<int, int>> runs[kClasses];
  std::array<int, kClasses> k{};
  for (int p = 0, n = static_cast<int>(sym.size()); p < n;) {
    if (sym[static_cast<std::size_t>(p)] < 0) {
      ++p;
      continue;
    }
    const int c = cls[static_cast<std::size_t>(p)];
    int q = p;
    while (q < n && sym[static_cast<std::size_t>(q)] >= 0 && cls[static_cast<std::size_t>(q)] == c) ++q;
    runs[c].emplace_back(p, q);
    k[static_cast<std::size_t>(c)] += q - p;
    p = q;
  }
  // Shifts by how many glyphs of each class their pattern differs in.
  const std::size_t d1 = static_cast<std::size_t>(k[1]) + 1, d2 = static_cast<std::size_t>(k[2]) + 1, d3 = static_cast<std::size_t>(k[3]) + 1;
  std::vector<std::uint64_t> A((static_cast<std::size_t>(k[0]) + 1) * d1 * d2 * d3, 0);
  const std::size_t N = static_cast<std::size_t>(seq_.period());
  // Each shift's histogram slot, ((w0 d1 + w1) d2 + w2) d3 + w3 for its
  // weights w_c per class, as the mixed-radix sum of w_c times the class's
  // stride (w_c < d_c): run by run, each run adding its stride times one
  // difference of prefix sums over all shifts (contiguous: the compiler
  // vectorises it; shift by shift with the runs inside took 5 % of a head
  // frame, perf BM_DecodeHead). A class read nowhere adds nothing (a clean
  // frame's glyphs are all of one class: one pass, not four).
  const std::uint32_t stride[kClasses] = {static_cast<std::uint32_t>(d1 * d2 * d3), static_cast<std::uint32_t>(d2 * d3), static_cast<std::uint32_t>(d3), 1};
  thread_local std::vector<std::uint32_t> slot;
  slot.assign(N, 0);
  std::uint32_t* __restrict acc = slot.data();
  for (int c = 0; c < kClasses; ++c) {
    const std::uint32_t m = stride[c];
    for (const auto& [a, b] : runs[c]) {
      const int* __restrict hi = prefix_.data() + b;
      const int* __restrict lo = prefix_.data() + a;
      for (std::size_t i = 0; i < N; ++i) acc[i] += m * static_cast<std::uint32_t>(hi[i] - lo[i]);
    }
  }
  // Counted into four interleaved histograms where they are small (a run of
  // shifts in one slot would otherwise wait on its own store each time).
  if (A.size() <= 4096) {
    thread_local std::vector<std::uint32_t> part;
    part.assign(4 * A.size(), 0);
    std::uint32_t* p0 = part.data();
    std::uint32_t* p1 = p0 + A.size();
    std::uint32_t* p2 = p1 + A.size();
    std::uint32_t* p3 = p2 + A.size();
    std::size_t i = 0;
    for (; i + 4 <= N; i += 4) {
      ++p0[acc[i]];
      ++p1[acc[i + 1]];
      ++p2[acc[i + 2]];
      ++p3[acc[i + 3]];
    }
    for (; i < N; ++i) ++p0[acc[i]];
    for (std::size_t j = 0; j < A.size(); ++j) A[j] = std::uint64_t{p0[j]} + p1[j] + p2[j] + p3[j];
  } else {
    for (std::size_t i = 0; i < N; ++i) ++A[acc[i]];
  }
  for (std::size_t idx = 0; idx < A.size(); ++idx)
    if (A[idx] && idx)
      out.push_back({{static_cast<int>(idx / (d1 * d2 * d3)), static_cast<int>(idx / (d2 * d3) % d1), static_cast<int>(idx / d3 % d2), static_cast<int>(idx % d3)}, A[idx]});
  return out;
}

std::vector<double> WindowMatcher::bounds_over(const std::vector<std::pair<std::array<int, kClasses>, std::uint64_t>>& hist, int max_e) const {
  std::vector<double> B(static_cast<std::size_t>(std::max(0, max_e + 1)), 0.0);
  thread_local std::vector<double> sums;
  for (const auto& [w, n] : hist) {
    const int W = weight(w);
    symmetric_sums(w, sums);
    for (int e = 0; e <= max_e; ++e) B[static_cast<std::size_t>(e)] += W <= e ? 1e300 : static_cast<double>(n) * sums[static_cast<std::size_t>(W - e)];
  }
  for (double& b : B) b = std::min(1.0, b);
  return B;
}

double WindowMatcher::bound_over(const std::vector<std::pair<std::array<int, kClasses>, std::uint64_t>>& hist, int E) const {
  double B = 0;
  for (const auto& [w, n] : hist) {
    if (weight(w) <= E) return 1;
    B += static_cast<double>(n) * misread_bound(w, E);
  }
  return std::min(1.0, B);
}

WindowMatcher::LowWeight WindowMatcher::low_weight_histogram(const std::vector<int>& sym, const std::vector<int>& cls, int target_e, double max_wrong_fix,
                                                             double max_patterns) const {
  LowWeight lw;
  const int n = layout_.order;
  const gf2::Poly poly = seq_.polynomial();
  // Each chain position's bit as a mask over the state (bit t: a(j + t)):
  // a(j + p) = XOR over the polynomial's c_k = 1, k < n, of a(j + p - n + k).
  const int span = static_cast<int>(sym.size());
  std::vector<std::uint64_t> c(static_cast<std::size_t>(span));
  for (int p = 0; p < span; ++p) {
    if (p < n) {
      c[static_cast<std::size_t>(p)] = std::uint64_t{1} << p;
      continue;
    }
    std::uint64_t m = 0;
    for (int k = 0; k < n; ++k)
      if ((poly >> k) & 1) m ^= c[static_cast<std::size_t>(p - n + k)];
    c[static_cast<std::size_t>(p)] = m;
  }
  std::vector<int> reads;  // chain positions read
  std::array<int, kClasses> k_of{};
  for (int p = 0; p < span; ++p)
    if (sym[static_cast<std::size_t>(p)] >= 0) {
      reads.push_back(p);
      ++k_of[static_cast<std::size_t>(cls[static_cast<std::size_t>(p)])];
    }
  // An information set: n read positions with independent masks (Gaussian
  // elimination, keeping each row's combination of the chosen positions).
  std::vector<std::uint64_t> basis, combo;  // reduced masks; which chosen positions (bits) make each
  std::vector<int> info;                    // the chosen positions
  for (const int p : reads) {
    if (static_cast<int>(info.size()) == n) break;
    std::uint64_t v = c[static_cast<std::size_t>(p)], w = std::uint64_t{1} << info.size();
    for (std::size_t b = 0; b < basis.size(); ++b)
      if ((v >> std::countr_zero(basis[b])) & 1) {
        v ^= basis[b];
        w ^= combo[b];
      }
    if (v == 0) continue;
    // Keep the basis reduced at its pivots.
    for (std::size_t b = 0; b < basis.size(); ++b)
      if ((basis[b] >> std::countr_zero(v)) & 1) {
        basis[b] ^= v;
        combo[b] ^= w;
      }
    basis.push_back(v);
    combo.push_back(w);
    info.push_back(p);
  }
  if (static_cast<int>(info.size()) < n) return lw;  // W = -1
  // After full reduction each basis row is a single state bit: row b has
  // pivot t_b and is the XOR of the chosen positions in combo[b], so state
  // bit t_b = XOR of the bits read at them. The state that reads 1 at
  // chosen position i alone: bit t_b set where combo[b] holds i.
  std::vector<std::uint64_t> unit(static_cast<std::size_t>(n), 0);
  for (std::size_t b = 0; b < basis.size(); ++b)
    for (int i = 0; i < n; ++i)
      if ((combo[b] >> i) & 1) unit[static_cast<std::size_t>(i)] |= std::uint64_t{1} << std::countr_zero(basis[b]);
  // The worst W + 1 reads, and W.
  std::array<int, kClasses> order_by_error{kOrdinary, kSure, kWeak, kMasked};
  std::sort(order_by_error.begin(), order_by_error.end(), [&](int a, int b) { return class_error(a) > class_error(b); });
  auto worst_of = [&](int count) {
    std::array<int, kClasses> w{};
    for (const int cl : order_by_error) {
      const int take = std::min(count, k_of[static_cast<std::size_t>(cl)]);
      w[static_cast<std::size_t>(cl)] = take;
      count -= take;
    }
    return w;
  };
  // The shifts beyond W: one per other position of the sequence, but only
  // positions on a route can be accepted (tried_positions, one direction;
  // the other is opposite_direction_bound's), so at most the layout's
  // glyphs of them matter whatever the true position is.
  const double N = static_cast<double>(seq_.period()), counted = std::min(N, glyphs_);
  const int k_read = static_cast<int>(reads.size());
  // W grows while the tail is too large and the patterns of 1..W+1 ones,
  // sum over i of C(n, i), stay within max_patterns.
  double patterns = 0, choose = 1;  // the sum up to C(n, W - 1), and C(n, W)
  int W = 0;
  for (; W < k_read; ++W) {
    const std::array<int, kClasses> worst = worst_of(W + 1);
    if (weight(worst) > target_e && counted * misread_bound(worst, target_e) <= 0.01 * max_wrong_fix) break;
    const double more = choose * (n - W) / (W + 1);  // C(n, W + 1)
    if (patterns + choose + more > max_patterns) break;
    patterns += choose;
    choose = more;
  }
  lw.W = W;
  lw.worst = worst_of(W + 1);
  // Every pattern of 1..W ones on the information set: its state, and that
  // state's weight over all the reads, by class.
  std::map<std::array<int, kClasses>, std::uint64_t> found;
  std::uint64_t count = 0;
  auto weigh = [&](std::uint64_t state) {
    std::array<int, kClasses> w{};
    int total = 0;
    for (const int p : reads) {
      if (std::popcount(c[static_cast<std::size_t>(p)] & state) & 1) {
        ++w[static_cast<std::size_t>(cls[static_cast<std::size_t>(p)])];
        if (++total > W) return;
      }
    }
    ++found[w];
    ++count;
  };
  // Depth-first over increasing chosen-position indices.
  auto visit = [&](auto&& self, int from, int depth, std::uint64_t state) -> void {
    for (int i = from; i < n; ++i) {
      const std::uint64_t s2 = state ^ unit[static_cast<std::size_t>(i)];
      weigh(s2);
      if (depth + 1 < W) self(self, i + 1, depth + 1, s2);
    }
  };
  if (W > 0) visit(visit, 0, 0, 0);
  for (const auto& [w, m] : found) lw.hist.push_back({w, m});
  lw.rest = std::min(N - static_cast<double>(count), counted);
  return lw;
}

double WindowMatcher::low_weight_bound(const LowWeight& lw, int E) const {
  if (lw.W < 0) return 1;
  if (weight(lw.worst) <= E) return 1;
  return std::min(1.0, bound_over(lw.hist, E) + lw.rest * misread_bound(lw.worst, E));
}

bool WindowMatcher::scans_period(std::size_t span) const { return !prefix_.empty() && span + 1 <= prefix_.size() - seq_.period(); }

void WindowMatcher::read_pattern(const std::vector<GlyphRead>& glyphs, const Chain& chain, std::vector<int>& sym, std::vector<int>& cls) const {
  const std::size_t span = static_cast<std::size_t>(chain.offset.back() + 1);
  sym.assign(span, -1);  // -1: erasure
  cls.assign(span, kOrdinary);
  for (std::size_t k = 0; k < chain.glyph.size(); ++k) {
    const GlyphRead& g = glyphs[static_cast<std::size_t>(chain.glyph[k])];
    const auto at = static_cast<std::size_t>(chain.offset[k]);
    if (g.confidence >= o_.min_confidence) sym[at] = g.bit;
    cls[at] = glyph_class(g);
  }
}

int WindowMatcher::disjoint_windows(const std::vector<int>& sym) const {
  // Greedy from the left: for windows of one length, the most there are.
  const int n = layout_.order, span = static_cast<int>(sym.size());
  int count = 0;
  for (int p = 0; p + n <= span;) {
    int m = 0;
    for (int j = 0; j < n; ++j) m += sym[static_cast<std::size_t>(p + j)] < 0;
    if (m <= o_.max_window_erasures) {
      ++count;
      p += n;
    } else {
      ++p;
    }
  }
  return count;
}

bool WindowMatcher::can_accept(const std::vector<GlyphRead>& glyphs, const Chain& chain) const {
  if (chain.glyph.empty()) return false;
  std::vector<int> sym, cls;
  read_pattern(glyphs, chain, sym, cls);
  const auto k_read = std::count_if(sym.begin(), sym.end(), [](int b) { return b >= 0; });
  return disjoint_windows(sym) >= 1 && guidepath::foreign_max_errors(tried_positions(chain), static_cast<int>(k_read), o_.max_foreign_match) >= 0;
}

WindowMatch WindowMatcher::match(const std::vector<GlyphRead>& glyphs, const Chain& chain, double share) const {
  WindowMatch best;
  const double max_wrong_fix = share * o_.max_wrong_fix, max_foreign_match = share * o_.max_foreign_match;
  const int n = layout_.order;
  const int span = chain.offset.back() + 1;
  std::vector<int> sym, cls;
  read_pattern(glyphs, chain, sym, cls);
  int k_read = 0, longest = 0, run = 0;
  for (int p = 0; p <= span; ++p) {
    if (p < span && sym[static_cast<std::size_t>(p)] >= 0) {
      ++k_read;
      ++run;
    } else {
      longest = std::max(longest, run);
      run = 0;
    }
  }
  best.symbols = k_read;
  const int runs_n = disjoint_windows(sym);
  if (runs_n == 0) {
    best.reason = "no " + std::to_string(n) + " consecutive glyphs read (longest run " + std::to_string(longest) + "; none with at most " +
                  std::to_string(o_.max_window_erasures) + " erasures)";
    return best;
  }
  // The bound over the actual read pattern: where the period allows, by its
  // scan; above order 22 (no scan, no distance profile) by the low-weight
  // shifts found from an information set; else (a chain longer than the
  // scan's 160 cells) the distance-profile bound (looser).
  const bool exact = scans_period(sym.size());
  const bool low = !exact && prefix_.empty();
  const auto hist = exact ? weight_histogram(sym, cls) : decltype(weight_histogram(sym, cls)){};
  const std::vector<double> Bs = exact ? bounds_over(hist, std::max(0, runs_n - 1)) : std::vector<double>{};
  const LowWeight lw = low ? low_weight_histogram(sym, cls, std::min(1, runs_n - 1), max_wrong_fix) : LowWeight{};
  // The distance to the nearest other shift: from the profile, or above
  // order 22 the least weight found (none found: more than W).
  int d = low ? (lw.W < 0 ? 0 : lw.W + 1) : distance(span, span - k_read, longest);
  if (low)
    for (const auto& [w, m] : lw.hist) d = std::min(d, weight(w));
  auto B = [&](int e) {
    if (exact) return e < static_cast<int>(Bs.size()) ? Bs[static_cast<std::size_t>(e)] : bound_over(hist, e);
    return low ? low_weight_bound(lw, e) : bound(d, e);
  };
  int E = -1;
  double bE = 1;
  for (int e = 0; e < runs_n; ++e) {
    const double b = B(e);
    if (b > max_wrong_fix) break;
    E = e;
    bE = b;
  }
  // A foreign tape or a row of clutter reads as random bits: they agree with
  // some position within e glyphs with probability N sum_{j<=e} C(k, j) 2^-k.
  // Cap E so that this stays below max_foreign_match too.
  if (E >= 0) {
    // Only positions on a route can be accepted (tried_positions).
    const double N = tried_positions(chain);
    E = std::min(E, guidepath::foreign_max_errors(N, k_read, max_foreign_match));
    if (E < 0) {
      best.bound = B(0);
      // How many this layout, at this match's share of the limit, needs with
      // none disagreeing (what `plan` counts for a share of 1).
      best.reason = "too few glyphs to tell this tape from a foreign one: " + std::to_string(k_read) + " read, " +
                    std::to_string(guidepath::foreign_min_reads(N, max_foreign_match)) + " needed on this layout";
      return best;
    }
    bE = B(E);
  }
  best.max_errors = E;
  if (E < 0) {
    best.bound = B(0);
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.2g", best.bound);
    best.reason = "too few glyphs for a trustworthy fix: " + std::to_string(k_read) + " read (distance " + std::to_string(d) +
                  "), wrong-fix bound " + buf + " > " + [&] { char m[32]; std::snprintf(m, sizeof m, "%.0e", max_wrong_fix); return std::string(m); }();
    return best;
  }
  // Candidates from every erasure-free n-run, in both directions when the
  // chain's direction is unknown.
  struct Cand {
    int route;
    std::uint64_t first;
    bool reversed;
    int errors;
  };
  std::map<std::pair<std::uint64_t, bool>, Cand> cands;
  bool any_window = false;
  for (int dir = 0; dir < (chain.oriented ? 1 : 2); ++dir) {
    const bool rev = dir == 1;
    auto at = [&](int p) { return sym[static_cast<std::size_t>(rev ? span - 1 - p : p)]; };
    for (int p = 0; p + n <= span; ++p) {
      // The window's read bits, and its erasures (each filled both ways).
      Window w0 = 0;
      std::array<int, 8> erased{};
      int m = 0;
      for (int j = 0; j < n && m <= o_.max_window_erasures; ++j) {
        const int b = at(p + j);
        if (b < 0) erased[static_cast<std::size_t>(m++)] = n - 1 - j;
        w0 = (w0 << 1) | static_cast<Window>(b < 0 ? 0 : b);
      }
      if (m > o_.max_window_erasures) continue;
      for (int fill = 0; fill < (1 << m); ++fill) {
        Window w = w0;
        for (int e = 0; e < m; ++e)
          if (fill >> e & 1) w |= Window{1} << erased[static_cast<std::size_t>(e)];
        if (w == 0) continue;
        any_window = true;
        const std::uint64_t idx = indexer_->index_of(w);
        if (idx < static_cast<std::uint64_t>(p)) continue;
        const std::uint64_t first = idx - static_cast<std::uint64_t>(p);
        if (cands.count({first, rev})) continue;
        // The whole span must lie on one route.
        int route = -1;
        for (std::size_t r = 0; r < layout_.routes.size(); ++r)
          if (layout_.routes[r].holds(first) && layout_.routes[r].holds(first + static_cast<std::uint64_t>(span) - 1)) route = static_cast<int>(r);
        if (route < 0) {
          cands[{first, rev}] = {-1, first, rev, 1 << 20};
          continue;
        }
        const auto bits = seq_.generate_packed(first, static_cast<std::uint64_t>(span));
        const auto& rl = layout_.routes[static_cast<std::size_t>(route)];
        int errors = 0;
        for (int q = 0; q < span; ++q) {
          const int b = at(q);
          if (b < 0) continue;
          if (rl.is_omitted(first + static_cast<std::uint64_t>(q)) || b != MSequence::packed_bit(bits, static_cast<std::uint64_t>(q))) ++errors;
        }
        cands[{first, rev}] = {route, first, rev, errors};
      }
    }
  }
  const Cand* c1 = nullptr;
  int within = 0;
  for (const auto& [key, c] : cands) {
    if (c.route < 0) continue;
    if (c.errors <= E) ++within;
    if (!c1 || c.errors < c1->errors) c1 = &c;
  }
  if (!c1) {
    best.reason = any_window ? "the window exists nowhere in the layout (a tape of another layout or sequence?)" : "no complete window read";
    return best;
  }
  best.errors = c1->errors;
  best.bound = bE;
  if (c1->errors > E) {
    best.reason = "best position disagrees with " + std::to_string(c1->errors) + " of " + std::to_string(k_read) + " glyphs (at most " +
                  std::to_string(E) + " allowed)";
    return best;
  }
  if (within > 1) {
    best.reason = "ambiguous: " + std::to_string(within) + " positions agree within " + std::to_string(E) + " glyphs";
    return best;
  }
  if (!chain.oriented) {
    // Direction unknown: positions read the other way are candidates too,
    // and the bound above (shifts in one direction) does not count them.
    // The reversed sequence has another recurrence, so no shift-and-add
    // closed form: the distance from the best to every position on a route
    // read the other way, summed into B like the others.
    const double b_other = opposite_direction_bound(sym, cls, c1->first, c1->reversed, E);
    best.bound = std::min(1.0, bE + b_other);
    if (bE + b_other > max_wrong_fix) {
      char buf[64];
      std::snprintf(buf, sizeof buf, "%.2g", bE + b_other);
      best.reason = "direction unknown and positions read the other way too close: wrong-fix bound " + std::string(buf);
      return best;
    }
  }
  best.accepted = true;
  best.route = c1->route;
  best.first_index = c1->first;
  best.reversed = c1->reversed;
  return best;
}

double WindowMatcher::opposite_direction_bound(const std::vector<int>& sym, const std::vector<int>& cls, std::uint64_t first, bool reversed, int E) const {
  const int span = static_cast<int>(sym.size());
  // The best's expected bits in chain order.
  const auto best_bits = seq_.generate_packed(first, static_cast<std::uint64_t>(span));
  std::vector<int> expect(static_cast<std::size_t>(span));
  for (int q = 0; q < span; ++q) expect[static_cast<std::size_t>(q)] = MSequence::packed_bit(best_bits, static_cast<std::uint64_t>(reversed ? span - 1 - q : q));
  double B = 0;
  for (const auto& rl : layout_.routes) {
    if (rl.count < static_cast<std::uint64_t>(span)) continue;
    const auto bits = seq_.generate_packed(rl.first_index, rl.count);
    for (std::uint64_t f = 0; f + static_cast<std::uint64_t>(span) <= rl.count; ++f) {
      std::array<int, kClasses> d{};
      for (int q = 0; q < span; ++q) {
        if (sym[static_cast<std::size_t>(q)] < 0) continue;
        // Read the other way: chain position q at route cell f + (span - 1 - q) when the best runs forwards.
        const std::uint64_t at = f + static_cast<std::uint64_t>(reversed ? q : span - 1 - q);
        const int e = rl.is_omitted(rl.first_index + at) ? 2 : MSequence::packed_bit(bits, at);
        if (e != expect[static_cast<std::size_t>(q)]) ++d[static_cast<std::size_t>(cls[static_cast<std::size_t>(q)])];
      }
      if (weight(d) <= E) return 1;
      B += misread_bound(d, E);
    }
  }
  return B;
}

namespace {
// A chain's printed symbols at a placement, in chain order (2: none printed
// there), appended to out.
void expected_symbols(const MSequence& seq, const gen::RouteLayout& rl, std::uint64_t first, bool reversed, int span, std::vector<int>& out) {
  const auto bits = seq.generate_packed(first, static_cast<std::uint64_t>(span));
  for (int q = 0; q < span; ++q) {
    const auto p = static_cast<std::uint64_t>(reversed ? span - 1 - q : q);
    out.push_back(rl.is_omitted(first + p) ? 2 : MSequence::packed_bit(bits, p));
  }
}
}  // namespace

WindowMatch WindowMatcher::match_near(const std::vector<GlyphRead>& glyphs, const Chain& chain, int route, std::uint64_t lo, std::uint64_t hi) const {
  WindowMatch best;
  const int span = chain.offset.back() + 1;
  std::vector<int> sym, cls;
  read_pattern(glyphs, chain, sym, cls);
  const int k_read = static_cast<int>(std::count_if(sym.begin(), sym.end(), [](int b) { return b >= 0; }));
  best.symbols = k_read;
  const auto& rl = layout_.routes[static_cast<std::size_t>(route)];
  if (k_read < 4) {
    best.reason = "too few glyphs read near the expected position (" + std::to_string(k_read) + ")";
    return best;
  }
  lo = std::max(lo, rl.first_index);
  const std::uint64_t last_first = rl.first_index + rl.count - static_cast<std::uint64_t>(std::min<std::uint64_t>(rl.count, static_cast<std::uint64_t>(span)));
  hi = std::min(hi, last_first);
  if (lo > hi) {
    best.reason = "the expected position leaves no room for the chain on route " + rl.id;
    return best;
  }
  // Expected symbol per candidate (2: no glyph printed there), per
  // direction, in chain order.
  std::vector<std::pair<std::uint64_t, bool>> cands;  // first, reversed
  std::vector<std::vector<int>> expect;
  for (std::uint64_t first = lo; first <= hi; ++first) {
    cands.emplace_back(first, false);
    expect.emplace_back();
    expected_symbols(seq_, rl, first, false, span, expect.back());
    if (chain.oriented) continue;
    cands.emplace_back(first, true);  // read the other way: the same cells in reverse
    std::vector<int> turned(expect.back().rbegin(), expect.back().rend());
    expect.push_back(std::move(turned));
  }
  const AmongResult r = accept_among(sym, cls, expect, o_.max_wrong_fix, o_.max_foreign_match);
  const std::size_t b = static_cast<std::size_t>(r.best);
  const int E = r.E;
  best.errors = r.errors;
  best.bound = r.bound;
  if (E < 0) {
    best.reason = "too few glyphs for a trustworthy fix near the expected position: " + std::to_string(k_read) + " read";
    return best;
  }
  if (r.errors > E) {
    best.reason = "best position near the expected one disagrees with " + std::to_string(r.errors) + " of " + std::to_string(k_read) +
                  " glyphs (at most " + std::to_string(E) + " allowed)";
    return best;
  }
  if (r.within > 1) {
    best.reason = "ambiguous near the expected position: " + std::to_string(r.within) + " positions agree within " + std::to_string(E) + " glyphs";
    return best;
  }
  best.accepted = true;
  best.route = route;
  best.first_index = cands[b].first;
  best.reversed = cands[b].second;
  return best;
}

WindowMatcher::AmongResult WindowMatcher::accept_among(const std::vector<int>& sym, const std::vector<int>& cls, const std::vector<std::vector<int>>& expect,
                                                       double max_wrong_fix, double max_foreign_match) const {
  AmongResult r;
  if (expect.empty()) return r;
  const std::size_t span = sym.size();
  const int k_read = static_cast<int>(std::count_if(sym.begin(), sym.end(), [](int b) { return b >= 0; }));
  std::vector<int> errors(expect.size(), 0);
  for (std::size_t i = 0; i < expect.size(); ++i)
    for (std::size_t q = 0; q < span; ++q)
      if (sym[q] >= 0 && sym[q] != expect[i][q]) ++errors[i];
  std::size_t b = 0;
  for (std::size_t i = 1; i < expect.size(); ++i)
    if (errors[i] < errors[b]) b = i;
  // Distances from the best to every other candidate over the read glyphs,
  // by class.
  std::vector<std::array<int, kClasses>> w;
  w.reserve(expect.size());
  for (std::size_t i = 0; i < expect.size(); ++i) {
    if (i == b) continue;
    std::array<int, kClasses> d{};
    for (std::size_t q = 0; q < span; ++q)
      if (sym[q] >= 0 && expect[i][q] != expect[b][q]) ++d[static_cast<std::size_t>(cls[q])];
    w.push_back(d);
  }
  auto bound_at = [&](int E) {
    double B = 0;
    for (const auto& d : w) {
      if (weight(d) <= E) return 1.0;
      B += misread_bound(d, E);
    }
    return std::min(1.0, B);
  };
  const int foreign_most = guidepath::foreign_max_errors(static_cast<double>(expect.size()), k_read, max_foreign_match);
  for (int e = 0; e <= foreign_most; ++e) {
    if (bound_at(e) > max_wrong_fix) break;
    r.E = e;
  }
  r.best = static_cast<int>(b);
  r.errors = errors[b];
  r.bound = bound_at(std::max(r.E, 0));
  for (const int e : errors) r.within += e <= r.E;
  return r;
}

bool WindowMatcher::can_accept_context(const std::vector<GlyphRead>& glyphs, const Chain& a, const Chain& b, const TapeContext& context) const {
  if (context.placements.empty() || a.glyph.empty() || b.glyph.empty()) return false;
  std::vector<int> sa, ca, sb, cb;
  read_pattern(glyphs, a, sa, ca);
  read_pattern(glyphs, b, sb, cb);
  const auto k = std::count_if(sa.begin(), sa.end(), [](int s) { return s >= 0; }) + std::count_if(sb.begin(), sb.end(), [](int s) { return s >= 0; });
  return guidepath::foreign_max_errors(static_cast<double>(context.placements.size()), static_cast<int>(k), o_.max_foreign_match) >= 0;
}

WindowMatch WindowMatcher::match_context(const std::vector<GlyphRead>& glyphs, const Chain& a, const Chain& b, const TapeContext& context, double share) const {
  WindowMatch best;
  std::vector<int> sym, cls, sb, cb;
  read_pattern(glyphs, a, sym, cls);
  read_pattern(glyphs, b, sb, cb);
  const int span_a = static_cast<int>(sym.size()), span_b = static_cast<int>(sb.size());
  sym.insert(sym.end(), sb.begin(), sb.end());
  cls.insert(cls.end(), cb.begin(), cb.end());
  const int k_read = static_cast<int>(std::count_if(sym.begin(), sym.end(), [](int s) { return s >= 0; }));
  best.symbols = k_read;
  std::vector<std::vector<int>> expect(context.placements.size());
  for (std::size_t i = 0; i < context.placements.size(); ++i) {
    const ContextPlacement& p = context.placements[i];
    expect[i].reserve(sym.size());
    expected_symbols(seq_, layout_.routes[static_cast<std::size_t>(p.route)], p.first, p.reversed, span_a, expect[i]);
    expected_symbols(seq_, layout_.routes[static_cast<std::size_t>(p.route_b)], p.first_b, p.reversed_b, span_b, expect[i]);
  }
  const AmongResult r = accept_among(sym, cls, expect, share * o_.max_wrong_fix, share * o_.max_foreign_match);
  best.errors = r.errors;
  best.bound = r.bound;
  best.max_errors = r.E;
  const std::string where = " beside another tape (" + std::to_string(context.placements.size()) + " placements)";
  if (r.E < 0) {
    best.reason = "too few glyphs for a trustworthy fix" + where + ": " + std::to_string(k_read) + " read";
    return best;
  }
  if (r.errors > r.E) {
    best.reason = "best placement" + where + " disagrees with " + std::to_string(r.errors) + " of " + std::to_string(k_read) + " glyphs (at most " +
                  std::to_string(r.E) + " allowed)";
    return best;
  }
  if (r.within > 1) {
    best.reason = "ambiguous" + where + ": " + std::to_string(r.within) + " placements agree within " + std::to_string(r.E) + " glyphs";
    return best;
  }
  const ContextPlacement& p = context.placements[static_cast<std::size_t>(r.best)];
  best.accepted = true;
  best.route = p.route;
  best.first_index = p.first;
  best.reversed = p.reversed;
  best.beside_chain = context.b;
  best.beside_route = p.route_b;
  best.beside_first = p.first_b;
  best.beside_reversed = p.reversed_b;
  return best;
}

int WindowMatcher::clustered_errors(const std::vector<GlyphRead>& glyphs, const Chain& chain, int route, std::uint64_t first, bool reversed, int run) const {
  std::vector<int> sym, cls, expect;
  read_pattern(glyphs, chain, sym, cls);
  expected_symbols(seq_, layout_.routes[static_cast<std::size_t>(route)], first, reversed, static_cast<int>(sym.size()), expect);
  std::vector<int> wrong;  // per read, in order along the chain
  for (std::size_t q = 0; q < sym.size(); ++q)
    if (sym[q] >= 0) wrong.push_back(sym[q] != expect[q]);
  int most = 0, in_run = 0;
  for (std::size_t i = 0; i < wrong.size(); ++i) {
    in_run += wrong[i];
    if (i >= static_cast<std::size_t>(run)) in_run -= wrong[i - static_cast<std::size_t>(run)];
    most = std::max(most, in_run);
  }
  return most;
}

WindowMatch WindowMatcher::locate_window(const std::vector<GlyphRead>& glyphs, const Chain& chain, bool reversed) const {
  WindowMatch m;
  const int n = layout_.order;
  const int span = static_cast<int>(chain.glyph.size());
  m.symbols = span;
  if (span != n) {
    m.reason = "the window holds " + std::to_string(span) + " glyphs, not " + std::to_string(n);
    return m;
  }
  Window w = 0;
  for (int p = 0; p < n; ++p) {
    const int q = reversed ? n - 1 - p : p;
    w = (w << 1) | static_cast<Window>(glyphs[static_cast<std::size_t>(chain.glyph[static_cast<std::size_t>(q)])].bit & 1);
  }
  if (w == 0) {
    m.reason = "the window reads all H: no position has it";
    return m;
  }
  const std::uint64_t first = indexer_->index_of(w);
  for (std::size_t r = 0; r < layout_.routes.size(); ++r) {
    const auto& rl = layout_.routes[r];
    if (!rl.holds(first) || !rl.holds(first + static_cast<std::uint64_t>(n) - 1)) continue;
    bool omitted = false;
    for (int p = 0; p < n; ++p) omitted |= rl.is_omitted(first + static_cast<std::uint64_t>(p));
    if (omitted) continue;
    m.accepted = true;
    m.route = static_cast<int>(r);
    m.first_index = first;
    m.reversed = reversed;
    m.bound = 1 - std::pow(1 - o_.assumed_glyph_error, n);
    return m;
  }
  m.reason = "the window exists nowhere in the layout (a tape of another layout or sequence?)";
  return m;
}

}  // namespace guidepath::decode
