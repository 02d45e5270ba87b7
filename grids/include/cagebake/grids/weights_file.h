// The binary weights file (".cbw" by convention; any name not ending in .csv) and the
// dense CSV export. Layout in docs/formats.md: little-endian, versioned, CRC-32 checked.
//
// readWeightsFile validates the magic, version, every count against the file size (before
// allocating anything), the checksum, index ranges and finiteness; any failure is
// Error(DataError, path, ...). writeWeightsFile / writeWeightsCsv are atomic.
#pragma once

#include <string>

#include "cagebake/grids/weights.h"

namespace cagebake {

constexpr std::uint32_t kWeightsFormatVersion = 1;

void writeWeightsFile(const std::string& path, const BoundWeights& weights);
BoundWeights readWeightsFile(const std::string& path);

// Dense text: header w0..w{V-1} (Green adds psi0..psi{T-1}), one row per model point,
// 17 significant digits.
void writeWeightsCsv(const std::string& path, const BoundWeights& weights);

// True when the path names the CSV form.
bool isCsvPath(const std::string& path);

}  // namespace cagebake
