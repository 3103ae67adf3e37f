#include "common/primitive.h"

#include <algorithm>
#include <array>
#include <bit>
#include <stdexcept>
#include <vector>

#include "common/error.h"
#include "common/factor.h"

namespace guidepath {

using gf2::Poly;

namespace {

// x^(2^n) mod p by n squarings, starting from x.
Poly x_pow_two_pow(const gf2::Ring& ring, int n) {
  Poly a = gf2::mod(2, ring.modulus());
  for (int i = 0; i < n; ++i) a = ring.sqr(a);
  return a;
}

bool primitive_given_degree(Poly p, int n) {
  if ((p & 1u) == 0) return false;               // divisible by x
  if ((std::popcount(p) & 1) == 0) return false; // p(1) = 0: divisible by x + 1 (n >= 2)
  const gf2::Ring ring(p);
  const Poly x = gf2::mod(2, p);
  if (x_pow_two_pow(ring, n) != x) return false;
  const std::uint64_t order = (std::uint64_t{1} << n) - 1;
  for (const PrimePower& f : factor_mersenne(n)) {
    if (ring.x_pow(order / f.prime) == 1) return false;
  }
  return true;
}

// A non-trivial factor of a reducible p (p(0) = 1, degree >= 2), or 0 if p is
// irreducible: square-free part test, then distinct-degree factorisation,
// gcd(x^(2^d) - x, p) for d = 1 .. n/2.
Poly find_factor(Poly p) {
  const int n = gf2::degree(p);
  const Poly dp = gf2::derivative(p);
  if (dp == 0) {
    // p = q(x)^2 with q = sum of x^(k/2): take the square root.
    Poly q = 0;
    for (int k = 0; k <= n; k += 2)
      if ((p >> k) & 1u) q |= Poly{1} << (k / 2);
    return q;
  }
  const Poly g = gf2::gcd(p, dp);
  if (g != 1) return g;
  const gf2::Ring ring(p);
  Poly a = gf2::mod(2, p);
  for (int d = 1; d <= n / 2; ++d) {
    a = ring.sqr(a);
    const Poly h = gf2::gcd(p, a ^ gf2::mod(2, p));
    if (h != 1 && h != p) return h;
  }
  return 0;
}

}  // namespace

void check_order(int n, const std::string& where) {
  if (n < kMinOrder || n > kMaxOrder)
    throw_input_error(where, "order " + std::to_string(n) + " is out of range; use " +
                                 std::to_string(kMinOrder) + " to " + std::to_string(kMaxOrder) +
                                 " (tapes: 3 to 32)");
}

bool is_primitive(Poly p) {
  const int n = gf2::degree(p);
  if (n < kMinOrder || n > kMaxOrder) return false;
  return primitive_given_degree(p, n);
}

PrimitivityReport check_primitive(Poly p) {
  PrimitivityReport r;
  r.poly = p;
  r.degree = gf2::degree(p);
  const std::string name = gf2::to_algebraic(p);
  if (r.degree < kMinOrder || r.degree > kMaxOrder) {
    r.reason = name + " has degree " + std::to_string(r.degree) + "; degrees " +
               std::to_string(kMinOrder) + " to " + std::to_string(kMaxOrder) + " are supported";
    return r;
  }
  const int n = r.degree;
  r.group_order = (std::uint64_t{1} << n) - 1;
  if ((p & 1u) == 0) {
    r.factor = 2;
    r.reason = name + " is reducible: it has no constant term, so x divides it";
    return r;
  }
  r.factor = find_factor(p);
  r.irreducible = r.factor == 0;
  if (!r.irreducible) {
    gf2::Poly q, rem;
    gf2::divmod(p, r.factor, q, rem);
    r.reason = name + " is reducible: " + name + " = (" + gf2::to_algebraic(r.factor) + ")(" +
               gf2::to_algebraic(q) + ")";
    return r;
  }
  // Irreducible: the order of x divides 2^n - 1; strip prime factors while
  // x^(order/q) is still 1.
  const gf2::Ring ring(p);
  std::uint64_t order = r.group_order;
  for (const PrimePower& f : factor_mersenne(n)) {
    for (int e = 0; e < f.exponent && ring.x_pow(order / f.prime) == 1; ++e) order /= f.prime;
  }
  r.order_of_x = order;
  r.primitive = order == r.group_order;
  if (r.primitive) {
    r.reason = name + " is primitive: x has order 2^" + std::to_string(n) + " - 1 = " +
               std::to_string(r.group_order);
  } else {
    r.reason = name + " is irreducible but not primitive: x has order " + std::to_string(order) +
               ", not 2^" + std::to_string(n) + " - 1 = " + std::to_string(r.group_order) +
               " (the sequence would repeat after " + std::to_string(order) + ")";
  }
  return r;
}

void for_each_primitive(int n, const std::function<bool(Poly)>& visit) {
  if (n < kMinOrder || n > kMaxOrder) throw std::invalid_argument("for_each_primitive: order out of range");
  const Poly top = Poly{1} << n;
  // Masks x^n + (middle bits) + 1 in increasing order.
  const std::uint64_t middles = std::uint64_t{1} << (n - 1);
  for (std::uint64_t mid = 0; mid < middles; ++mid) {
    const Poly p = top | (mid << 1) | 1u;
    if (primitive_given_degree(p, n) && !visit(p)) return;
  }
}

std::uint64_t count_primitive(int n) {
  std::uint64_t count = 0;
  for_each_primitive(n, [&](Poly) {
    ++count;
    return true;
  });
  return count;
}

std::uint64_t expected_primitive_count(int n) {
  const std::uint64_t order = (std::uint64_t{1} << n) - 1;
  return euler_phi(order, factor_mersenne(n)) / static_cast<std::uint64_t>(n);
}

Poly default_polynomial(int n) {
  if (n < kMinOrder || n > kMaxOrder) throw std::invalid_argument("default_polynomial: order out of range");
  // Thesis Table 1 (section II.4), SPEC §1.
  static constexpr std::array<Poly, 7> kThesis = {0x13, 0x25, 0x43, 0x89, 0x11d, 0x211, 0x409};
  if (n >= 4 && n <= 10) return kThesis[static_cast<std::size_t>(n - 4)];
  const Poly ends = (Poly{1} << n) | 1u;
  // Least weight first (3, 5, 7, ...: even weights are divisible by x + 1);
  // within a weight, the smallest mask.
  for (int inner = 1; inner <= n - 1; inner += 2) {
    std::vector<Poly> candidates;
    // All subsets of {1..n-1} of size `inner`, via Gosper's hack.
    std::uint64_t subset = (std::uint64_t{1} << inner) - 1;
    const std::uint64_t limit = std::uint64_t{1} << (n - 1);
    while (subset < limit) {
      candidates.push_back(ends | (subset << 1));
      const std::uint64_t c = subset & (~subset + 1);
      const std::uint64_t r = subset + c;
      subset = (((r ^ subset) >> 2) / c) | r;
    }
    std::sort(candidates.begin(), candidates.end());
    for (Poly p : candidates)
      if (primitive_given_degree(p, n)) return p;
  }
  throw std::logic_error("default_polynomial: no primitive polynomial found");
}

}  // namespace guidepath
