#pragma once
// An allocator for the large scratch arrays of the CPU geometry code. Blocks of 1 MiB or more are
// mapped directly and marked for transparent huge pages (MADV_HUGEPAGE): on these virtual
// machines a first touch of a 4 KiB page costs microseconds, and a 1M-triangle basis touches a few
// hundred megabytes of fresh scratch memory, so huge pages cut its page faults 512-fold.

#include <sys/mman.h>

#include <cstddef>
#include <cstdint>
#include <new>
#include <utility>
#include <vector>

namespace dot3 {

template <typename T> struct HugeAllocator {
    using value_type = T;
    static constexpr std::size_t kHuge = std::size_t(2) << 20;
    /// Blocks from this size are mapped, in whole huge pages: a block of 1 to 2 MiB takes a huge
    /// page too (one fault instead of up to 512), and freed it leaves the process at once, where
    /// the C library's heap would keep it (its mmap threshold grows with each large block freed),
    /// so that a pass's scratch does not stay in the peak of the passes after it.
    static constexpr std::size_t kMapped = std::size_t(1) << 20;

    HugeAllocator() = default;
    template <typename U> HugeAllocator(const HugeAllocator<U> &) noexcept {}

    T *allocate(std::size_t n) {
        const std::size_t bytes = n * sizeof(T);
        if (bytes < kMapped) {
            return static_cast<T *>(::operator new(bytes));
        }
        const std::size_t rounded = (bytes + kHuge - 1) / kHuge * kHuge;
        // Map 2 MiB more than needed and trim, so the block starts on a huge-page boundary.
        void *p = mmap(nullptr, rounded + kHuge, PROT_READ | PROT_WRITE,
                       MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
        if (p == MAP_FAILED) {
            throw std::bad_alloc();
        }
        char *base = static_cast<char *>(p);
        const std::size_t misaligned = reinterpret_cast<std::uintptr_t>(base) & (kHuge - 1);
        char *aligned = misaligned == 0 ? base : base + (kHuge - misaligned);
        if (aligned > base) {
            munmap(base, std::size_t(aligned - base));
        }
        const std::size_t tail = std::size_t(base + rounded + kHuge - (aligned + rounded));
        if (tail > 0) {
            munmap(aligned + rounded, tail);
        }
        madvise(aligned, rounded, MADV_HUGEPAGE);
        return reinterpret_cast<T *>(aligned);
    }
    void deallocate(T *p, std::size_t n) noexcept {
        const std::size_t bytes = n * sizeof(T);
        if (bytes < kMapped) {
            ::operator delete(p);
        } else {
            munmap(p, (bytes + kHuge - 1) / kHuge * kHuge);
        }
    }
    template <typename U> bool operator==(const HugeAllocator<U> &) const noexcept { return true; }
};

/// A std::vector whose large buffers get transparent huge pages.
template <typename T> using HugeVector = std::vector<T, HugeAllocator<T>>;

/// HugeAllocator whose resize() leaves new elements default-initialized, i.e. unwritten for
/// plain numbers: for scratch every element of which is written before it is read, so the
/// memory is touched once (by its writer) instead of zeroed first.
template <typename T> struct HugeUninitializedAllocator : HugeAllocator<T> {
    HugeUninitializedAllocator() = default;
    template <typename U>
    HugeUninitializedAllocator(const HugeUninitializedAllocator<U> &) noexcept {}
    template <typename U> void construct(U *p) noexcept(noexcept(U())) {
        ::new (static_cast<void *>(p)) U;
    }
    template <typename U, typename... Args> void construct(U *p, Args &&...args) {
        ::new (static_cast<void *>(p)) U(std::forward<Args>(args)...);
    }
    template <typename U> bool operator==(const HugeUninitializedAllocator<U> &) const noexcept {
        return true;
    }
};

/// A HugeVector whose elements start unwritten (see HugeUninitializedAllocator).
template <typename T> using ScratchVector = std::vector<T, HugeUninitializedAllocator<T>>;

} // namespace dot3
