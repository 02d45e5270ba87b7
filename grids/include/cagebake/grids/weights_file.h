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

// Throws Error(Internal, path) when the weights' rows do not match the model's points,
// Error(CannotCreate, path) when the directory is missing or not writable, the file cannot be
// created or the write fails (full disk, file-size limit; nothing is left behind).
void writeWeightsFile(const std::string& path, const BoundWeights& weights);
// Throws Error(NoInput, path) when the file is missing or unreadable, Error(DataError, path)
// for an empty, foreign, truncated, damaged (CRC-32) or inconsistent file.
BoundWeights readWeightsFile(const std::string& path);

// Dense text: header w0..w{V-1} (Green adds psi0..psi{T-1}), one row per model point,
// 17 significant digits. Throws Error(CannotCreate, path) as writeWeightsFile.
void writeWeightsCsv(const std::string& path, const BoundWeights& weights);

// True when the path names the CSV form. Throws nothing.
bool isCsvPath(const std::string& path);

}  // namespace cagebake
