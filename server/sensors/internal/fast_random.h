// A small, fast, seedable random source for per-pixel sensor noise (std::normal_distribution
// costs several times more per sample, which matters at 900k samples per frame).
#pragma once

#include <cmath>
#include <cstdint>

namespace flatland::sensors::internal {

class FastRandom {
 public:
  explicit FastRandom(uint64_t seed) : state_(seed) {}

  uint64_t nextU64() {  // splitmix64
    uint64_t z = (state_ += kGamma);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  // Skips n draws of nextU64 (a splitmix64 state is a counter).
  void discard(uint64_t n) { state_ += n * kGamma; }
  // Uniform in (0, 1).
  double uniform() { return ((nextU64() >> 11) + 0.5) * (1.0 / 9007199254740992.0); }
  // Exact standard normal (Box-Muller): for noise whose tails matter (IMU).
  double normal() {
    const double r = std::sqrt(-2.0 * std::log(uniform()));
    return r * std::cos(2.0 * M_PI * uniform());
  }
  // Zero-mean, unit-variance, bell-shaped (sum of four uniforms, Irwin-Hall; tails cut at
  // +-3.46 sigma): about ten times cheaper than normal(), for per-pixel image and depth noise.
  double fastNormal() {
    const uint64_t bits = nextU64();
    constexpr double kScale = 1.0 / 65536.0;
    const double sum =
        ((bits & 0xFFFF) + ((bits >> 16) & 0xFFFF) + ((bits >> 32) & 0xFFFF) + (bits >> 48) + 2.0) *
        kScale;
    return (sum - 2.0) * 1.7320508075688772;  // sqrt(12 / 4)
  }

 private:
  static constexpr uint64_t kGamma = 0x9E3779B97F4A7C15ull;
  uint64_t state_;
};

}  // namespace flatland::sensors::internal
