// Accuracy per unknown of the adaptive layout's options (docs/harmonic.md "Adaptive levels"):
// the harmonic cubic x^3 - 3xy^2 on a sphere (radius 0.42 n, exact cuts), solved on the composite
// system (Eigen CG to 1e-15) for several band and level widths, against the uniform grid. Built by
// default, not registered with ctest. Run: build/bin/cagebake_bench_adaptive_accuracy [n] [levels]
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "adaptive_test_support.h"

using namespace cagebake;
using testing::Point;

int main(int argc, char** argv) {
  const int n = argc > 1 ? std::atoi(argv[1]) : 64;
  const int levels = argc > 2 ? std::atoi(argv[2]) : 4;
  const double c = 0.5 * (n - 1), r = 0.42 * n;
  const auto f = [=](const Point& p) {
    const double x = (p[0] - c) / n, y = (p[1] - c) / n;
    return x * x * x - 3.0 * x * y * y;
  };
  const testing::ImplicitDomain dom = testing::implicitDomain(
      n, [=](const Point& p) { return (p[0] - c - 0.137) * (p[0] - c - 0.137) + (p[1] - c + 0.211) * (p[1] - c + 0.211) +
                                       (p[2] - c - 0.071) * (p[2] - c - 0.071) - r * r; },
      {f}, 1e-3);
  std::printf("n = %d, sphere r = %.1f voxels, f = x^3 - 3xy^2 (|f| <= %.3f)\n", n, r, 0.42 * 0.42 * 0.42 * 4);
  std::printf("%6s %6s %6s %10s %12s %12s\n", "levels", "band", "width", "unknowns", "max error", "error x unk");
  struct Option { int levels, band, width; };
  std::vector<Option> options{{1, 4, 0}};
  for (int band : {2, 4, 8})
    for (int width : {0, 1, 2, 4}) options.push_back({levels, band, width});
  for (const Option& o : options) {
    harmonic::AdaptiveLayoutOptions lo;
    lo.maxLevels = o.levels;
    lo.bandWidth = o.band;
    lo.levelWidth = o.width;
    const harmonic::AdaptiveLayout layout = harmonic::buildAdaptiveLayout(dom.input, lo);
    const harmonic::CompositeSystem sys = harmonic::buildCompositeSystem(dom.input, layout);
    Eigen::VectorXd b(sys.unknownCount);
    sys.assembleRhs(dom.values, 0, 1, b.data());
    const Eigen::VectorXd x = testing::solveCg(sys.matrix, b);
    double worst = 0.0;
    for (std::int32_t i = 0; i < sys.unknownCount; ++i) {
      const auto p = sys.position(sys.nodeOfUnknown[std::size_t(i)]);
      worst = std::max(worst, std::fabs(x[i] - f({double(p[0]), double(p[1]), double(p[2])})));
    }
    std::printf("%6d %6d %6d %10d %12.3e %12.3e\n", o.levels, o.band, o.width, sys.unknownCount, worst,
                worst * sys.unknownCount);
    std::fflush(stdout);
  }
  return 0;
}
