#pragma once
// Primitive polynomials over GF(2) (SPEC §1, DESIGN "Sequence").
#include <cstdint>
#include <functional>
#include <string>

#include "common/gf2.h"

namespace guidepath {

inline constexpr int kMinOrder = 2;   // the sequence library (SPEC §1)
inline constexpr int kMaxOrder = 63;

// Why a polynomial is or is not primitive, for `guidepath sequence --check`.
struct PrimitivityReport {
  gf2::Poly poly = 0;
  int degree = -1;
  bool primitive = false;
  bool irreducible = false;
  gf2::Poly factor = 0;          // a non-trivial factor when reducible
  std::uint64_t order_of_x = 0;  // multiplicative order of x mod p when p(0) = 1 and p is irreducible
  std::uint64_t group_order = 0; // 2^n - 1
  std::string reason;            // one sentence
};

// p is primitive iff x has order exactly 2^n - 1 modulo p: x^(2^n) = x and
// x^((2^n - 1)/q) != 1 for every prime q | 2^n - 1 (that order forces p to be
// irreducible, since then every non-zero residue is a power of x).
bool is_primitive(gf2::Poly p);
PrimitivityReport check_primitive(gf2::Poly p);

// Calls visit(p) for every primitive polynomial of degree n in increasing mask
// order, streaming; stops early when visit returns false.
void for_each_primitive(int n, const std::function<bool(gf2::Poly)>& visit);
// Number of primitive polynomials of degree n, by enumeration.
std::uint64_t count_primitive(int n);
// phi(2^n - 1) / n, the number the enumeration must give.
std::uint64_t expected_primitive_count(int n);

// SPEC §1: thesis Table 1 for n = 4..10, otherwise least weight, then
// smallest mask. Throws std::invalid_argument outside kMinOrder..kMaxOrder.
gf2::Poly default_polynomial(int n);

// Throws InputError naming `where` unless kMinOrder <= n <= kMaxOrder.
void check_order(int n, const std::string& where);

}  // namespace guidepath
