// Large buffers backed by transparent huge pages where the kernel allows it (Linux
// MADV_HUGEPAGE; elsewhere a plain hint that does nothing).
//
// Why: opening a bake fills tens of MB of fresh memory, and each first touch of a 4 KiB page
// is a page fault. Measured on this project's 2-core VM: 64 MiB of fresh 4 KiB pages 0.21 s to
// fault in, 0.005 s as 2 MiB pages. The contents and the results do not depend on it.
#pragma once

#include <sys/mman.h>

#include <cstddef>
#include <cstdint>
#include <new>
#include <vector>

namespace cagebake::detail {

constexpr std::size_t kHugePageBytes = std::size_t(2) << 20;

// Asks for huge pages over the 2 MiB-aligned part of [p, p + bytes) (not yet touched).
inline void adviseHugePages(void* p, std::size_t bytes) {
#ifdef MADV_HUGEPAGE
  const auto begin = (reinterpret_cast<std::uintptr_t>(p) + kHugePageBytes - 1) & ~(kHugePageBytes - 1);
  const auto end = (reinterpret_cast<std::uintptr_t>(p) + bytes) & ~(kHugePageBytes - 1);
  if (end > begin) ::madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);
#else
  (void)p;
  (void)bytes;
#endif
}

// v = n copies of value, its storage advised for huge pages before it is first touched.
template <class T>
void assignOnHugePages(std::vector<T>& v, std::size_t n, const T& value) {
  std::vector<T>().swap(v);
  v.reserve(n);
  adviseHugePages(v.data(), n * sizeof(T));
  v.assign(n, value);
}

// A bump allocator of floats over anonymous mappings of at least kChunk bytes, advised for huge
// pages. Memory is returned all at once by the destructor. Not thread-safe: one per thread.
class HugePageArena {
 public:
  static constexpr std::size_t kChunk = std::size_t(16) << 20;

  HugePageArena() = default;
  HugePageArena(const HugePageArena&) = delete;
  HugePageArena& operator=(const HugePageArena&) = delete;
  HugePageArena(HugePageArena&& o) noexcept : chunks_(std::move(o.chunks_)), next_(o.next_), left_(o.left_) { o.left_ = 0; }
  ~HugePageArena() {
    for (const Chunk& c : chunks_) ::munmap(c.base, c.bytes);
  }

  // Room for n floats (uninitialised; 64-byte aligned). Throws std::bad_alloc.
  float* allocate(std::size_t n) {
    const std::size_t bytes = (n * sizeof(float) + 63) & ~std::size_t(63);
    if (bytes > left_) {
      // One huge page of slack so that the advised range can start on a 2 MiB boundary.
      const std::size_t size = (bytes > kChunk ? bytes : kChunk) + kHugePageBytes;
      void* base = ::mmap(nullptr, size, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
      if (base == MAP_FAILED) throw std::bad_alloc();
      chunks_.push_back({base, size});
      const auto aligned = (reinterpret_cast<std::uintptr_t>(base) + kHugePageBytes - 1) & ~(kHugePageBytes - 1);
      next_ = reinterpret_cast<char*>(aligned);
      left_ = size - (aligned - reinterpret_cast<std::uintptr_t>(base));
      adviseHugePages(next_, left_);
    }
    float* out = reinterpret_cast<float*>(next_);
    next_ += bytes;
    left_ -= bytes;
    return out;
  }

 private:
  struct Chunk {
    void* base;
    std::size_t bytes;
  };
  std::vector<Chunk> chunks_;
  char* next_ = nullptr;
  std::size_t left_ = 0;
};

}  // namespace cagebake::detail
