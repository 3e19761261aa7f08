// Large flat arrays backed by transparent huge pages. On the virtual machines this project runs
// on, first touching memory in 4 KB pages costs longer than writing it, and the octree's pools are
// hundreds of MB; 2 MB pages cut the page faults 512-fold.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <new>
#include <type_traits>
#include <utility>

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

/// A fixed-size array of trivially copyable T for the big pools, zero-filled without being
/// written: the memory comes from calloc, which takes a big block as freshly mapped pages that the
/// kernel zeroes on first touch (and clears a small one itself) — so the first touch (the page faults, the
/// dominant cost of a big pool: see above) happens in the parallel passes that first write the values, not in
/// one thread writing zeros over all of it beforehand. Blocks of a huge page or more are advised to huge
/// pages. Zero bits must be T's zero value (floats, halves, indices). No resizing: a pool of another size is
/// a new PoolArray.
template <typename T>
class PoolArray {
    static_assert(std::is_trivially_copyable_v<T>);

  public:
    using value_type = T;
    using iterator = T*;
    using const_iterator = const T*;

    PoolArray() = default;
    explicit PoolArray(size_t n) : data_(allocate(n)), size_(n) {}
    PoolArray(const PoolArray& other) : data_(allocate(other.size_)), size_(other.size_) {
        if (size_) std::memcpy(data_, other.data_, size_ * sizeof(T));
    }
    PoolArray(PoolArray&& other) noexcept : data_(other.data_), size_(other.size_) {
        other.data_ = nullptr;
        other.size_ = 0;
    }
    PoolArray& operator=(PoolArray other) noexcept {
        std::swap(data_, other.data_);
        std::swap(size_, other.size_);
        return *this;
    }
    ~PoolArray() { std::free(data_); }

    size_t size() const { return size_; }
    bool empty() const { return size_ == 0; }
    T* data() { return data_; }
    const T* data() const { return data_; }
    T& operator[](size_t i) { return data_[i]; }
    const T& operator[](size_t i) const { return data_[i]; }
    T* begin() { return data_; }
    T* end() { return data_ + size_; }
    const T* begin() const { return data_; }
    const T* end() const { return data_ + size_; }

    friend bool operator==(const PoolArray& a, const PoolArray& b) {
        return a.size_ == b.size_ && std::equal(a.begin(), a.end(), b.begin());
    }

  private:
    static T* allocate(size_t n) {
        if (n == 0) return nullptr;
        void* p = std::calloc(n, sizeof(T));
        if (!p) throw std::bad_alloc();
        adviseHugePages(p, n * sizeof(T));
        return static_cast<T*>(p);
    }

    T* data_ = nullptr;
    size_t size_ = 0;
};

}  // namespace vct
