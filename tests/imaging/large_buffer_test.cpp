// The huge-page arena behind Image::pixels (large_buffer.hpp): blocks are
// distinct, aligned and keep their contents through interleaved allocations
// and frees, and the arena gives its memory back when the blocks are gone.
// (The arena is what the test of large_allocate checks; PixelBuffer uses it
// for its large blocks, operator new under AddressSanitizer.)
#include <gtest/gtest.h>

#include <cstdint>
#include <fstream>
#include <memory>
#include <vector>

#include "selfcharge/imaging/large_buffer.hpp"

using namespace selfcharge::imaging;

namespace {
// Virtual size of this process in pages (/proc/self/statm, first field).
long vm_pages() {
  std::ifstream in("/proc/self/statm");
  long v = 0;
  in >> v;
  return v;
}
}  // namespace

TEST(LargeBuffer, BlocksKeepTheirContents) {
  const std::size_t n = 640 * 480;  // one 640x480 float superposition, 1.2 MB
  std::vector<std::unique_ptr<PixelBuffer>> bufs;
  auto fill = [&](PixelBuffer& b, std::size_t id) {
    b.resize(n + id % 7);  // sizes that are not multiples of the alignment
    for (std::size_t i = 0; i < b.size(); i += 1013) b[i] = static_cast<float>(id * 100000 + i);
    b.back() = static_cast<float>(id);
  };
  auto check = [&](const PixelBuffer& b, std::size_t id) {
    ASSERT_EQ(b.size(), n + id % 7);
    EXPECT_EQ(reinterpret_cast<std::uintptr_t>(b.data()) % 64, 0u);
    for (std::size_t i = 0; i < b.size(); i += 1013) ASSERT_EQ(b[i], static_cast<float>(id * 100000 + i));
    EXPECT_EQ(b.back(), static_cast<float>(id));
  };
  for (std::size_t id = 0; id < 120; ++id) {  // ~145 MB: several 32 MB chunks
    bufs.push_back(std::make_unique<PixelBuffer>());
    fill(*bufs.back(), id);
  }
  for (std::size_t id = 1; id < bufs.size(); id += 2) bufs[id].reset();
  for (std::size_t id = 1; id < bufs.size(); id += 2) {
    bufs[id] = std::make_unique<PixelBuffer>();
    fill(*bufs[id], id + 1000);
  }
  for (std::size_t id = 0; id < bufs.size(); ++id) check(*bufs[id], id % 2 ? id + 1000 : id);
  // Blocks do not overlap.
  for (std::size_t a = 0; a < bufs.size(); ++a)
    for (std::size_t b = a + 1; b < bufs.size(); ++b) {
      const float *a0 = bufs[a]->data(), *a1 = a0 + bufs[a]->size();
      const float *b0 = bufs[b]->data(), *b1 = b0 + bufs[b]->size();
      ASSERT_TRUE(a1 <= b0 || b1 <= a0) << a << " overlaps " << b;
    }
  // Small vectors (and copies) work as with std::allocator.
  PixelBuffer small(10, 1.5f), copy = *bufs[0];
  EXPECT_EQ(small[9], 1.5f);
  check(copy, 0);
}

// The arena itself (what PixelBuffer's large blocks come from, except under
// AddressSanitizer): aligned, disjoint blocks, and its chunks unmapped again
// once their blocks are freed (a leak would keep ~145 MB mapped).
TEST(LargeBuffer, TheArenaUnmapsItsChunksWhenTheirBlocksAreFreed) {
  const long before = vm_pages();
  const std::size_t bytes = 640 * 480 * sizeof(float);
  std::vector<void*> blocks;
  for (int i = 0; i < 120; ++i) {
    void* p = detail::large_allocate(bytes + static_cast<std::size_t>(i % 7));
    ASSERT_EQ(reinterpret_cast<std::uintptr_t>(p) % 64, 0u);
    static_cast<unsigned char*>(p)[0] = static_cast<unsigned char>(i);
    static_cast<unsigned char*>(p)[bytes - 1] = static_cast<unsigned char>(i + 1);
    blocks.push_back(p);
  }
  for (std::size_t i = 0; i < blocks.size(); ++i) {
    ASSERT_EQ(static_cast<unsigned char*>(blocks[i])[0], static_cast<unsigned char>(i));
    ASSERT_EQ(static_cast<unsigned char*>(blocks[i])[bytes - 1], static_cast<unsigned char>(i + 1));
  }
  EXPECT_GT(vm_pages() - before, (100L << 20) / 4096);
  for (std::size_t i = 0; i < blocks.size(); ++i) detail::large_deallocate(blocks[i], bytes + i % 7);
  EXPECT_LT(vm_pages() - before, (16L << 20) / 4096);
}
