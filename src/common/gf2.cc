#include "common/gf2.h"

#include <algorithm>
#include <bit>
#include <cctype>
#include <sstream>

#include "common/error.h"

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#define GUIDEPATH_HAVE_X86 1
#endif

namespace guidepath::gf2 {

int degree(Poly a) { return a == 0 ? -1 : 63 - std::countl_zero(a); }

namespace {

inline Wide clmul_soft(Poly a, Poly b) {
  Wide r;
  while (b != 0) {
    const int i = std::countr_zero(b);
    r.lo ^= a << i;
    if (i != 0) r.hi ^= a >> (64 - i);
    b &= b - 1;
  }
  return r;
}

#ifdef GUIDEPATH_HAVE_X86
__attribute__((target("pclmul,sse2"))) inline Wide clmul_hw(Poly a, Poly b) {
  const __m128i x = _mm_set_epi64x(0, static_cast<long long>(a));
  const __m128i y = _mm_set_epi64x(0, static_cast<long long>(b));
  const __m128i p = _mm_clmulepi64_si128(x, y, 0x00);
  alignas(16) std::uint64_t out[2];
  _mm_store_si128(reinterpret_cast<__m128i*>(out), p);
  return {out[0], out[1]};
}

// Barrett step in one function so that the three products stay in registers.
__attribute__((target("pclmul,sse2"))) Poly barrett_hw(Poly a, Poly b, Poly m, Poly mu, int n) {
  const Wide ab = clmul_hw(a, b);
  const Poly h = (ab.lo >> n) | (ab.hi << (64 - n));  // 1 <= n <= 63
  const Wide hm = clmul_hw(h, mu);
  const Poly q = (hm.lo >> n) | (hm.hi << (64 - n));
  const Wide qm = clmul_hw(q, m);
  return (ab.lo ^ qm.lo) & ((Poly{1} << n) - 1);
}

const bool kHasPclmul = __builtin_cpu_supports("pclmul");
#else
const bool kHasPclmul = false;
#endif

Poly barrett_soft(Poly a, Poly b, Poly m, Poly mu, int n) {
  const Wide ab = clmul_soft(a, b);
  const Poly h = (ab.lo >> n) | (ab.hi << (64 - n));
  const Wide hm = clmul_soft(h, mu);
  const Poly q = (hm.lo >> n) | (hm.hi << (64 - n));
  const Wide qm = clmul_soft(q, m);
  return (ab.lo ^ qm.lo) & ((Poly{1} << n) - 1);
}

}  // namespace

Wide clmul(Poly a, Poly b) {
#ifdef GUIDEPATH_HAVE_X86
  if (kHasPclmul) return clmul_hw(a, b);
#endif
  return clmul_soft(a, b);
}

Poly reduce(Wide a, Poly m) {
  const int n = degree(m);
  if (n < 0) throw std::invalid_argument("gf2::reduce: zero modulus");
  if (n == 0) return 0;
  // Long division, one dividend bit at a time from x^127 down; the running
  // remainder has degree < n <= 63 before each shift, so it fits in 64 bits.
  Poly r = 0;
  for (int bit = 127; bit >= 0; --bit) {
    const std::uint64_t word = bit >= 64 ? a.hi : a.lo;
    const Poly in = (word >> (bit & 63)) & 1u;
    r = (r << 1) | in;
    if ((r >> n) & 1u) r ^= m;
  }
  return r;
}

Poly mod(Poly a, Poly m) {
  const int n = degree(m);
  if (n < 0) throw std::invalid_argument("gf2::mod: zero modulus");
  int d = degree(a);
  while (d >= n) {
    a ^= m << (d - n);
    d = degree(a);
  }
  return a;
}

void divmod(Poly a, Poly m, Poly& quotient, Poly& remainder) {
  const int n = degree(m);
  if (n < 0) throw std::invalid_argument("gf2::divmod: zero modulus");
  quotient = 0;
  int d = degree(a);
  while (d >= n) {
    quotient |= Poly{1} << (d - n);
    a ^= m << (d - n);
    d = degree(a);
  }
  remainder = a;
}

Poly gcd(Poly a, Poly b) {
  while (b != 0) {
    a = mod(a, b);
    std::swap(a, b);
  }
  return a;
}

Poly derivative(Poly a) {
  // Odd exponents k contribute x^(k-1); even ones vanish (2 = 0 in GF(2)).
  return (a >> 1) & 0x5555555555555555ULL;
}

Poly mul(Poly a, Poly b) {
  if (a == 0 || b == 0) return 0;
  if (degree(a) + degree(b) > 63) throw std::overflow_error("gf2::mul: product degree exceeds 63");
  return clmul(a, b).lo;
}

Ring::Ring(Poly modulus) : m_(modulus), mu_(0), n_(gf2::degree(modulus)) {
  if (n_ < 1) throw std::invalid_argument("gf2::Ring: modulus must have degree >= 1");
  // mu = floor(x^(2n) / m) by long division over the 2n+1 dividend bits.
  Poly r = 0;
  Poly q = 0;
  for (int bit = 2 * n_; bit >= 0; --bit) {
    r = (r << 1) | (bit == 2 * n_ ? 1u : 0u);
    q <<= 1;
    if ((r >> n_) & 1u) {
      r ^= m_;
      q |= 1u;
    }
  }
  mu_ = q;
}

Poly Ring::mul(Poly a, Poly b) const {
#ifdef GUIDEPATH_HAVE_X86
  if (kHasPclmul) return barrett_hw(a, b, m_, mu_, n_);
#endif
  return barrett_soft(a, b, m_, mu_, n_);
}

Poly Ring::pow(Poly a, std::uint64_t e) const {
  Poly result = mod(1, m_);
  a = mod(a, m_);
  while (e != 0) {
    if (e & 1u) result = mul(result, a);
    e >>= 1;
    if (e != 0) a = mul(a, a);
  }
  return result;
}

std::string to_hex(Poly a) {
  std::ostringstream out;
  out << "0x" << std::hex << a;
  return out.str();
}

std::string to_algebraic(Poly a) {
  if (a == 0) return "0";
  std::string s;
  for (int k = 63; k >= 0; --k) {
    if (!((a >> k) & 1u)) continue;
    if (!s.empty()) s += "+";
    if (k == 0) s += "1";
    else if (k == 1) s += "x";
    else s += "x^" + std::to_string(k);
  }
  return s;
}

std::vector<int> taps(Poly a) {
  std::vector<int> t;
  for (int k = 63; k >= 0; --k)
    if ((a >> k) & 1u) t.push_back(k);
  return t;
}

Poly from_taps(const std::vector<int>& exponents) {
  Poly a = 0;
  for (int k : exponents) {
    if (k < 0 || k > 63) throw std::invalid_argument("gf2::from_taps: exponent out of range");
    a ^= Poly{1} << k;
  }
  return a;
}

namespace {

std::string strip(const std::string& s) {
  std::string out;
  for (char c : s)
    if (!std::isspace(static_cast<unsigned char>(c))) out += c;
  return out;
}

int parse_exponent(const std::string& tok, const std::string& where, const std::string& text) {
  if (tok.empty() || tok.size() > 2 || !std::all_of(tok.begin(), tok.end(), [](char c) { return std::isdigit(static_cast<unsigned char>(c)); }))
    throw_input_error(where, "cannot read '" + text + "' as a polynomial: exponent '" + tok +
                                 "' is not a number 0..63 (write 0x13, [4,1,0] or x^4+x+1)");
  const int k = std::stoi(tok);
  if (k > 63)
    throw_input_error(where, "exponent " + tok + " in '" + text + "' exceeds 63 (degrees up to 63 are supported)");
  return k;
}

}  // namespace

Poly parse_poly(const std::string& raw, const std::string& where) {
  const std::string text = strip(raw);
  const std::string hint = " (write a hex mask like 0x13, a tap list like [4,1,0], or x^4+x+1)";
  if (text.empty()) throw_input_error(where, "empty polynomial" + hint);
  if (text.size() > 2 && text[0] == '0' && (text[1] == 'x' || text[1] == 'X')) {
    const std::string digits = text.substr(2);
    if (digits.size() > 16 || !std::all_of(digits.begin(), digits.end(), [](char c) { return std::isxdigit(static_cast<unsigned char>(c)); }))
      throw_input_error(where, "'" + raw + "' is not a hex mask of at most 64 bits" + hint);
    return std::stoull(digits, nullptr, 16);
  }
  if (text.find('x') != std::string::npos || text.find('X') != std::string::npos) {
    Poly a = 0;
    std::stringstream ss(text);
    std::string term;
    while (std::getline(ss, term, '+')) {
      int k;
      if (term == "1") k = 0;
      else if (term == "x" || term == "X") k = 1;
      else if (term.size() > 2 && (term[0] == 'x' || term[0] == 'X') && term[1] == '^') k = parse_exponent(term.substr(2), where, raw);
      else throw_input_error(where, "cannot read term '" + term + "' of '" + raw + "'" + hint);
      a ^= Poly{1} << k;
    }
    return a;
  }
  std::string list = text;
  if (list.front() == '[') {
    if (list.back() != ']') throw_input_error(where, "tap list '" + raw + "' lacks its closing ']'" + hint);
    list = list.substr(1, list.size() - 2);
  }
  if (list.find(',') == std::string::npos)
    throw_input_error(where, "'" + raw + "' is neither a hex mask (0x...) nor a tap list" + hint);
  Poly a = 0;
  std::stringstream ss(list);
  std::string tok;
  while (std::getline(ss, tok, ',')) {
    const int k = parse_exponent(tok, where, raw);
    if ((a >> k) & 1u) throw_input_error(where, "exponent " + tok + " appears twice in '" + raw + "'");
    a |= Poly{1} << k;
  }
  return a;
}

}  // namespace guidepath::gf2
