#pragma once
// The window distance profile (DESIGN "Trust"): all length-k windows of an
// m-sequence form a linear code, so the least Hamming distance between two
// positions' k-glyph windows, d(k), is the least weight of any k consecutive
// bits of the sequence. It decides what a misread glyph can do.
#include <vector>

#include "common/gf2.h"
#include "common/msequence.h"

namespace guidepath {

inline constexpr int kMaxProfileOrder = 24;  // one scan of the period per k

// d(k) for k >= order; -1 above kMaxProfileOrder or below the order.
int window_distance(const MSequence& seq, int k);
std::vector<int> window_distances(const MSequence& seq, const std::vector<int>& ks);

// The primitive polynomial of degree n whose sequence has the best profile
// at k (largest d(k), then d(k + 2), d(k + 4), ...; then the smallest mask).
// n <= 16 (every primitive polynomial of the degree is scanned).
gf2::Poly best_profile_polynomial(int n, int k);

// The decoder's rule (c) (src/decode/window_match.cc): random glyphs, such as
// a tape that is not in the layout, must match one of `positions` placements
// with at most `errors` disagreeing with chance at most max_foreign_match:
//   positions * sum_{j <= errors} C(k, j) 2^-k <= max_foreign_match.
// foreign_max_errors: the most errors that k reads allow so (-1: not even
// none). foreign_min_reads: the fewest reads that allow `errors`; `plan`
// reports it so that a mounting is planned for what the decoder accepts.
inline constexpr double kDefaultMaxForeignMatch = 1e-4;  // DecodeOptions::max_foreign_match, decode and plan --foreign-limit
int foreign_max_errors(double positions, int k, double max_foreign_match);
int foreign_min_reads(double positions, double max_foreign_match, int errors = 0);

// The decoder's rule (b) with no error allowed, for k glyphs read in a row,
// each misread with probability eps (DecodeOptions::assumed_sure_glyph_error
// for sure reads): its exact bound over the period (WindowMatcher::
// weight_histogram, orders <= 22) is sum_i eps^w_k(i), w_k(i) the weight of
// the k-window at i, since the XOR of two positions' windows is a third's.
// The fewest k from the order up to max_k whose bound is at most
// max_wrong_fix; -1 above order 22 or where none up to max_k passes.
inline constexpr int kMaxExactBoundOrder = 22;
int wrong_fix_min_reads(const MSequence& seq, double eps, double max_wrong_fix, int max_k = 200);

}  // namespace guidepath
