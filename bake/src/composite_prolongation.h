// The geometry of the composite multigrid (coord/adaptive_design.md; docs/harmonic.md "Adaptive
// levels"): the nested multigrid levels of an adaptive layout and the prolongations between them.
//
// MG level k is the layout with every leaf finer than level k replaced by its level-k ancestor
// (merged), so MG level 0 is the composite grid and MG level k is uniform wherever the layout is
// at most level k. Each MG level is 2:1 balanced (the layout's balance rule refines every cell
// that touches a refined one), has its own hanging-node constraints, and carries the conforming
// trilinear field of its leaves. prolongation[k] maps MG level k+1's unknowns to MG level k's:
// the value of level k+1's field at each of level k's unknown nodes (trilinear in the coarse leaf
// holding it, hanging corners by their constraints). MG level 0's unknowns are the composite
// system's; MG level k+1's are the regular nodes of its leaves that prolongation[k] uses (nonzero
// in some row), so coarse nodes just outside the cage are unknowns there too. Weights are dyadic
// and exact: P times a linear function's coarse values is its fine values, bitwise.
//
// Column rank (CoarseUnknowns). Where the domain is thinner than a coarse cell, a few coarse nodes
// outside the cage can have linearly dependent columns (a coarse field that vanishes at every
// fine unknown); then P^T A P is only semidefinite (seen on a sphere at 40 with 4 MG levels: the
// Cholesky of P^T A P failed). IndependentColumns (the default) keeps every coarse node at a fine
// unknown's position and, of the outside ones, each node that is the last (by column weight sum,
// then index) outside node of some fine row: P then has full column rank, so every Galerkin level
// is symmetric positive definite. A dropped node's weight moves to its row's last outside node
// (kept, as that row certifies it), so every row still sums to 1 (constants exact) but those rows
// no longer reproduce linear functions exactly (droppedEntries counts the moved weights). Support
// keeps every node (the design's rule: linear-exact everywhere, possibly only semidefinite).
//
// Unknowns of every level are numbered in fine-lattice order (z, y, x). Deterministic.
#pragma once

#include <cstdint>
#include <vector>

#include "adaptive_layout.h"
#include "composite_system.h"
#include "csr_matrix.h"

namespace cagebake::harmonic {

enum class CoarseUnknowns { IndependentColumns, Support };

struct CompositeProlongations {
  // [k]: fine-lattice keys (adaptive_layout.h packKey) of MG level k's unknowns; [0] is the
  // composite system's unknowns.
  std::vector<std::vector<std::uint64_t>> unknownKeys;
  std::vector<CsrMatrix> prolongation;  // [k]: rows = #unknowns(k), cols = #unknowns(k + 1)
  std::vector<std::int64_t> droppedEntries;  // [k]: interpolation weights dropped with their node
};

// The leaves of MG level k (k >= 0; k may exceed the layout's levels for extra coarsening):
// [level] as AdaptiveLayout::leaves, levels < k empty, max(layout levels, k + 1) levels.
std::vector<SparseCells> mergedLeaves(const AdaptiveLayout& layout, int k);

// mgLevels (>= 1; 0: the layout's level count) MG levels, mgLevels - 1 prolongations; stops
// early when a level has no unknown left. Throws std::invalid_argument when `system` was not
// built on `layout`, std::logic_error on an inconsistent layout.
CompositeProlongations buildCompositeProlongations(const CompositeSystem& system, const AdaptiveLayout& layout,
                                                   int mgLevels = 0,
                                                   CoarseUnknowns policy = CoarseUnknowns::IndependentColumns);

// The matrix interface of csr_matrix.h: the system's matrix and the prolongations above.
CompositeHierarchy buildCompositeHierarchy(const CompositeSystem& system, const AdaptiveLayout& layout,
                                           int mgLevels = 0,
                                           CoarseUnknowns policy = CoarseUnknowns::IndependentColumns);

}  // namespace cagebake::harmonic
