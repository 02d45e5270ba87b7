// Large buffers backed by transparent huge pages where the kernel allows it (Linux
// MADV_HUGEPAGE; elsewhere a plain hint that does nothing). Internal to cagebake's libraries
// (namespace detail); installed only because their inline code uses it.
//
// Why: binding, opening a bake and closed-form binds fill tens of MB of fresh memory, and each
// first touch of a 4 KiB page is a page fault. Measured on this project's 2-core VM
// (tests/bench/page_touch.cpp): 64 MiB of fresh 4 KiB pages 0.18-0.21 s to fault in, as
// 2 MiB pages 0.004-0.006 s. The contents and the results never depend on it.
#pragma once

#include <sys/mman.h>

#include <cstddef>
#include <cstdint>
#include <limits>
#include <new>
#include <utility>
#include <vector>

namespace cagebake::detail {

constexpr std::size_t kHugePageBytes = std::size_t(2) << 20;

// Asks for huge pages over the 2 MiB-aligned part of [p, p + bytes) (not yet touched).
inline void adviseHugePages(void* p, std::size_t bytes) {
#ifdef MADV_HUGEPAGE
  const auto begin = (reinterpret_cast<std::uintptr_t>(p) + kHugePageBytes - 1) & ~(kHugePageBytes - 1);
  const auto end = (reinterpret_cast<std::uintptr_t>(p) + bytes) & ~(kHugePageBytes - 1);
  if (p && end > begin) ::madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);
#else
  (void)p;
  (void)bytes;
#endif
}

// v = n copies of value, its storage advised for huge pages before it is first touched.
template <class T, class A>
void assignOnHugePages(std::vector<T, A>& v, std::size_t n, const T& value) {
  std::vector<T, A>().swap(v);
  v.reserve(n);
  adviseHugePages(v.data(), n * sizeof(T));
  v.assign(n, value);
}

// Reserves room for n elements of v (empty or not), advised for huge pages when it reallocates.
template <class T, class A>
void reserveOnHugePages(std::vector<T, A>& v, std::size_t n) {
  if (n <= v.capacity()) return;
  std::vector<T, A> fresh;
  fresh.reserve(n);
  adviseHugePages(fresh.data(), n * sizeof(T));
  fresh.insert(fresh.end(), v.begin(), v.end());
  v.swap(fresh);
}

// A std::allocator replacement for large arrays of trivial types whose elements need not be
// written before use: storage is a fresh anonymous mapping (zero-filled by the kernel, advised
// for huge pages), and value-less construction (`resize(n)`) leaves it untouched, so a 63 MB
// table costs no one-thread zeroing pass and its pages are first touched by the threads that
// fill it. `resize(n)` therefore gives zeros for new elements obtained from fresh storage
// (every growth of a vector reallocates and copies the old elements; new ones are fresh), and
// `assign`, `insert` and `resize(n, value)` write as usual. Throws std::bad_alloc.
template <class T>
struct ZeroPageAllocator {
  using value_type = T;
  ZeroPageAllocator() = default;
  template <class U>
  ZeroPageAllocator(const ZeroPageAllocator<U>&) noexcept {}

  T* allocate(std::size_t n) {
    if (n > std::numeric_limits<std::size_t>::max() / sizeof(T)) throw std::bad_alloc();
    const std::size_t bytes = n * sizeof(T) + kHugePageBytes;  // slack for a 2 MiB-aligned start
    void* base = ::mmap(nullptr, bytes, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (base == MAP_FAILED) throw std::bad_alloc();
    // Start at the first 2 MiB boundary after the mapping's start; the offset is stored just
    // before the array so that deallocate finds the mapping.
    // (base is page-aligned, so the boundary is at least 4 KiB in.)
    const auto at = (reinterpret_cast<std::uintptr_t>(base) + kHugePageBytes) & ~(kHugePageBytes - 1);
    reinterpret_cast<std::size_t*>(at)[-1] = at - reinterpret_cast<std::uintptr_t>(base);
    adviseHugePages(reinterpret_cast<void*>(at), n * sizeof(T));
    return reinterpret_cast<T*>(at);
  }
  void deallocate(T* p, std::size_t n) noexcept {
    const std::size_t offset = reinterpret_cast<std::size_t*>(p)[-1];
    ::munmap(reinterpret_cast<char*>(p) - offset, n * sizeof(T) + kHugePageBytes);
  }
  // Default-initialisation (no write) instead of value-initialisation; other forms as usual.
  template <class U>
  void construct(U* p) noexcept {
    ::new (static_cast<void*>(p)) U;
  }
  template <class U, class... Args>
  void construct(U* p, Args&&... args) {
    ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
  }
  friend bool operator==(const ZeroPageAllocator&, const ZeroPageAllocator&) { return true; }
  friend bool operator!=(const ZeroPageAllocator&, const ZeroPageAllocator&) { return false; }
};

// A bump allocator over anonymous mappings of at least kChunk bytes, advised for huge pages.
// Memory is returned all at once by the destructor. Not thread-safe: one per thread.
class HugePageArena {
 public:
  static constexpr std::size_t kChunk = std::size_t(16) << 20;

  HugePageArena() = default;
  HugePageArena(const HugePageArena&) = delete;
  HugePageArena& operator=(const HugePageArena&) = delete;
  HugePageArena(HugePageArena&& o) noexcept
      : chunks_(std::move(o.chunks_)), next_(o.next_), last_(o.last_), left_(o.left_) {
    o.left_ = 0;
    o.last_ = nullptr;
  }
  ~HugePageArena() {
    for (const Chunk& c : chunks_) ::munmap(c.base, c.bytes);
  }

  // Room for n floats (uninitialised; 64-byte aligned). Throws std::bad_alloc.
  float* allocate(std::size_t n) { return allocateArray<float>(n); }

  // Room for n objects of a trivial type T (uninitialised; 64-byte aligned). Throws std::bad_alloc.
  template <class T>
  T* allocateArray(std::size_t n) {
    static_assert(alignof(T) <= 64, "arena blocks are 64-byte aligned");
    const std::size_t bytes = (n * sizeof(T) + 63) & ~std::size_t(63);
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
    T* out = reinterpret_cast<T*>(next_);
    next_ += bytes;
    left_ -= bytes;
    last_ = reinterpret_cast<char*>(out);
    return out;
  }

  // Shrinks the most recent allocation, at p, to its first n objects: the rest is reused by the
  // next allocation (so a worst-case sized block costs only what it used).
  template <class T>
  void shrinkLast(T* p, std::size_t n) {
    if (reinterpret_cast<char*>(p) != last_) return;
    char* end = last_ + ((n * sizeof(T) + 63) & ~std::size_t(63));
    if (end < next_) {
      left_ += std::size_t(next_ - end);
      next_ = end;
    }
  }

 private:
  struct Chunk {
    void* base;
    std::size_t bytes;
  };
  std::vector<Chunk> chunks_;
  char* next_ = nullptr;
  char* last_ = nullptr;
  std::size_t left_ = 0;
};

}  // namespace cagebake::detail
