// The nodes of a 2:1-balanced multi-level layout and their hanging-node constraints
// (docs/harmonic.md "Adaptive levels"); shared by the composite operator (composite_system.h)
// and the multigrid levels (composite_prolongation.h).
//
// A node is a corner of a leaf cell, identified by its fine-lattice position (coordinates may
// exceed the box by up to 2^level for the multigrid's merged levels). It is *hanging* when it
// lies inside an edge (one coordinate odd in units of its coarsest corner level l) or a face (two
// odd) of a level-(l+1) leaf; its value is then the mean of that edge's 2 or face's 4 corners,
// which may hang in turn: the constraints here are resolved recursively, so each hanging node is
// a combination of regular nodes only, with dyadic weights summing to 1. With 2:1 balance no
// other case exists (checked: a node inside a coarser leaf throws std::logic_error).
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "adaptive_layout.h"

namespace cagebake::harmonic {

struct OctreeNodes {
  SparseCells nodes;                        // fine keys, sorted: node n is nodes.keys[n]
  std::vector<std::uint16_t> cornerLevels;  // per node: bit l set when it is a corner of a level-l leaf
  std::vector<std::int32_t> hangingOf;      // per node: -1 regular, else its index h among the hanging nodes
  // Hanging nodes in node order, with 1 (edge) or 2 (face) for their kind, and their constraints:
  // regular node constraintNode[e] with weight constraintWeight[e] for e in
  // [constraintStart[h], constraintStart[h + 1]), sorted by node, weights > 0 summing to 1.
  std::vector<std::int32_t> hangingNode;
  std::vector<std::uint8_t> hangingKind;
  std::vector<std::int64_t> constraintStart{0};
  std::vector<std::int32_t> constraintNode;
  std::vector<double> constraintWeight;
  // Per level: the corners of its leaves (level units, sorted) and their node indices.
  std::vector<SparseCells> corners;
  std::vector<std::vector<std::int32_t>> cornerNode;

  std::int32_t size() const { return std::int32_t(nodes.keys.size()); }
  std::int32_t find(std::int64_t i, std::int64_t j, std::int64_t k) const { return std::int32_t(nodes.find(i, j, k)); }
};

// Builds the node table of `leaves` ([level], level-l cell keys, 2:1 balanced). Throws
// std::logic_error if the layout is not balanced where a hanging node needs it, or a node count
// beyond int32.
OctreeNodes buildOctreeNodes(const std::vector<SparseCells>& leaves);

// The energy weight (index-space units, fine spacing 1) of the level-l leaf edge from level-l node
// (x, y, z) in direction d (0 -x, 1 +x, 2 -y, 3 +y, 4 -z, 5 +z): (number of level-l leaves having
// that edge) x 2^l / 4; 0 when no leaf has it.
double leafEdgeWeight(const std::vector<SparseCells>& leaves, int level, std::int64_t x, std::int64_t y, std::int64_t z,
                      int d);

// The 8 level-l cells around level-l node (x, y, z): bit a + 2b + 4c set when cell
// (x - 1 + a, y - 1 + b, z - 1 + c) is a leaf. edgeWeightFromMask gives leafEdgeWeight from it.
std::uint8_t leafCellMask(const SparseCells& cells, std::int64_t x, std::int64_t y, std::int64_t z);
inline double edgeWeightFromMask(std::uint8_t mask, int level, int d) {
  static constexpr std::uint8_t kEdgeCells[6] = {0x55, 0xAA, 0x33, 0xCC, 0x0F, 0xF0};
  return double(__builtin_popcount(unsigned(mask & kEdgeCells[d])) << level) * 0.25;
}

}  // namespace cagebake::harmonic
