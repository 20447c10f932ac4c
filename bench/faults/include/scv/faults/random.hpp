#pragma once
// Counter-based random numbers for fault decisions: every draw is a pure function of
// (seed, stream, counter), so a decision never depends on how many other draws happened before
// it (adding a fault does not shift another fault's random sequence) and the same seed gives the
// same decisions with any standard library.
#include <cstdint>
#include <string>

namespace scv::faults {

inline uint64_t splitmix64(uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

// FNV-1a, to derive a stream from a fault id.
inline uint64_t hashName(const std::string& s) {
  uint64_t h = 0xCBF29CE484222325ull;
  for (unsigned char c : s) {
    h ^= c;
    h *= 0x100000001B3ull;
  }
  return h;
}

// Uniform in [0, 1) with 53 random bits.
inline double uniform01(uint64_t seed, uint64_t stream, uint64_t counter) {
  const uint64_t x = splitmix64(seed ^ splitmix64(stream ^ splitmix64(counter)));
  return static_cast<double>(x >> 11) * 0x1.0p-53;
}

}  // namespace scv::faults
