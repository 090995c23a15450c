#pragma once
// Deterministic random streams. Every random stream in coseek is derived from a user seed and a
// stream name, so results do not depend on thread count or on the order streams are created.

#include <cmath>
#include <cstdint>
#include <random>
#include <string_view>

namespace coseek {

// SplitMix64 finaliser: a good 64-bit mixing function.
[[nodiscard]] inline std::uint64_t mix64(std::uint64_t z) {
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

// Seed for the named stream `name` (and optional index) of a run with `seed`.
[[nodiscard]] inline std::uint64_t derive_seed(std::uint64_t seed, std::string_view name,
                                               std::uint64_t index = 0) {
  std::uint64_t h = 0xcbf29ce484222325ULL;  // FNV-1a over the name
  for (char c : name) {
    h ^= static_cast<unsigned char>(c);
    h *= 0x100000001b3ULL;
  }
  return mix64(mix64(seed ^ h) + index);
}

using Rng = std::mt19937_64;

// A standard normal sample computed from the engine alone (Box-Muller), so that the sequence is
// the same with every standard library, unlike std::normal_distribution.
[[nodiscard]] inline double standard_normal(Rng& rng) {
  constexpr double kScale = 1.0 / 18446744073709551616.0;  // 2^-64
  const double u1 = (static_cast<double>(rng()) + 0.5) * kScale;
  const double u2 = (static_cast<double>(rng()) + 0.5) * kScale;
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
}
// Uniform in [0, 1), library-independent.
[[nodiscard]] inline double uniform01(Rng& rng) {
  return static_cast<double>(rng() >> 11) * (1.0 / 9007199254740992.0);
}

}  // namespace coseek
