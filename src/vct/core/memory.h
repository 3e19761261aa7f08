// Large flat arrays backed by transparent huge pages. On the virtual machines this project runs
// on, first touching memory in 4 KB pages costs about 3 ms per MB — longer than writing it — and
// the octree's pools are hundreds of MB; 2 MB pages cut the page faults 512-fold.
#pragma once

#include <cstddef>
#include <cstdint>
#include <new>
#include <vector>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace vct {

inline constexpr size_t kHugePageBytes = size_t(2) << 20;

/// Asks Linux to back the 2 MB pages inside [p, p + bytes) with huge pages (a hint, honoured where
/// transparent huge pages are enabled for madvise).
inline void adviseHugePages(void* p, size_t bytes) {
#if defined(__linux__) && defined(MADV_HUGEPAGE)
    const uintptr_t begin = (uintptr_t(p) + kHugePageBytes - 1) & ~uintptr_t(kHugePageBytes - 1);
    const uintptr_t end = (uintptr_t(p) + bytes) & ~uintptr_t(kHugePageBytes - 1);
    if (end > begin) (void)madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);
#else
    (void)p;
    (void)bytes;
#endif
}

/// An allocator whose blocks of a huge page or more are huge-page aligned and advised.
template <typename T>
struct HugePageAllocator {
    using value_type = T;
    HugePageAllocator() = default;
    template <typename U>
    HugePageAllocator(const HugePageAllocator<U>&) {}  // NOLINT: rebinding, as std::allocator
    T* allocate(size_t n) {
        const size_t bytes = n * sizeof(T);
        if (bytes < kHugePageBytes) return static_cast<T*>(::operator new(bytes));
        void* p = ::operator new(bytes, std::align_val_t(kHugePageBytes));
        adviseHugePages(p, bytes);
        return static_cast<T*>(p);
    }
    void deallocate(T* p, size_t n) {
        if (n * sizeof(T) < kHugePageBytes)
            ::operator delete(p);
        else
            ::operator delete(p, std::align_val_t(kHugePageBytes));
    }
    template <typename U>
    bool operator==(const HugePageAllocator<U>&) const {
        return true;
    }
};

/// A std::vector for the big pools.
template <typename T>
using PoolVector = std::vector<T, HugePageAllocator<T>>;

}  // namespace vct
