#pragma once
// Storage of superposition images and cubes: an allocator whose large blocks
// (>= 512 KB) come from an arena of transparent huge pages.
//
// Why: every superposition is a fresh 1.2 MB image (640x480 float) and
// analyze wrote a 61 MB cube of them; first touches of fresh 4 KB pages
// cost ~10 us each on the machine measured (a paravirtualised kernel: 61 MB
// took 0.17 s of page faults, 6-60 ms as 2 MB pages; docs/analyze_speed.md),
// ~0.3 s of analyze's CPU in all. Large blocks are carved in
// order from 2 MB-aligned 32 MB chunks marked MADV_HUGEPAGE; a chunk is
// returned to the system when its last block is freed (freed blocks are not
// reused before that: images of a run are freed together). Where huge pages
// are not available this is plain anonymous memory.
#include <cstddef>
#include <new>
#include <vector>

namespace selfcharge::imaging {

namespace detail {
void* large_allocate(std::size_t bytes);
void large_deallocate(void* p, std::size_t bytes) noexcept;
// Under AddressSanitizer every block comes from operator new, so that reads
// and writes past an image are still caught.
#if defined(__SANITIZE_ADDRESS__)
inline constexpr std::size_t kLargeBlockBytes = static_cast<std::size_t>(-1);
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
inline constexpr std::size_t kLargeBlockBytes = static_cast<std::size_t>(-1);
#else
inline constexpr std::size_t kLargeBlockBytes = 512 * 1024;
#endif
#else
inline constexpr std::size_t kLargeBlockBytes = 512 * 1024;
#endif
}  // namespace detail

template <class T>
struct LargeBufferAllocator {
  using value_type = T;
  LargeBufferAllocator() = default;
  template <class U>
  LargeBufferAllocator(const LargeBufferAllocator<U>&) noexcept {}
  T* allocate(std::size_t n) {
    if (n > static_cast<std::size_t>(-1) / sizeof(T)) throw std::bad_array_new_length();
    const std::size_t bytes = n * sizeof(T);
    if (bytes < detail::kLargeBlockBytes) return std::allocator<T>().allocate(n);
    return static_cast<T*>(detail::large_allocate(bytes));
  }
  void deallocate(T* p, std::size_t n) noexcept {
    const std::size_t bytes = n * sizeof(T);
    if (bytes < detail::kLargeBlockBytes)
      std::allocator<T>().deallocate(p, n);
    else
      detail::large_deallocate(p, bytes);
  }
  template <class U>
  bool operator==(const LargeBufferAllocator<U>&) const noexcept {
    return true;
  }
};

// Pixel storage of an Image (and of analyze's cube).
using PixelBuffer = std::vector<float, LargeBufferAllocator<float>>;

}  // namespace selfcharge::imaging
