// CRC-32 (IEEE 802.3 polynomial, reflected, initial and final XOR 0xffffffff: the one zlib and
// Python's zlib.crc32 compute). zlib's crc32() is bitwise the same function, several times
// faster than a byte-at-a-time table, so files written with either check with either.
#pragma once

#include <zlib.h>

#include <cstddef>
#include <cstdint>
#include <limits>

namespace cagebake::detail {

class Crc32 {
 public:
  void update(const void* data, std::size_t n) {
    const auto* p = static_cast<const Bytef*>(data);
    while (n > 0) {  // zlib takes a uInt length
      const uInt chunk = n > std::numeric_limits<uInt>::max() ? std::numeric_limits<uInt>::max() : uInt(n);
      crc_ = ::crc32(crc_, p, chunk);
      p += chunk;
      n -= chunk;
    }
  }
  std::uint32_t value() const { return std::uint32_t(crc_); }

 private:
  uLong crc_ = ::crc32(0L, Z_NULL, 0);
};

}  // namespace cagebake::detail
