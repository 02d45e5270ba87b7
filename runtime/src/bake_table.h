// The table section of a bake (docs/formats.md "Table section"): the arrays of BakeSamples that
// cost most to rebuild from the OpenVDB grids (the weights of every valued sample, rows x V
// floats), stored raw after the last grid and checked by CRC-32 blocks, so that opening the
// bake maps them instead of decoding 118 grids (the Ogre at 128) into fresh memory.
// Internal to cagebake_runtime (harmonic_bake_file.cpp builds the rest of the table around it).
#pragma once

#include <cstdint>
#include <iosfwd>
#include <memory>
#include <string>

#include "cagebake/grids/bake_file_vdb.h"
#include "cagebake/runtime/harmonic_bake_file.h"

namespace cagebake::detail {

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
