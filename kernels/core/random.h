// Counter-based random numbers: a generator keyed by (seed, stream, substream), so the
// numbers a kernel draws for element i (or the pair i, j) never depend on which thread
// computes it, or in which order. Same seed, same numbers, whatever --threads.
//
// SplitMix64 (Steele, Lea & Flood, "Fast splittable pseudorandom number generators",
// OOPSLA 2014) hashes the key into the state of a PCG32 generator (O'Neill 2014).
#pragma once

#include <cstddef>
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
        state_ = old * kMultiplier + increment_;
        return output(old);
    }

    // The next `count` numbers, exactly those of `count` calls to nextUint(), computed as four
    // interleaved chains (the LCG jumped four steps at a time: s_(n+4) = a^4 s_n +
    // c (a^3 + a^2 + a + 1) mod 2^64), so that the multiplications no longer wait on each other.
    void fill(std::uint32_t* out, std::size_t count) {
        constexpr std::uint64_t a = kMultiplier, a2 = a * a, a4 = a2 * a2;
        const std::uint64_t c4 = increment_ * (1u + a + a2 + a2 * a);
        std::uint64_t chain[4] = {state_, 0, 0, 0};
        for (int l = 1; l < 4; ++l) chain[l] = chain[l - 1] * a + increment_;
        std::size_t k = 0;
        for (; k + 4 <= count; k += 4) {
            for (int l = 0; l < 4; ++l) {
                out[k + std::size_t(l)] = output(chain[l]);
                chain[l] = chain[l] * a4 + c4;
            }
        }
        state_ = chain[0];  // the state at position k
        for (; k < count; ++k) out[k] = nextUint();
    }

    // Uniform in [0, 1), 53 random bits.
    double uniform() {
        const std::uint64_t hi = nextUint(), lo = nextUint();
        return double(((hi << 32) | lo) >> 11) * 0x1.0p-53;
    }

private:
    static constexpr std::uint64_t kMultiplier = 6364136223846793005ull;
    static std::uint32_t output(std::uint64_t old) {
        const auto xorshifted = std::uint32_t(((old >> 18u) ^ old) >> 27u);
        const auto rot = std::uint32_t(old >> 59u);
        return (xorshifted >> rot) | (xorshifted << ((32u - rot) & 31u));
    }

    std::uint64_t state_, increment_;
};

}  // namespace rad
