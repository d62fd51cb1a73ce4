// Memory for the streaming loops of the solvers: 64-byte aligned (one cache line, one
// AVX-512 register) and padded with zeros to a whole number of SIMD lanes, so that a loop
// over a row of F or a channel of B never splits a cache line and has no scalar tail.
#pragma once

#include <cstddef>
#include <new>
#include <vector>

namespace rad {

inline constexpr std::size_t kSimdBytes = 64;
inline constexpr std::size_t kSimdDoubles = kSimdBytes / sizeof(double);

// n rounded up to a whole number of SIMD lanes of doubles.
constexpr std::size_t paddedLength(std::size_t n) { return (n + kSimdDoubles - 1) / kSimdDoubles * kSimdDoubles; }

template <class T>
struct AlignedAllocator {
    using value_type = T;
    AlignedAllocator() = default;
    template <class U>
    AlignedAllocator(const AlignedAllocator<U>&) noexcept {}
    T* allocate(std::size_t n) {
        return static_cast<T*>(::operator new(n * sizeof(T), std::align_val_t(kSimdBytes)));
    }
    void deallocate(T* p, std::size_t) noexcept { ::operator delete(p, std::align_val_t(kSimdBytes)); }
    template <class U>
    bool operator==(const AlignedAllocator<U>&) const noexcept { return true; }
};

template <class T>
using AlignedVector = std::vector<T, AlignedAllocator<T>>;

}  // namespace rad
