// Test problems for the composite MGPCG (composite_mgpcg.h): the 7-point Poisson operator with
// zero Dirichlet data outside on the unknowns of a node lattice (a box, or an irregular domain
// cut out of one), and vertex-aligned trilinear prolongations (coarse node I = fine node 2I)
// as CSR, down to a handful of unknowns. Shared by the unit tests and tests/bench.
#pragma once

#include "csr_matrix.h"

#include <array>
#include <cstdint>
#include <functional>
#include <vector>

namespace cagebake::harmonic::testing {

// Which coarse nodes are unknowns.
enum class CoarseRule {
  Coincident,  // coarse node I iff fine node 2I is an unknown (the classic box hierarchy)
  Support,     // iff its trilinear hat's support holds a fine unknown (adaptive_design.md's rule)
};

struct PoissonProblem {
  CompositeHierarchy hierarchy;
  int dims = 0;                                  // lattice nodes per axis (odd)
  std::vector<std::array<std::int32_t, 3>> node;  // fine unknown -> lattice node
  std::vector<std::int32_t> unknownOfNode;        // dims^3, -1 outside
};

// Unknowns: the lattice nodes (dims = 2^k + 1 per axis) where inside(x, y, z), never on the
// lattice's faces.
PoissonProblem makePoisson(int dims, const std::function<bool(int, int, int)>& inside, CoarseRule rule);
// n^3 unknowns (n = 2^k - 1), the box's faces Dirichlet.
PoissonProblem boxPoisson(int n, CoarseRule rule = CoarseRule::Coincident);
// The ball of radius (n + 1) / 2 - 0.6 about the centre of the n^3 box's lattice.
PoissonProblem ballPoisson(int n, CoarseRule rule = CoarseRule::Support);
// The n^3 box without the quarter x, y >= centre (an L-shaped prism: a 270 degree edge along z).
PoissonProblem lShapePoisson(int n, CoarseRule rule = CoarseRule::Support);

}  // namespace cagebake::harmonic::testing
