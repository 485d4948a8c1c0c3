// The huge-page arena of large_buffer.hpp.
#include "selfcharge/imaging/large_buffer.hpp"

#include <sys/mman.h>

#include <algorithm>
#include <cstdint>
#include <mutex>

namespace selfcharge::imaging::detail {

namespace {

constexpr std::size_t kHuge = std::size_t{2} << 20;   // x86-64 transparent huge page
constexpr std::size_t kChunk = std::size_t{32} << 20;  // arena chunk
constexpr std::size_t kAlign = 64;                     // of every block (cache line, AVX-512)

std::size_t round_up(std::size_t v, std::size_t a) { return (v + a - 1) / a * a; }

struct Chunk {
  char* base = nullptr;
  std::size_t size = 0, used = 0, live = 0;
};

class Arena {
 public:
  void* allocate(std::size_t bytes) {
    bytes = round_up(bytes, kAlign);
    std::lock_guard<std::mutex> l(m_);
    if (chunks_.empty() || chunks_.back().used + bytes > chunks_.back().size) {
      Chunk c;
      c.size = std::max(kChunk, round_up(bytes, kHuge));
      c.base = map(c.size);
      chunks_.push_back(c);
    }
    Chunk& c = chunks_.back();
    void* p = c.base + c.used;
    c.used += bytes;
    ++c.live;
    return p;
  }

  void deallocate(void* p) noexcept {
    std::lock_guard<std::mutex> l(m_);
    const auto q = static_cast<char*>(p);
    for (auto it = chunks_.begin(); it != chunks_.end(); ++it) {
      if (q < it->base || q >= it->base + it->size) continue;
      if (--it->live == 0) {
        munmap(it->base, it->size);
        chunks_.erase(it);
      }
      return;
    }
  }

 private:
  // `size` bytes, 2 MB aligned (so every 2 MB of it can be a huge page).
  static char* map(std::size_t size) {
    const std::size_t len = size + kHuge;
    void* r = mmap(nullptr, len, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (r == MAP_FAILED) throw std::bad_alloc();
    auto* raw = static_cast<char*>(r);
    auto* base = reinterpret_cast<char*>(round_up(reinterpret_cast<std::uintptr_t>(raw), kHuge));
    if (base > raw) munmap(raw, static_cast<std::size_t>(base - raw));
    if (base + size < raw + len) munmap(base + size, static_cast<std::size_t>(raw + len - (base + size)));
#ifdef MADV_HUGEPAGE
    madvise(base, size, MADV_HUGEPAGE);  // a hint: without it (or THP off), 4 KB pages
#endif
    return base;
  }

  std::mutex m_;
  std::vector<Chunk> chunks_;
};

Arena& arena() {
  static Arena* a = new Arena;  // never destroyed: blocks may be freed during exit
  return *a;
}

}  // namespace

void* large_allocate(std::size_t bytes) { return arena().allocate(bytes); }
void large_deallocate(void* p, std::size_t) noexcept { arena().deallocate(p); }

}  // namespace selfcharge::imaging::detail
