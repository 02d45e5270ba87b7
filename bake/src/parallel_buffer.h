// Buffer<T>: a std::vector whose resize() leaves trivial elements unwritten, so that big solver
// buffers can be zero-filled by all worker threads (parallelAssign). The first write to fresh memory
// costs a page fault per 4 KiB page, which dominates filling it: on the 2-core VM used for the
// measurements, first touch of 2 GiB took 0.7-2.7 s on one thread and 0.4-0.5 s on two, and a
// WireSphere bake at 160 spent 3.7 s of its 12.8 s allocating the solve's buffers serially
// (std::vector<T>(n) value-initialises on the calling thread).
#pragma once

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cstddef>
#include <memory>
#include <new>
#include <type_traits>
#include <utility>
#include <vector>

namespace cagebake::detail {

template <class T>
struct DefaultInitAllocator {
  using value_type = T;
  DefaultInitAllocator() = default;
  template <class U>
  DefaultInitAllocator(const DefaultInitAllocator<U>&) noexcept {}
  T* allocate(std::size_t n) { return std::allocator<T>{}.allocate(n); }
  void deallocate(T* p, std::size_t n) noexcept { std::allocator<T>{}.deallocate(p, n); }
  // Default-initialisation: nothing is written for trivial types.
  template <class U>
  void construct(U* p) noexcept(std::is_nothrow_default_constructible_v<U>) {
    ::new (static_cast<void*>(p)) U;
  }
  template <class U, class... Args>
  void construct(U* p, Args&&... args) {
    ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
  }
  friend bool operator==(const DefaultInitAllocator&, const DefaultInitAllocator&) { return true; }
  friend bool operator!=(const DefaultInitAllocator&, const DefaultInitAllocator&) { return false; }
};

template <class T>
using Buffer = std::vector<T, DefaultInitAllocator<T>>;

// data[0, n) = value in parallel chunks of `chunk` elements (serially up to one chunk).
template <class T>
void parallelFill(T* data, std::size_t n, T value, std::size_t chunk = std::size_t(1) << 16) {
  if (n <= chunk) {
    std::fill(data, data + n, value);
    return;
  }
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, chunk),
                    [&](const tbb::blocked_range<std::size_t>& r) { std::fill(data + r.begin(), data + r.end(), value); });
}

// v = n copies of value, written in parallel chunks (each page first touched by one thread).
template <class T>
void parallelAssign(Buffer<T>& v, std::size_t n, T value) {
  static_assert(std::is_trivially_copyable_v<T>, "parallelAssign is for flat numeric buffers");
  v.clear();
  v.resize(n);
  parallelFill(v.data(), n, value);
}

}  // namespace cagebake::detail
