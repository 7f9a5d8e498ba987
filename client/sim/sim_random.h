// SimRandom: a small seeded generator whose output is the same on every
// platform and standard library, so a (world, seed) pair always produces the
// same textures, noise and logs. (std::normal_distribution and friends are
// implementation-defined and would make logs differ between toolchains.)
//
// Not thread-safe: one instance per thread or per purpose.
#ifndef LOOPMAP_CLIENT_SIM_SIM_RANDOM_H_
#define LOOPMAP_CLIENT_SIM_SIM_RANDOM_H_

#include <cmath>
#include <cstdint>
#include <numbers>

namespace loopmap::sim {

// SplitMix64 finaliser: a good 64-bit mix, also used to derive sub-seeds.
constexpr uint64_t MixSeed(uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

class SimRandom {
 public:
  explicit SimRandom(uint64_t seed) : state_(MixSeed(seed)) {}

  uint64_t Next() {
    state_ += 0x9e3779b97f4a7c15ULL;
    uint64_t z = state_;
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }

  // Uniform in [0, 1).
  double Uniform() { return static_cast<double>(Next() >> 11) * 0x1.0p-53; }
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
  // Uniform integer in [lo, hi].
  int UniformInt(int lo, int hi) {
    return lo + static_cast<int>(Next() % static_cast<uint64_t>(hi - lo + 1));
  }
  // Standard normal, Box-Muller (one value per call; simplicity over speed).
  double Gaussian() {
    const double u1 = 1.0 - Uniform();  // (0, 1], so log() is finite.
    const double u2 = Uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
  }

 private:
  uint64_t state_;
};

}  // namespace loopmap::sim

#endif  // LOOPMAP_CLIENT_SIM_SIM_RANDOM_H_
