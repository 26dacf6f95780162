// Counter-based random numbers (DESIGN.md "Determinism"): a value is a pure function of
// (stream, seed, step, index), so thread scheduling and run history cannot change it.
// The mixing function is SplitMix64's finaliser (Steele, Lea, Flood 2014).
#pragma once

#include <cstdint>

namespace millviz {

// Stream ids: one per random decision of the model.
enum class RngStream : std::uint64_t {
  Ignition = 1,  // choice of the first reacting particle among the compressed ones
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

// Uniform integer in [0, n), n > 0 (multiply-shift; bias below 2^-40 for n < 2^24).
inline std::uint64_t random_below(std::uint64_t n, RngStream stream, std::uint64_t seed, std::uint64_t step) {
  const unsigned __int128 p = static_cast<unsigned __int128>(random_u64(stream, seed, step, 0)) * n;
  return static_cast<std::uint64_t>(p >> 64);
}

}  // namespace millviz
