#pragma once
// The m-sequence of SPEC §1 and its windows.
//
// Convention (SPEC §1): a(i+n) = c(n-1) a(i+n-1) + ... + c1 a(i+1) + a(i),
// fill a(0..n-2) = 0, a(n-1) = 1, period N = 2^n - 1.
// A window W(i) = (a(i), ..., a(i+n-1)) is held as an n-bit integer read in
// increasing index order, most significant bit first: a(i) is bit n-1 and
// a(i+n-1) is bit 0, so W(0) = 0...01 = 1 and the hex form of a window is its
// bit string read as a binary number (milestones.csv `window_hex`).
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "common/gf2.h"

namespace guidepath {

using Window = std::uint64_t;

// A linear map on n-bit vectors, applied by one table lookup per input byte.
class ByteLinearMap {
 public:
  ByteLinearMap() = default;
  // column[b] is the image of the unit vector with bit b set.
  explicit ByteLinearMap(const std::vector<std::uint64_t>& column);
  std::uint64_t apply(std::uint64_t v) const {
    std::uint64_t r = 0;
    for (std::size_t k = 0; k < tables_.size(); ++k) r ^= tables_[k][(v >> (8 * k)) & 0xffu];
    return r;
  }
  std::size_t memory_bytes() const { return tables_.size() * sizeof(tables_[0]); }

 private:
  std::vector<std::array<std::uint64_t, 256>> tables_;
};

class MSequence {
 public:
  // Throws InputError unless poly is primitive of degree 2..63.
  explicit MSequence(gf2::Poly poly, const std::string& where = "--poly");

  int order() const { return n_; }
  gf2::Poly polynomial() const { return poly_; }
  std::uint64_t period() const { return period_; }
  Window window_mask() const { return mask_; }

  // One step of the forward feedback: W(i) -> W(i+1).
  Window forward(Window w) const {
    const Window bit = static_cast<Window>(__builtin_parityll(w & forward_taps_));
    return ((w << 1) | bit) & mask_;
  }
  // One step of the reverse feedback (thesis Table 1, right column):
  // a(i-1) = a(i+n-1) + sum_{k=1}^{n-1} c_k a(i+k-1), so W(i) -> W(i-1).
  Window backward(Window w) const {
    const Window bit = static_cast<Window>(__builtin_parityll(w & backward_taps_));
    return (w >> 1) | (bit << (n_ - 1));
  }
  // Window masks the feedback XORs (bit positions as in Window).
  Window forward_taps() const { return forward_taps_; }
  Window backward_taps() const { return backward_taps_; }

  // W(i) without generating the sequence: r(x) = x^i mod p(x), then
  // W(i) = sum_k r_k W(k), because the step map A satisfies p(A) = 0.
  Window window_at(std::uint64_t index) const;
  // The coordinates r (a polynomial of degree < n) with W = sum_k r_k W(k);
  // then W = W(i) exactly when x^i = r mod p.
  gf2::Poly coordinates_of(Window w) const { return coords_from_window_.apply(w); }
  // The window whose coordinates are r.
  Window window_of_coordinates(gf2::Poly r) const { return window_from_coords_.apply(r); }
  const gf2::Ring& ring() const { return ring_; }

  // a(index) by jump-ahead.
  int bit_at(std::uint64_t index) const { return static_cast<int>((window_at(index) >> (n_ - 1)) & 1u); }

  // a(start), ..., a(start + count - 1), bit-packed most significant bit
  // first: a(start + j) is bit 63 - j % 64 of word j / 64. Indices wrap
  // modulo the period. Generates min(n, 32) bits per step with byte tables.
  std::vector<std::uint64_t> generate_packed(std::uint64_t start, std::uint64_t count) const;
  static int packed_bit(const std::vector<std::uint64_t>& words, std::uint64_t j) {
    return static_cast<int>((words[j / 64] >> (63 - j % 64)) & 1u);
  }
  // "0110..." for the same range (for --bits and tests).
  std::string bits(std::uint64_t start, std::uint64_t count) const;

  // Window as an n-character string "0110...", a(i) first.
  std::string window_string(Window w) const;

 private:
  gf2::Poly poly_;
  int n_;
  std::uint64_t period_;
  Window mask_;
  Window forward_taps_;
  Window backward_taps_;
  gf2::Ring ring_;
  std::vector<Window> basis_;        // W(0), ..., W(n-1)
  ByteLinearMap window_from_coords_; // r -> W
  ByteLinearMap coords_from_window_; // W -> r
  int block_;                        // bits per generation step
  ByteLinearMap jump_block_;         // W(i) -> W(i + block_)
};

}  // namespace guidepath
