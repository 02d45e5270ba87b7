// Accuracy per unknown of the adaptive layout's options (docs/harmonic.md "Adaptive levels"):
// the harmonic cubic x^3 - 3xy^2 on a sphere (radius 0.42 n, exact cuts), solved on the composite
// system (Eigen CG to 1e-15) for several band and level widths, against the uniform grid. Built by
// default, not registered with ctest. Run: build/bin/cagebake_bench_adaptive_accuracy [n] [levels]
// or, for the re-entrant wedge r^(2/3) sin(2 theta / 3) on an L-shaped box (270 degree edge along
// z): build/bin/cagebake_bench_adaptive_accuracy wedge n [levels], uniform against adaptive with and
// without gradedSegmentDemand toward the edge (mu = 1/2, several c); errors at the unknowns at least
// 2% of the diagonal from the surface, and everywhere.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <algorithm>

#include "adaptive_test_support.h"

using namespace cagebake;
using testing::Point;

int wedge(int n, int levels) {
  const double lo = 1.0, hi = n - 2.0, c = 0.5 * (lo + hi) + 0.31;  // edge off the lattice
  const auto inside = [=](const Point& p) {
    const bool box = p[0] > lo && p[0] < hi && p[1] > lo && p[1] < hi && p[2] > lo && p[2] < hi;
    return box && !(p[0] > c && p[1] > c);
  };
  const double scale = 1.0 / n;
  const auto u = [=](const Point& p) {
    const double dx = (p[0] - c) * scale, dy = (p[1] - c) * scale;
    double phi = std::atan2(dy, dx);
    if (phi < 0.25 * M_PI) phi += 2.0 * M_PI;  // the branch cut inside the removed quadrant
    const double r = std::sqrt(dx * dx + dy * dy);
    return std::pow(r, 2.0 / 3.0) * std::sin(2.0 * (phi - 0.5 * M_PI) / 3.0);
  };
  const auto distance = [=](const Point& p) {
    double d = std::min({p[0] - lo, hi - p[0], p[1] - lo, hi - p[1], p[2] - lo, hi - p[2]});
    if (p[0] < c && p[1] < c) d = std::min(d, std::hypot(c - p[0], c - p[1]));
    else if (p[1] < c) d = std::min(d, c - p[1]);
    else d = std::min(d, c - p[0]);
    return d;
  };
  const testing::ImplicitDomain dom =
      testing::implicitDomain(n, [&](const Point& p) { return inside(p) ? -1.0 : 1.0; }, {u}, 1e-3);
  const double diagonal = std::sqrt(3.0) * (hi - lo), far = 0.02 * diagonal;
  std::printf("wedge r^(2/3) sin(2t/3), L box n = %d, edge at x = y = %.2f; far = %.1f voxels from the surface\n", n, c, far);
  std::printf("%6s %6s %6s %10s %12s %12s\n", "levels", "band", "grade", "unknowns", "max far", "max all");
  struct Option { int levels; double grade; };
  std::vector<Option> options{{1, 0.0}, {levels, 0.0}, {levels, 1.0}, {levels, 2.0}, {levels, 4.0}};
  for (const Option& o : options) {
    harmonic::AdaptiveLayoutOptions lo2;
    lo2.maxLevels = o.levels;
    if (o.grade > 0.0)
      lo2.demand = harmonic::gradedSegmentDemand({{{{c, c, lo}}, {{c, c, hi}}}}, o.grade, 0.5, o.levels);
    const harmonic::AdaptiveLayout layout = harmonic::buildAdaptiveLayout(dom.input, lo2);
    const harmonic::CompositeSystem sys = harmonic::buildCompositeSystem(dom.input, layout);
    Eigen::VectorXd b(sys.unknownCount);
    sys.assembleRhs(dom.values, 0, 1, b.data());
    const Eigen::VectorXd x = testing::solveCg(sys.matrix, b);
    double worstFar = 0.0, worst = 0.0;
    for (std::int32_t i = 0; i < sys.unknownCount; ++i) {
      const auto q = sys.position(sys.nodeOfUnknown[std::size_t(i)]);
      const Point p{double(q[0]), double(q[1]), double(q[2])};
      const double e = std::fabs(x[i] - u(p));
      worst = std::max(worst, e);
      if (distance(p) >= far) worstFar = std::max(worstFar, e);
    }
    std::printf("%6d %6d %6.1f %10d %12.3e %12.3e\n", o.levels, lo2.bandWidth, o.grade, sys.unknownCount, worstFar, worst);
    std::fflush(stdout);
  }
  return 0;
}

int main(int argc, char** argv) {
  if (argc > 2 && std::string(argv[1]) == "wedge") return wedge(std::atoi(argv[2]), argc > 3 ? std::atoi(argv[3]) : 4);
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
