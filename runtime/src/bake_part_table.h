// The part table of a partial bake (docs/farm.md "Part table"): its weight grids' active values
// as raw arrays (what the table build takes from each grid) and a CRC-32 of every grid's stored
// bytes, after the part's last grid. With it, merge copies the parts' grid bytes unchanged and
// builds the whole bake's table section without decoding a weight grid.
// Internal to cagebake_runtime (harmonic_bake_file.cpp writes and reads it around the table build).
#pragma once

#include <cstdint>
#include <iosfwd>
#include <memory>
#include <string>
#include <vector>

#include "cagebake/grids/bake_file_vdb.h"

namespace cagebake::detail {

// One weight grid's active values, leaf by leaf (GridValues' arrays, raw).
struct PartTableGrid {
  std::uint64_t leaves = 0, values = 0;
  const std::int64_t* block = nullptr;   // leaves: dense block index (blocks of 8^3 over the layout)
  const std::uint64_t* masks = nullptr;  // leaves x 8 words: the leaf's value mask
  const float* value = nullptr;          // values: active values, leaf by leaf, in mask order
};

// Writes the section at the stream's next 64-byte boundary: `gridCrcs` (one per grid of the
// file, in file order), then `grids` (the part's range, vertex order from firstVertex), CRC-32
// per MiB and a footer. Stream errors are left in the stream's state; throws std::bad_alloc.
void writePartTableSection(std::ostream& os, const std::vector<std::uint32_t>& gridCrcs, std::int64_t firstVertex,
                           const std::vector<PartTableGrid>& grids);

// A part file mapped whole (read-only), with its part table checked: footer, sizes against the
// file, the grid table and the range, every MiB's CRC-32 (in parallel), every leaf's block index
// below `blocks` and every grid's mask counts against its value count.
struct PartTableView {
  std::shared_ptr<const void> mapping;
  const char* file = nullptr;  // the whole file
  std::uint64_t fileBytes = 0;
  std::vector<std::uint32_t> gridCrcs;  // CRC-32 of [descriptorOffset, endOffset) of each grid
  std::vector<PartTableGrid> grids;     // the range's weight grids, vertex order
};
// Throws Error(DataError, path, ...) for a missing, truncated or damaged part table,
// Error(NoInput, path) when the file cannot be mapped.
PartTableView mapPartTable(const std::string& path, const BakeFileIndex& index, std::uint64_t blocks);

}  // namespace cagebake::detail
