#pragma once
// Polynomials over GF(2) as 64-bit masks: bit k is the coefficient of x^k
// (x^4 + x + 1 -> 0x13). Degrees up to 63 (SPEC §1: 64-bit state).
#include <cstdint>
#include <string>
#include <vector>

namespace guidepath::gf2 {

using Poly = std::uint64_t;

// Degree of a; -1 for the zero polynomial.
int degree(Poly a);

// Full product of two polynomials of degree <= 63: {low 64 bits, high 64 bits}.
struct Wide {
  std::uint64_t lo = 0;
  std::uint64_t hi = 0;
};
Wide clmul(Poly a, Poly b);

// a mod m for a 128-bit dividend (m != 0).
Poly reduce(Wide a, Poly m);
// a mod m.
Poly mod(Poly a, Poly m);
// Quotient and remainder of a / m.
void divmod(Poly a, Poly m, Poly& quotient, Poly& remainder);
// Greatest common divisor (monic by construction over GF(2)).
Poly gcd(Poly a, Poly b);
// Formal derivative: d/dx sum a_k x^k = sum_{k odd} x^(k-1).
Poly derivative(Poly a);
// Product of a and b if it fits in 64 bits (degree sum <= 63).
Poly mul(Poly a, Poly b);

// Arithmetic in GF(2)[x] / m(x), m of degree 1..63. Multiplication uses a
// carry-less multiply (PCLMULQDQ when the CPU has it) and a Barrett reduction:
// q = floor(floor(ab / x^n) * mu / x^n) with mu = floor(x^2n / m), r = ab + q m.
class Ring {
 public:
  explicit Ring(Poly modulus);
  int degree() const { return n_; }
  Poly modulus() const { return m_; }
  Poly mul(Poly a, Poly b) const;
  Poly sqr(Poly a) const { return mul(a, a); }
  // a^e by square-and-multiply (e may be any 64-bit value).
  Poly pow(Poly a, std::uint64_t e) const;
  // x^e mod m.
  Poly x_pow(std::uint64_t e) const { return pow(2, e); }

 private:
  Poly m_;
  Poly mu_;  // floor(x^(2n) / m), degree n
  int n_;
};

// "0x13" for 0x13.
std::string to_hex(Poly a);
// "x^4+x+1".
std::string to_algebraic(Poly a);
// [4, 1, 0]: exponents with a non-zero coefficient, highest first.
std::vector<int> taps(Poly a);
Poly from_taps(const std::vector<int>& exponents);

// Parses "0x13", "[4,1,0]", "4,1,0" or "x^4+x+1". Throws InputError naming
// `where` (a flag or file) on anything else.
Poly parse_poly(const std::string& text, const std::string& where);

}  // namespace guidepath::gf2
