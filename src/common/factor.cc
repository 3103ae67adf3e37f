#include "common/factor.h"

#include <algorithm>
#include <array>
#include <map>
#include <mutex>
#include <numeric>
#include <stdexcept>

#include "common/int128.h"

namespace guidepath {

namespace {


std::uint64_t mulmod(std::uint64_t a, std::uint64_t b, std::uint64_t m) {
  return static_cast<std::uint64_t>(static_cast<u128>(a) * b % m);
}

std::uint64_t powmod(std::uint64_t a, std::uint64_t e, std::uint64_t m) {
  std::uint64_t r = 1 % m;
  a %= m;
  while (e) {
    if (e & 1u) r = mulmod(r, a, m);
    a = mulmod(a, a, m);
    e >>= 1;
  }
  return r;
}

// Pollard's rho with Brent's cycle detection; returns a non-trivial factor of
// the composite n (n odd, not a prime power of a small prime).
std::uint64_t pollard_brent(std::uint64_t n) {
  for (std::uint64_t c = 1;; ++c) {
    std::uint64_t y = 2, x = 2, g = 1, q = 1, ys = 2;
    const std::uint64_t m = 128;
    std::uint64_t r = 1;
    auto f = [&](std::uint64_t v) { return (mulmod(v, v, n) + c) % n; };
    do {
      x = y;
      for (std::uint64_t i = 0; i < r; ++i) y = f(y);
      std::uint64_t k = 0;
      do {
        ys = y;
        for (std::uint64_t i = 0; i < std::min(m, r - k); ++i) {
          y = f(y);
          q = mulmod(q, x > y ? x - y : y - x, n);
        }
        g = std::gcd(q, n);
        k += m;
      } while (k < r && g == 1);
      r *= 2;
    } while (g == 1);
    if (g == n) {
      do {
        ys = f(ys);
        g = std::gcd(x > ys ? x - ys : ys - x, n);
      } while (g == 1);
    }
    if (g != n) return g;
  }
}

void factor_into(std::uint64_t n, std::map<std::uint64_t, int>& out) {
  if (n == 1) return;
  if (is_prime_u64(n)) {
    ++out[n];
    return;
  }
  const std::uint64_t d = pollard_brent(n);
  factor_into(d, out);
  factor_into(n / d, out);
}

}  // namespace

bool is_prime_u64(std::uint64_t n) {
  if (n < 2) return false;
  static constexpr std::array<std::uint64_t, 12> kBases = {2, 3, 5, 7, 11, 13, 17, 19, 23, 29, 31, 37};
  for (std::uint64_t p : kBases) {
    if (n % p == 0) return n == p;
  }
  std::uint64_t d = n - 1;
  int s = 0;
  while ((d & 1u) == 0) {
    d >>= 1;
    ++s;
  }
  for (std::uint64_t a : kBases) {
    std::uint64_t x = powmod(a, d, n);
    if (x == 1 || x == n - 1) continue;
    bool composite = true;
    for (int i = 1; i < s; ++i) {
      x = mulmod(x, x, n);
      if (x == n - 1) {
        composite = false;
        break;
      }
    }
    if (composite) return false;
  }
  return true;
}

std::vector<PrimePower> factor_u64(std::uint64_t n) {
  if (n == 0) throw std::invalid_argument("factor_u64: zero has no factorisation");
  std::map<std::uint64_t, int> found;
  for (std::uint64_t p = 2; p < 1000 && p * p <= n; p += (p == 2 ? 1 : 2)) {
    while (n % p == 0) {
      ++found[p];
      n /= p;
    }
  }
  factor_into(n, found);
  std::vector<PrimePower> out;
  for (auto [p, e] : found) out.push_back({p, e});
  return out;
}

const std::vector<PrimePower>& factor_mersenne(int n) {
  if (n < 1 || n > 64) throw std::invalid_argument("factor_mersenne: n must be 1..64");
  static std::mutex mutex;
  static std::array<std::vector<PrimePower>, 65> cache;
  static std::array<bool, 65> done{};
  std::lock_guard<std::mutex> lock(mutex);
  if (!done[n]) {
    const std::uint64_t v = n == 64 ? ~std::uint64_t{0} : (std::uint64_t{1} << n) - 1;
    cache[n] = v == 1 ? std::vector<PrimePower>{} : factor_u64(v);
    done[n] = true;
  }
  return cache[n];
}

std::uint64_t euler_phi(std::uint64_t n, const std::vector<PrimePower>& factors) {
  std::uint64_t phi = n;
  for (const auto& f : factors) phi = phi / f.prime * (f.prime - 1);
  return phi;
}

}  // namespace guidepath
