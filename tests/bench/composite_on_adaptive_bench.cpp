// The composite MGPCG (bake/src/composite_mgpcg.h) on the adaptive layout's real composite
// hierarchy (agrid's bake/src/composite_prolongation.h: Q1 elements with hanging nodes, cut cells
// at level 0) of a sphere of radius 0.42 n, 8 lanes of smooth boundary data, tolerance 1e-9:
// iterations, setup and solve seconds per smoother. Built only once the adaptive layout's files
// are in the tree (tests/bench/CMakeLists.txt checks for them); not registered with ctest.
// Run: build/bin/cagebake_bench_composite_on_adaptive [MAX_LEVELS] N [N ...]   (e.g. 5 48 96 192)
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <vector>

#include "adaptive_test_support.h"
#include "composite_mgpcg.h"
#include "composite_prolongation.h"

using namespace cagebake;
using testing::Point;

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: %s MAX_LEVELS N [N ...]\n", argv[0]);
    return 64;
  }
  const int levels = std::atoi(argv[1]);
  for (int ai = 2; ai < argc; ++ai) {
    const int n = std::atoi(argv[ai]);
    const double c = 0.5 * (n - 1), r = 0.42 * n;
    std::vector<std::function<double(const Point&)>> data;
    for (int l = 0; l < 8; ++l)
      data.push_back([=](const Point& p) { return std::sin(0.1 * (l + 1) * p[0]) * std::cos(0.07 * p[1] + l) + 0.01 * p[2]; });
    const auto sphere = [=](const Point& p) {
      return (p[0] - c - 0.137) * (p[0] - c - 0.137) + (p[1] - c + 0.211) * (p[1] - c + 0.211) + (p[2] - c - 0.071) * (p[2] - c - 0.071) - r * r;
    };
    const testing::ImplicitDomain dom = testing::implicitDomain(n, sphere, data, 1e-3);
    harmonic::AdaptiveLayoutOptions lo;
    lo.maxLevels = levels;
    const harmonic::AdaptiveLayout layout = harmonic::buildAdaptiveLayout(dom.input, lo);
    const harmonic::CompositeSystem sys = harmonic::buildCompositeSystem(dom.input, layout);
    const harmonic::CompositeHierarchy h = harmonic::buildCompositeHierarchy(sys, layout);
    std::printf("sphere n = %d, max levels %d: %d unknowns; MG levels:", n, levels, sys.unknownCount);
    for (const auto& P : h.prolongation) std::printf(" %d", P.cols);
    std::printf("\n");
    const int L = 8;
    std::vector<double> b(std::size_t(sys.unknownCount) * L), x(b.size());
    sys.assembleRhs(dom.values, 0, L, b.data());
    for (const auto sm : {harmonic::CompositeSmoother::MulticolourGaussSeidel, harmonic::CompositeSmoother::Chebyshev,
                          harmonic::CompositeSmoother::Jacobi}) {
      harmonic::CompositeMgpcgOptions o;
      o.tolerance = 1e-9;
      o.smoother = sm;
      o.sweeps = sm == harmonic::CompositeSmoother::Chebyshev ? 3 : 2;
      const harmonic::CompositeMgpcg solver(h, o);
      const auto t0 = std::chrono::steady_clock::now();
      const harmonic::SolveReport rep = solver.solve(b.data(), x.data(), L);
      const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      std::printf("  smoother %-28s %d levels, %2d iterations, converged %d, setup %.2f s, solve %.2f s (8 lanes), coarsest %d rows%s\n",
                  sm == harmonic::CompositeSmoother::MulticolourGaussSeidel ? "multicolour GS x2" : sm == harmonic::CompositeSmoother::Chebyshev ? "Chebyshev degree 3" : "Jacobi x2",
                  solver.levelCount(), rep.iterations, int(rep.allConverged()), solver.setupSeconds(), t, solver.levelSize(solver.levelCount() - 1),
                  solver.coarsestIsShifted() ? " (shifted)" : "");
    }
  }
  return 0;
}
