// Deterministic per-sample random numbers: PCG32 (O'Neill 2014), seeded from (seed, pixel, sample)
// so that renders do not depend on thread scheduling.
#pragma once

#include <cstdint>

namespace vct {

class Rng {
  public:
    Rng(uint64_t seed, uint64_t stream) {
        inc_ = (stream << 1u) | 1u;
        state_ = 0;
        nextU32();
        state_ += seed;
        nextU32();
    }
    uint32_t nextU32() {
        const uint64_t old = state_;
        state_ = old * 6364136223846793005ull + inc_;
        const auto xorshifted = static_cast<uint32_t>(((old >> 18u) ^ old) >> 27u);
        const auto rot = static_cast<uint32_t>(old >> 59u);
        return (xorshifted >> rot) | (xorshifted << ((-rot) & 31u));
    }
    /// Uniform in [0, 1).
    float next() { return static_cast<float>(nextU32() >> 8) * 0x1p-24f; }

  private:
    uint64_t state_ = 0;
    uint64_t inc_ = 0;
};

/// Mixes several integers into one seed (splitmix64 finaliser).
inline uint64_t hashSeed(uint64_t a, uint64_t b = 0, uint64_t c = 0) {
    uint64_t z = a + 0x9e3779b97f4a7c15ull * (b + 1) + 0xbf58476d1ce4e5b9ull * (c + 1);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
}

}  // namespace vct
