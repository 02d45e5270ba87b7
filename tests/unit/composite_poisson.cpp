// Poisson test hierarchies (composite_poisson.h).
#include "composite_poisson.h"

#include <stdexcept>

namespace cagebake::harmonic::testing {

namespace {

std::int64_t flat(int dims, int x, int y, int z) { return x + std::int64_t(dims) * (y + std::int64_t(dims) * z); }

// The 7-point operator (diagonal 6, -1 to unknown neighbours) on the lattice's unknowns.
CsrMatrix laplacian(int dims, const std::vector<std::int32_t>& unknownOf, const std::vector<std::array<std::int32_t, 3>>& node) {
  static const int step[6][3] = {{0, 0, -1}, {0, -1, 0}, {-1, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};  // increasing index
  CsrMatrix A;
  A.rows = A.cols = std::int32_t(node.size());
  for (std::size_t i = 0; i < node.size(); ++i) {
    const auto& p = node[i];
    for (int d = 0; d < 6; ++d) {
      if (d == 3) {  // the diagonal sits between -x and +x in column order
        A.column.push_back(std::int32_t(i));
        A.value.push_back(6.0);
      }
      const int x = p[0] + step[d][0], y = p[1] + step[d][1], z = p[2] + step[d][2];
      if (x < 0 || y < 0 || z < 0 || x >= dims || y >= dims || z >= dims) continue;
      const std::int32_t j = unknownOf[std::size_t(flat(dims, x, y, z))];
      if (j < 0) continue;
      A.column.push_back(j);
      A.value.push_back(-1.0);
    }
    A.rowStart.push_back(std::int64_t(A.column.size()));
  }
  return A;
}

}  // namespace

PoissonProblem makePoisson(int dims, const std::function<bool(int, int, int)>& inside, CoarseRule rule) {
  if (dims < 3 || dims % 2 == 0) throw std::invalid_argument("makePoisson: dims must be odd and >= 3");
  PoissonProblem pb;
  pb.dims = dims;
  pb.unknownOfNode.assign(std::size_t(dims) * dims * dims, -1);
  for (int z = 1; z + 1 < dims; ++z)
    for (int y = 1; y + 1 < dims; ++y)
      for (int x = 1; x + 1 < dims; ++x)
        if (inside(x, y, z)) {
          pb.unknownOfNode[std::size_t(flat(dims, x, y, z))] = std::int32_t(pb.node.size());
          pb.node.push_back({x, y, z});
        }
  pb.hierarchy.matrix = laplacian(dims, pb.unknownOfNode, pb.node);
  // Coarsen while the level has more than 8 unknowns and its lattice more than 2 nodes a side.
  int d = dims;
  std::vector<std::int32_t> fineOf = pb.unknownOfNode;
  std::vector<std::array<std::int32_t, 3>> fineNode = pb.node;
  while (fineNode.size() > 8 && d >= 3) {
    const int dc = (d - 1) / 2 + 1;
    std::vector<std::int32_t> coarseOf(std::size_t(dc) * dc * dc, -1);
    std::vector<std::array<std::int32_t, 3>> coarseNode;
    for (int z = 0; z < dc; ++z)
      for (int y = 0; y < dc; ++y)
        for (int x = 0; x < dc; ++x) {
          bool is = false;
          if (rule == CoarseRule::Coincident) {
            is = fineOf[std::size_t(flat(d, 2 * x, 2 * y, 2 * z))] >= 0;
          } else {
            for (int c = -1; c <= 1 && !is; ++c)
              for (int b = -1; b <= 1 && !is; ++b)
                for (int a = -1; a <= 1 && !is; ++a) {
                  const int fx = 2 * x + a, fy = 2 * y + b, fz = 2 * z + c;
                  if (fx < 0 || fy < 0 || fz < 0 || fx >= d || fy >= d || fz >= d) continue;
                  is = fineOf[std::size_t(flat(d, fx, fy, fz))] >= 0;
                }
          }
          if (is) {
            coarseOf[std::size_t(flat(dc, x, y, z))] = std::int32_t(coarseNode.size());
            coarseNode.push_back({x, y, z});
          }
        }
    if (coarseNode.size() >= fineNode.size()) break;
    CsrMatrix P;
    P.rows = std::int32_t(fineNode.size());
    P.cols = std::int32_t(coarseNode.size());
    for (const auto& f : fineNode) {
      int lo[3], hi[3];
      for (int a = 0; a < 3; ++a) {
        lo[a] = f[a] / 2;
        hi[a] = (f[a] + 1) / 2;
      }
      for (int z = lo[2]; z <= hi[2]; ++z)
        for (int y = lo[1]; y <= hi[1]; ++y)
          for (int x = lo[0]; x <= hi[0]; ++x) {
            const std::int32_t J = coarseOf[std::size_t(flat(dc, x, y, z))];
            if (J < 0) continue;
            double w = 1.0;
            for (int a = 0; a < 3; ++a) w *= lo[a] == hi[a] ? 1.0 : 0.5;
            P.column.push_back(J);
            P.value.push_back(w);
          }
      P.rowStart.push_back(std::int64_t(P.column.size()));
    }
    pb.hierarchy.prolongation.push_back(std::move(P));
    fineOf = std::move(coarseOf);
    fineNode = std::move(coarseNode);
    d = dc;
  }
  return pb;
}

PoissonProblem boxPoisson(int n, CoarseRule rule) {
  return makePoisson(n + 2, [](int, int, int) { return true; }, rule);
}

PoissonProblem ballPoisson(int n, CoarseRule rule) {
  const double c = 0.5 * (n + 1), r = c - 0.6;
  return makePoisson(n + 2, [=](int x, int y, int z) { return (x - c) * (x - c) + (y - c) * (y - c) + (z - c) * (z - c) < r * r; }, rule);
}

PoissonProblem lShapePoisson(int n, CoarseRule rule) {
  const int c = (n + 1) / 2;
  return makePoisson(n + 2, [=](int x, int y, int) { return !(x >= c && y >= c); }, rule);
}

}  // namespace cagebake::harmonic::testing
