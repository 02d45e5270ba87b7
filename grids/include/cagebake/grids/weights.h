// BoundWeights: a model bound to a cage. Everything `deform` needs, and what the weights
// file (docs/formats.md) stores.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "cagebake/grids/mesh.h"

namespace cagebake {

// PositiveMeanValue: positive mean value coordinates (bake/positive_mean_value.h); like
// MeanValue, vertex weights only.
enum class WeightMethod : std::uint32_t { Harmonic = 0, MeanValue = 1, Green = 2, PositiveMeanValue = 3 };

const char* methodName(WeightMethod m);  // "harmonic", "mvc", "green", "pmvc"

// Compressed sparse rows: row r holds columns[offsets[r] .. offsets[r+1]) and values.
struct SparseRows {
  std::vector<std::uint64_t> offsets{0};
  std::vector<std::uint32_t> columns;
  std::vector<double> values;

  std::size_t rows() const { return offsets.size() - 1; }
  std::size_t nonZeros() const { return values.size(); }
  // Appends a dense row, keeping every entry that is not exactly zero.
  void appendDense(const double* row, std::size_t n);
};

// Per-point flags (bit set).
enum PointFlag : std::uint8_t {
  kPointInside = 0,
  kPointExtended = 1,     // outside the cage, coordinates from an outside policy
  kPointNearSurface = 2,  // on or within the near-surface band of the cage
};

struct BoundWeights {
  WeightMethod method = WeightMethod::MeanValue;
  std::vector<Vec3> cageVertices;       // rest cage
  std::vector<Triangle> cageTriangles;
  std::string cageFingerprint;          // 16 hex digits, cageFingerprint() of the rest cage
  PolygonMesh model;                    // rest model: points and faces
  SparseRows vertexWeights;             // #P rows over #V (w, lambda or omega)
  SparseRows faceWeights;               // Green only: #P rows over #T (psi); empty rows otherwise
  std::vector<std::uint8_t> pointFlags; // #P PointFlag bits
};

}  // namespace cagebake
