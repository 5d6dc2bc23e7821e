#pragma once
// Structure-of-arrays storage: every per-grain or per-pair quantity lives in its own contiguous,
// 64-byte aligned array, so a kernel streams exactly the fields it reads and SIMD loads never split
// a cache line.
#include <atomic>
#include <cstddef>
#include <cstdint>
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
  /// the TLB holds, and the pair pass reads the grain view at random. Each such array starts at its
  /// own offset into its first page (a multiple of 33 cache lines, cycling over 64): arrays that
  /// all started on a 2 MB boundary would put element g of every stream a pass reads into the
  /// same L1 and L2 set, more streams than the sets have ways.
  static constexpr std::size_t kHugePage = std::size_t{2} << 20;
  static constexpr std::size_t kHugeFrom = std::size_t{256} << 10;
  static constexpr std::size_t kStagger = std::size_t{33} * 64;
  static bool on_huge_pages(std::size_t n) { return n * sizeof(T) >= kHugeFrom; }
  static std::size_t next_offset() {
    static std::atomic<std::size_t> count{0};
    return count.fetch_add(1, std::memory_order_relaxed) % 64 * kStagger;
  }
  T* allocate(std::size_t n) {
    if (on_huge_pages(n)) {
      const std::size_t offset = next_offset();
      const std::size_t bytes = (offset + n * sizeof(T) + kHugePage - 1) / kHugePage * kHugePage;
      char* base = static_cast<char*>(::operator new (bytes, std::align_val_t{kHugePage}));
#if defined(__linux__) && defined(MADV_HUGEPAGE)
      madvise(base, bytes, MADV_HUGEPAGE);  // advice only: failure changes nothing
#endif
      return reinterpret_cast<T*>(base + offset);
    }
    return static_cast<T*>(::operator new (n * sizeof(T), std::align_val_t{Alignment}));
  }
  void deallocate(T* p, std::size_t n) noexcept {
    if (on_huge_pages(n)) {
      // The offset is below one page, so the page start is the allocation.
      const auto at = reinterpret_cast<std::uintptr_t>(p);
      // The page start from the address bits: the allocation is the page.
      ::operator delete (
          reinterpret_cast<void*>(at & ~(kHugePage - 1)),  // NOLINT(performance-no-int-to-ptr)
          std::align_val_t{kHugePage});
      return;
    }
    ::operator delete (p, std::align_val_t{Alignment});
  }
  template <class U>
  bool operator==(const AlignedAllocator<U, Alignment>&) const noexcept {
    return true;
  }
};

template <class T>
using AlignedVector = std::vector<T, AlignedAllocator<T>>;

}  // namespace shearcell
