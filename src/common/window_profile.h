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

}  // namespace guidepath
