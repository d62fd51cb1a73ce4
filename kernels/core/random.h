// Counter-based random numbers: a generator keyed by (seed, stream, substream), so the
// numbers a kernel draws for element i (or the pair i, j) never depend on which thread
// computes it, or in which order. Same seed, same numbers, whatever --threads.
//
// SplitMix64 (Steele, Lea & Flood, "Fast splittable pseudorandom number generators",
// OOPSLA 2014) hashes the key into the state of a PCG32 generator (O'Neill 2014).
#pragma once

#include <cstdint>

namespace rad {

inline std::uint64_t splitmix64(std::uint64_t x) {
    x += 0x9e3779b97f4a7c15ull;
    x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
    x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
    return x ^ (x >> 31);
}

class Rng {
public:
    Rng(std::uint64_t seed, std::uint64_t stream, std::uint64_t substream = 0) {
        const std::uint64_t key = splitmix64(splitmix64(splitmix64(seed) ^ stream) ^ substream);
        state_ = splitmix64(key);
        increment_ = (splitmix64(key ^ 0xda3e39cb94b95bdbull) << 1u) | 1u;
    }

    std::uint32_t nextUint() {  // PCG-XSH-RR
        const std::uint64_t old = state_;
        state_ = old * 6364136223846793005ull + increment_;
        const auto xorshifted = std::uint32_t(((old >> 18u) ^ old) >> 27u);
        const auto rot = std::uint32_t(old >> 59u);
        return (xorshifted >> rot) | (xorshifted << ((32u - rot) & 31u));
    }

    // Uniform in [0, 1), 53 random bits.
    double uniform() {
        const std::uint64_t hi = nextUint(), lo = nextUint();
        return double(((hi << 32) | lo) >> 11) * 0x1.0p-53;
    }

private:
    std::uint64_t state_, increment_;
};

}  // namespace rad
