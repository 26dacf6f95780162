// Counter-based random numbers (docs/model.md "Numerical scheme", determinism): a value is a pure function of
// (stream, seed, step, index), so thread scheduling and run history cannot change it.
// The mixing function is SplitMix64's finaliser (Steele, Lea, Flood 2014).
#pragma once

#include <cstdint>

namespace millviz {

// Stream ids: one per random decision of the model.
enum class RngStream : std::uint64_t {
  Ignition = 1,       // choice of the first reacting particle among the compressed ones
  InitialJitter = 2,  // displacement of each body's start (step = axis 0..2, index = body; the ball is N)
};

inline std::uint64_t mix64(std::uint64_t z) {
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

inline std::uint64_t random_u64(RngStream stream, std::uint64_t seed, std::uint64_t step, std::uint64_t index) {
  return mix64(mix64(mix64(mix64(static_cast<std::uint64_t>(stream)) ^ seed) ^ step) ^ index);
}

// Uniform integer in [0, n), 0 < n < 2^32 (multiply-shift of the top 32 bits; bias below n / 2^32).
inline std::uint64_t random_below(std::uint64_t n, RngStream stream, std::uint64_t seed, std::uint64_t step) {
  const std::uint64_t u32 = random_u64(stream, seed, step, 0) >> 32;
  return (u32 * n) >> 32;
}

}  // namespace millviz
