#include "common/msequence.h"

#include <stdexcept>

#include "common/error.h"
#include "common/primitive.h"

namespace guidepath {

ByteLinearMap::ByteLinearMap(const std::vector<std::uint64_t>& column) {
  const std::size_t bytes = (column.size() + 7) / 8;
  tables_.resize(bytes);
  for (std::size_t k = 0; k < bytes; ++k) {
    for (unsigned v = 0; v < 256; ++v) {
      std::uint64_t r = 0;
      for (unsigned b = 0; b < 8; ++b) {
        const std::size_t bit = 8 * k + b;
        if (((v >> b) & 1u) && bit < column.size()) r ^= column[bit];
      }
      tables_[k][v] = r;
    }
  }
}

namespace {

// Inverse of the n x n GF(2) matrix with the given columns (Gauss-Jordan).
std::vector<std::uint64_t> invert_columns(const std::vector<std::uint64_t>& column) {
  const int n = static_cast<int>(column.size());
  // Rows of [M | I]: row r holds bit r of every column.
  std::vector<std::uint64_t> left(n, 0), right(n, 0);
  for (int c = 0; c < n; ++c)
    for (int r = 0; r < n; ++r)
      if ((column[c] >> r) & 1u) left[r] |= std::uint64_t{1} << c;
  for (int r = 0; r < n; ++r) right[r] = std::uint64_t{1} << r;
  for (int c = 0; c < n; ++c) {
    int pivot = -1;
    for (int r = c; r < n; ++r)
      if ((left[r] >> c) & 1u) {
        pivot = r;
        break;
      }
    if (pivot < 0) throw std::logic_error("MSequence: window basis is singular");
    std::swap(left[c], left[pivot]);
    std::swap(right[c], right[pivot]);
    for (int r = 0; r < n; ++r)
      if (r != c && ((left[r] >> c) & 1u)) {
        left[r] ^= left[c];
        right[r] ^= right[c];
      }
  }
  // Now row r of the inverse is right[r]; convert to columns.
  std::vector<std::uint64_t> inv(n, 0);
  for (int r = 0; r < n; ++r)
    for (int c = 0; c < n; ++c)
      if ((right[r] >> c) & 1u) inv[c] |= std::uint64_t{1} << r;
  return inv;
}

}  // namespace

MSequence::MSequence(gf2::Poly poly, const std::string& where)
    : poly_(poly), n_(gf2::degree(poly)), period_(0), mask_(0), forward_taps_(0), backward_taps_(0),
      ring_(n_ >= 1 ? poly : 3), block_(1) {
  if (n_ < kMinOrder || n_ > kMaxOrder)
    throw_input_error(where, "polynomial " + gf2::to_hex(poly) + " has degree " + std::to_string(n_) +
                                 "; orders " + std::to_string(kMinOrder) + " to " +
                                 std::to_string(kMaxOrder) + " are supported");
  const PrimitivityReport report = check_primitive(poly);
  if (!report.primitive)
    throw_input_error(where, "polynomial " + gf2::to_hex(poly) + " is not primitive: " + report.reason +
                                 "; `guidepath sequence --order " + std::to_string(n_) +
                                 " --list` prints primitive ones");
  period_ = (std::uint64_t{1} << n_) - 1;
  mask_ = period_;
  for (int k = 0; k < n_; ++k) {
    if (!((poly_ >> k) & 1u)) continue;
    forward_taps_ |= Window{1} << (n_ - 1 - k);       // c_k a(i+k)
    if (k >= 1) backward_taps_ |= Window{1} << (n_ - k);  // c_k a(i+k-1) in W(i)
  }
  backward_taps_ |= 1u;  // a(i+n-1)

  basis_.resize(n_);
  Window w = 1;  // W(0) = 0...01 (SPEC fill)
  for (int k = 0; k < n_; ++k) {
    basis_[k] = w;
    w = forward(w);
  }
  window_from_coords_ = ByteLinearMap(basis_);
  coords_from_window_ = ByteLinearMap(invert_columns(basis_));

  // Jump of `block_` steps: W(i + s) = A^s W(i); the s new bits are its low
  // s bits (s <= n). Columns: images of the unit windows.
  block_ = n_ < 32 ? n_ : 32;
  std::vector<std::uint64_t> col(n_);
  for (int b = 0; b < n_; ++b) {
    Window v = Window{1} << b;
    for (int s = 0; s < block_; ++s) v = forward(v);
    col[b] = v;
  }
  jump_block_ = ByteLinearMap(col);
}

Window MSequence::window_at(std::uint64_t index) const {
  return window_from_coords_.apply(ring_.x_pow(index % period_));
}

std::vector<std::uint64_t> MSequence::generate_packed(std::uint64_t start, std::uint64_t count) const {
  std::vector<std::uint64_t> out((count + 63) / 64, 0);
  if (count == 0) return out;
  Window w = window_at(start % period_);
  std::uint64_t pos = 0;  // bits written
  auto put = [&](std::uint64_t value, int nbits) {
    // Append the nbits low bits of value, most significant first.
    const std::uint64_t take = std::min<std::uint64_t>(static_cast<std::uint64_t>(nbits), count - pos);
    value >>= (static_cast<std::uint64_t>(nbits) - take);
    int left = static_cast<int>(take);
    while (left > 0) {
      const int room = 64 - static_cast<int>(pos % 64);
      const int now = left < room ? left : room;
      const std::uint64_t chunk = (value >> (left - now)) & (now == 64 ? ~0ULL : ((1ULL << now) - 1));
      out[pos / 64] |= chunk << (room - now);
      pos += static_cast<std::uint64_t>(now);
      left -= now;
    }
  };
  put(w, n_);  // a(start .. start+n-1)
  const std::uint64_t block_mask = block_ == 64 ? ~0ULL : ((1ULL << block_) - 1);
  while (pos < count) {
    w = jump_block_.apply(w);
    put(w & block_mask, block_);  // a(i+n .. i+n+s-1)
  }
  return out;
}

std::string MSequence::bits(std::uint64_t start, std::uint64_t count) const {
  const auto words = generate_packed(start, count);
  std::string s(count, '0');
  for (std::uint64_t j = 0; j < count; ++j)
    if (packed_bit(words, j)) s[j] = '1';
  return s;
}

std::string MSequence::window_string(Window w) const {
  std::string s(static_cast<std::size_t>(n_), '0');
  for (int k = 0; k < n_; ++k)
    if ((w >> (n_ - 1 - k)) & 1u) s[static_cast<std::size_t>(k)] = '1';
  return s;
}

}  // namespace guidepath
