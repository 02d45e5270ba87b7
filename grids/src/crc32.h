// CRC-32 (IEEE 802.3 polynomial, the one zlib and Python's zlib.crc32 use).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

namespace cagebake::detail {

class Crc32 {
 public:
  void update(const void* data, std::size_t n) {
    static const std::array<std::uint32_t, 256> table = makeTable();
    const auto* p = static_cast<const unsigned char*>(data);
    for (std::size_t i = 0; i < n; ++i) crc_ = table[(crc_ ^ p[i]) & 0xffu] ^ (crc_ >> 8);
  }
  std::uint32_t value() const { return crc_ ^ 0xffffffffu; }

 private:
  static std::array<std::uint32_t, 256> makeTable() {
    std::array<std::uint32_t, 256> t{};
    for (std::uint32_t i = 0; i < 256; ++i) {
      std::uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1u) ? 0xedb88320u ^ (c >> 1) : c >> 1;
      t[i] = c;
    }
    return t;
  }
  std::uint32_t crc_ = 0xffffffffu;
};

}  // namespace cagebake::detail
