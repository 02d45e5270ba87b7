// The composite (multi-level) Laplace system of an adaptive bake (docs/harmonic.md "Adaptive
// levels"; coord/adaptive_design.md "Operator"): trilinear (Q1) elements on the leaves of an
// AdaptiveLayout with vertex (trapezoid) quadrature, hanging-node constraints, and LaplaceSystem's
// cut-cell boundary (laplace_system.h) at level 0. Pure C++ on flat arrays.
//
// Energy, index-space units (fine spacing 1):
//   E(u) = sum over leaf cells c of level l, over its 12 edges (a, b): 2^l / 4 (u_a - u_b)^2,
// with u at a hanging node the mean of its coarse edge's 2 or face's 4 corners (octree_nodes.h).
// At level 0 an edge (a, b) of weight w from an Unknown sample a follows LaplaceSystem's rules
// scaled by w: cut at theta -> w (u_a - g)^2 / theta; Dirichlet b -> w (u_a - g_b)^2; Outside b
// without a cut is an error; and LaplaceSystem's tiny-theta promotion is applied first, the same
// way. The band of the layout makes w = 1 at every such edge (checked), so wherever only level 0
// exists the rows are LaplaceSystem's: an all-level-0 layout gives exactly LaplaceSystem's
// unknowns (same order), matrix entries and boundary terms (bitwise; tested).
//
// Unknowns: the regular (non-hanging) nodes of class Unknown, numbered in increasing fine-lattice
// order (LaplaceSystem's flat sample order). The matrix is A = P^T A_hat P over them (A_hat the
// edge energy's Hessian / 2, P the constraints): symmetric bitwise (each entry is summed over the
// same edges in the same order from both sides), positive definite when every connected part
// of the domain touches a cut or a Dirichlet sample, and exact for linear functions (the
// quadrature is exact for linear fields, the constrained field is conforming, Gibou's cuts are
// linear-exact). Hanging nodes only occur away from the cage: a hanging node or a coarse-level
// edge next to a non-Unknown sample throws.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "adaptive_layout.h"
#include "cagebake/bake/laplace_system.h"
#include "csr_matrix.h"
#include "octree_nodes.h"

namespace cagebake::harmonic {

enum class NodeKind : std::uint8_t { Free = 0, Hanging = 1, Dirichlet = 2, Outside = 3 };

// One stored value of a level (what the writer stores; coord/adaptive_design.md "Runtime rule"):
// level-l node (i, j, k) in level units (fine sample 2^l (i, j, k)), whose value is
// nodeValues[node] from CompositeSystem::expand.
struct StoredNode {
  std::int32_t level;
  std::int32_t i, j, k;
  std::int32_t node;
};

struct CompositeSystem {
  std::array<std::int32_t, 3> dims{};
  OctreeNodes nodes;                     // every node of the layout, fine-lattice order
  std::vector<NodeKind> kind;            // per node
  std::vector<std::int32_t> valueRow;    // per node: the BoundaryValues row of a Dirichlet node, else -1
  std::int32_t unknownCount = 0;
  std::vector<std::int32_t> unknownOfNode;  // per node, -1 unless Free
  std::vector<std::int32_t> nodeOfUnknown;  // #U, increasing

  CsrMatrix matrix;  // #U x #U, SPD
  // b_i = sum over t in [termStart[i], termStart[i+1]) of termWeight[t] g(termRow[t]) (LaplaceSystem's).
  std::vector<std::int64_t> termStart;
  std::vector<std::int32_t> termRow;
  std::vector<double> termWeight;

  std::vector<DirichletSample> dirichlet;     // input and promoted, sorted by sample
  std::vector<std::int64_t> promotedSamples;  // tiny-theta promotions, sorted
  std::int64_t cutCount = 0, ignoredCuts = 0;

  // Every corner of every leaf, per level ascending, each level in (k, j, i) order; hanging
  // corners and Outside ones (level 0, outside the cage) included.
  std::vector<StoredNode> stored;

  std::int64_t edgeHangingNodes() const;
  std::int64_t faceHangingNodes() const;
  // b for the columns [firstColumn, firstColumn + lanes): b is #U x lanes row-major. Throws
  // std::invalid_argument if a term names a row outside the table. TBB, deterministic.
  void assembleRhs(const BoundaryValues& values, std::int32_t firstColumn, int lanes, double* b) const;
  // Values of every node (nodes x lanes, row-major) from a solution x (#U x lanes): Free nodes
  // their unknown, hanging nodes their constraint (the solved trilinear field there), Dirichlet
  // nodes their table row's columns [firstColumn, firstColumn + lanes), Outside nodes NaN (the
  // bake's exterior band supplies those). TBB, deterministic.
  void expand(const double* x, int lanes, const BoundaryValues& values, std::int32_t firstColumn,
              double* nodeValues) const;
  // Fine-lattice position of node n.
  std::array<std::int32_t, 3> position(std::int32_t n) const;
};

// Builds the system of `input` (the voxeliser's classes, cuts and Dirichlet samples, as for
// buildLaplaceSystem) on `layout` (built from the same input). Throws std::invalid_argument for
// everything buildLaplaceSystem rejects (same rules), for a layout of other dims, and when the
// layout does not keep the cut cells at level 0 with full-weight edges (a cut, Dirichlet or
// Outside neighbour on an edge of weight != 1, or a cut on a sample that is not a level-0 node).
CompositeSystem buildCompositeSystem(const LaplaceSystemInput& input, const AdaptiveLayout& layout);
// The same on a class view (sample_blocks.h, e.g. the sparse voxeliser's); the view's arrays must
// outlive the call only (the system keeps no pointer to them).
CompositeSystem buildCompositeSystem(const SystemInputView& input, const AdaptiveLayout& layout);

}  // namespace cagebake::harmonic
