// The table section of a bake (docs/formats.md "Table section"): the arrays of BakeSamples that
// cost most to rebuild from the OpenVDB grids (the weights of every valued sample, rows x V
// floats), stored raw after the last grid and checked by CRC-32 blocks, so that opening the
// bake maps them instead of decoding 118 grids (the Ogre at 128) into fresh memory.
// Internal to cagebake_runtime (harmonic_bake_file.cpp builds the rest of the table around it).
#pragma once

#include <cstdint>
#include <iosfwd>
#include <algorithm>
#include <memory>
#include <ostream>
#include <string>
#include <vector>

#include <zlib.h>

#include "cagebake/grids/bake_file_vdb.h"
#include "cagebake/runtime/harmonic_bake_file.h"

namespace cagebake::detail {

constexpr std::uint64_t kTableChunkBytes = 1 << 20;  // one CRC-32 per MiB: checked in parallel

// Writes the section's bytes, keeping the CRC-32 of every kTableChunkBytes chunk.
class ChunkedWriter {
 public:
  explicit ChunkedWriter(std::ostream& os) : os_(os) {}
  void write(const void* data, std::uint64_t n) {
    const auto* p = static_cast<const unsigned char*>(data);
    while (n > 0) {
      const std::uint64_t take = std::min(n, kTableChunkBytes - used_);
      crc_ = ::crc32_z(crc_, p, std::size_t(take));
      os_.write(reinterpret_cast<const char*>(p), std::streamsize(take));
      p += take;
      n -= take;
      at_ += take;
      if ((used_ += take) == kTableChunkBytes) endChunk();
    }
  }
  void zeros(std::uint64_t n) {
    static const unsigned char z[4096] = {};
    while (n > 0) {
      const std::uint64_t take = std::min<std::uint64_t>(n, sizeof z);
      write(z, take);
      n -= take;
    }
  }
  void padTo(std::uint64_t offset) { zeros(offset - at_); }
  std::vector<std::uint32_t> finish() {
    if (used_ > 0) endChunk();
    return std::move(crcs_);
  }
  std::uint64_t at() const { return at_; }

 private:
  void endChunk() {
    crcs_.push_back(std::uint32_t(crc_));
    crc_ = ::crc32_z(0, nullptr, 0);
    used_ = 0;
  }
  std::ostream& os_;
  std::uint64_t at_ = 0, used_ = 0;
  uLong crc_ = ::crc32_z(0, nullptr, 0);
  std::vector<std::uint32_t> crcs_;
};


// What a table section holds. Pointers into the mapping (valid while `mapping` lives).
struct BakeTableSection {
  std::shared_ptr<const void> mapping;
  std::uint64_t vertexCount = 0, rows = 0, slots = 0;
  std::uint64_t weightVoxels = 0;    // active voxels of the weight grids (BakeFileStats)
  float outsideSdf = 0.0f;           // cage.sdf's background
  double maxSampleUnityError = 0.0;  // BakeFileStats::maxSampleUnityError of the grids' table
  const float* weights = nullptr;          // rows x V (BakeSamples::rowWeights)
  const std::int64_t* rowSample = nullptr;  // rows (BakeSamples::rowSample)
  const std::int64_t* slotBlock = nullptr;  // slots: the dense block index of each slot, increasing
  const float* slotSdf = nullptr;           // slots x 512 (BakeSamples::slotSdf)
};

// Writes the section for table `s` (built from the grids being written) at the stream's next
// 4096-byte boundary (zero padding before it). Throws std::bad_alloc; stream errors are left in
// the stream's state (the caller checks it).
void writeBakeTableSection(std::ostream& os, const BakeSamples& s, std::uint64_t weightVoxels,
                           double maxSampleUnityError);

// Maps and checks the section of `path` (whose grid table is `index`): footer, header sizes
// against the file and against the metadata's vertex count, every block's CRC-32 (in
// parallel). The contents' consistency (sorted rows, slots) is the caller's. Throws
// Error(DataError, path, ...) for a missing, truncated or damaged section, Error(NoInput) when
// the file cannot be read; *checksumSeconds gets the CRC time summed over threads.
BakeTableSection readBakeTableSection(const std::string& path, const BakeFileIndex& index, double* checksumSeconds);

// Only the footer (what `cagebake info` checks: a file cut short or extended is refused without
// reading the section). Throws as readBakeTableSection does for the footer.
void checkBakeTableFooter(const std::string& path, const BakeFileIndex& index);

}  // namespace cagebake::detail
