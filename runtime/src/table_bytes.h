// Byte helpers shared by the table section (bake_table.cpp) and the part table
// (bake_part_table.cpp): alignment, unaligned host-order reads and writes, CRC-32, a mapping.
#pragma once

#include <sys/mman.h>
#include <zlib.h>

#include <cstddef>
#include <cstdint>
#include <cstring>

namespace cagebake::detail {

inline std::uint64_t alignUp(std::uint64_t x, std::uint64_t a) { return (x + a - 1) / a * a; }

// memcpy, not a cast: the arrays lie at offsets the types' alignment need not divide.
template <class T>
void put(unsigned char* at, T v) {
  std::memcpy(at, &v, sizeof v);
}
template <class T>
T get(const unsigned char* at) {
  T v;
  std::memcpy(&v, at, sizeof v);
  return v;
}

// zlib's CRC-32 of n bytes (crc32_z: 64-bit lengths).
inline std::uint32_t crc32Of(const void* data, std::uint64_t n) {
  return std::uint32_t(::crc32_z(::crc32_z(0, nullptr, 0), static_cast<const unsigned char*>(data), std::size_t(n)));
}

// A read-only mmap, unmapped when it goes (base MAP_FAILED: nothing mapped).
struct Mapping {
  void* base = MAP_FAILED;
  std::size_t bytes = 0;
  Mapping() = default;
  Mapping(const Mapping&) = delete;
  Mapping& operator=(const Mapping&) = delete;
  ~Mapping() {
    if (base != MAP_FAILED) ::munmap(base, bytes);
  }
};

}  // namespace cagebake::detail
