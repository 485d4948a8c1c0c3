#pragma once
// Counter-based random numbers: the value for a key (seed, stream, index,
// counter) does not depend on call order or on the number of threads, so
// simulations stay bit-identical across thread counts and resumes.
// SplitMix64 (Steele, Lea & Flood 2014, "Fast splittable pseudorandom number
// generators") is the mixing function; every module uses this one copy.
#include <cstdint>

namespace selfcharge {

// The SplitMix64 output for state x (x + golden gamma, then the finaliser): a
// bijective mixer of one 64-bit word.
inline std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

// The sequential generator: returns splitmix64(state) and advances state.
inline std::uint64_t splitmix64_next(std::uint64_t& state) {
  const std::uint64_t r = splitmix64(state);
  state += 0x9E3779B97F4A7C15ull;
  return r;
}

// Uniform in the open interval (0, 1) (never 0: logs are safe), 53 bits, for
// the key (seed, stream, index, counter).
double counter_uniform(std::uint64_t seed, std::uint64_t stream, std::uint64_t index,
                       std::uint64_t counter);
// Standard normal (Box–Muller on two counter_uniform draws).
double counter_normal(std::uint64_t seed, std::uint64_t stream, std::uint64_t index,
                      std::uint64_t counter);

}  // namespace selfcharge
