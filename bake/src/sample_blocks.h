// Sparse sample classes of a bake lattice (docs/harmonic.md "Sparse adaptive input"): the box
// cut into 8^3-sample blocks; a block within a few samples of the cage surface ("surface block")
// stores its 512 classes, every other block one class for all its samples. Pure C++, no OpenVDB.
//
// Why this is exact: the voxeliser's classes come from exact x-line winding numbers, and its
// symbolic perturbation makes the three axes agree (two neighbouring samples differ in class only
// when the cage crosses the segment between them). A block that no triangle comes near has no
// crossing on any of its segments, so all its samples share the class of any one of them.
//
// ClassLookup reads either this table or a dense class array (one byte per sample, flat index
// x + nx (y + ny z)), so the layout and the composite system run on both.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "cagebake/bake/laplace_system.h"

namespace cagebake::harmonic {

constexpr int kClassBlockLog2 = 3;
constexpr int kClassBlockSide = 1 << kClassBlockLog2;
constexpr int kClassBlockVolume = kClassBlockSide * kClassBlockSide * kClassBlockSide;

struct BlockClasses {
  std::array<std::int32_t, 3> dims{};    // samples per axis
  std::array<std::int32_t, 3> blocks{};  // blocks per axis, ceil(dims / 8)
  // Per block (x fastest): >= 0, the index of its 512 classes in `stored` (a surface block);
  // < 0, every sample's class is SampleClass(-1 - table[b]).
  std::vector<std::int32_t> table;
  std::vector<SampleClass> stored;  // 512 per surface block, local x fastest; Outside past dims

  std::int64_t blockIndex(std::int64_t bx, std::int64_t by, std::int64_t bz) const {
    return bx + std::int64_t(blocks[0]) * (by + std::int64_t(blocks[1]) * bz);
  }
  std::int64_t blockCount() const { return std::int64_t(blocks[0]) * blocks[1] * blocks[2]; }
  std::int64_t surfaceBlocks() const { return std::int64_t(stored.size()) / kClassBlockVolume; }
  // Class of sample (i, j, k); Outside beyond the grid.
  SampleClass at(std::int64_t i, std::int64_t j, std::int64_t k) const {
    if (i < 0 || j < 0 || k < 0 || i >= dims[0] || j >= dims[1] || k >= dims[2]) return SampleClass::Outside;
    const std::int32_t t = table[std::size_t(blockIndex(i >> kClassBlockLog2, j >> kClassBlockLog2, k >> kClassBlockLog2))];
    if (t < 0) return SampleClass(-1 - t);
    const int m = kClassBlockSide - 1;
    return stored[std::size_t(t) * kClassBlockVolume + std::size_t((i & m) + kClassBlockSide * ((j & m) + kClassBlockSide * (k & m)))];
  }
  // Samples of each class inside the grid.
  std::int64_t count(SampleClass c) const;
  // Sets sample (i, j, k)'s class (inside the grid); a uniform block becomes a stored block
  // first (its 512 classes, Outside past dims). Throws std::out_of_range outside the grid.
  void set(std::int64_t i, std::int64_t j, std::int64_t k, SampleClass c);
  std::size_t bytes() const { return table.size() * 4 + stored.size(); }
};

// Read-only view of a dense class array or a BlockClasses.
struct ClassLookup {
  std::array<std::int32_t, 3> dims{};
  const SampleClass* dense = nullptr;
  const BlockClasses* blocks = nullptr;

  SampleClass at(std::int64_t i, std::int64_t j, std::int64_t k) const {
    if (blocks) return blocks->at(i, j, k);
    if (i < 0 || j < 0 || k < 0 || i >= dims[0] || j >= dims[1] || k >= dims[2]) return SampleClass::Outside;
    return dense[i + std::int64_t(dims[0]) * (j + std::int64_t(dims[1]) * k)];
  }
  // s: a flat sample index inside the grid.
  SampleClass of(std::int64_t s) const {
    if (!blocks) return dense[std::size_t(s)];
    const auto c = SampleIndex(dims).ijk(s);
    return blocks->at(c[0], c[1], c[2]);
  }
  std::int64_t count(SampleClass c) const;
};

// What the layout and the composite system read: classes, cuts, Dirichlet samples (as
// LaplaceSystemInput, whose fields `of` points at; the input must outlive the view).
struct SystemInputView {
  std::array<std::int32_t, 3> dims{};
  ClassLookup classes;
  const std::vector<Cut>* cuts = nullptr;
  const std::vector<DirichletSample>* dirichlet = nullptr;
  double tinyTheta = 1e-3;

  // Throws std::invalid_argument when in.classes is not one byte per sample.
  static SystemInputView of(const LaplaceSystemInput& in);
};

}  // namespace cagebake::harmonic
