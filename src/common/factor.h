#pragma once
// Integer factorisation for the group orders 2^n - 1 (n <= 63), done at run
// time: trial division, then Miller-Rabin and Pollard-Brent rho.
#include <cstdint>
#include <vector>

namespace guidepath {

struct PrimePower {
  std::uint64_t prime = 0;
  int exponent = 0;
};

// Deterministic for all 64-bit n (Miller-Rabin with the first 12 primes).
bool is_prime_u64(std::uint64_t n);
// Prime factorisation in increasing order of primes; factor(1) is empty.
std::vector<PrimePower> factor_u64(std::uint64_t n);
// Factorisation of 2^n - 1 for 1 <= n <= 64, cached per n (thread-safe).
const std::vector<PrimePower>& factor_mersenne(int n);
// Euler's totient from a factorisation.
std::uint64_t euler_phi(std::uint64_t n, const std::vector<PrimePower>& factors);

}  // namespace guidepath
