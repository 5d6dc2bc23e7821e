#pragma once
// Structure-of-arrays storage: every per-grain or per-pair quantity lives in its own contiguous,
// 64-byte aligned array, so a kernel streams exactly the fields it reads and SIMD loads never split
// a cache line.
#include <cstddef>
#include <new>
#include <vector>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace shearcell {

template <class T, std::size_t Alignment = 64>
struct AlignedAllocator {
  using value_type = T;
  template <class U>
  struct rebind {
    using other = AlignedAllocator<U, Alignment>;
  };
  AlignedAllocator() noexcept = default;
  template <class U>
  AlignedAllocator(const AlignedAllocator<U, Alignment>&) noexcept {}
  /// Arrays from kHugeFrom bytes on are placed on whole 2 MB pages and offered to the kernel's
  /// transparent huge pages: from N of a few 10,000 the step's arrays span more 4 kB pages than
  /// the TLB holds, and the pair pass reads the grain view at random (measured at N = 58,000: 1-5 %
  /// off the step). At most 2 MB of padding per array, on arrays of a quarter of that or more.
  static constexpr std::size_t kHugePage = std::size_t{2} << 20;
  static constexpr std::size_t kHugeFrom = std::size_t{256} << 10;
  static bool on_huge_pages(std::size_t n) { return n * sizeof(T) >= kHugeFrom; }
  static std::size_t huge_bytes(std::size_t n) {
    return (n * sizeof(T) + kHugePage - 1) / kHugePage * kHugePage;
  }
  T* allocate(std::size_t n) {
    if (on_huge_pages(n)) {
      void* p = ::operator new(huge_bytes(n), std::align_val_t{kHugePage});
#if defined(__linux__) && defined(MADV_HUGEPAGE)
      madvise(p, huge_bytes(n), MADV_HUGEPAGE);  // advice only: failure changes nothing
#endif
      return static_cast<T*>(p);
    }
    return static_cast<T*>(::operator new(n * sizeof(T), std::align_val_t{Alignment}));
  }
  void deallocate(T* p, std::size_t n) noexcept {
    ::operator delete(p, std::align_val_t{on_huge_pages(n) ? kHugePage : Alignment});
  }
  template <class U>
  bool operator==(const AlignedAllocator<U, Alignment>&) const noexcept {
    return true;
  }
};

template <class T>
using AlignedVector = std::vector<T, AlignedAllocator<T>>;

}  // namespace shearcell
