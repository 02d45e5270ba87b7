// The stated sampling error of positive mean value coordinates against what they do
// (docs/coordinates.md "Positive mean value coordinates"): inside a closed cage exact PMVC
// reproduce x (sum lambda_i v_i = x), so |sum lambda_i v_i - x| / max_i |v_i - x| <= |lambda -
// lambda_exact|_1 <= the reported bound at every inside point. Lists the points that break it,
// with their error against a finer sampling.
// Run: build/bin/cagebake_bench_pmvc_bound [--samples S] [--reference R] [MODEL] (default Ogre)
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "cagebake/bake/positive_mean_value.h"
#include "cagebake/grids/mesh_io.h"

using namespace cagebake;

int main(int argc, char** argv) {
  std::uint32_t samples = PositiveMeanValueCoordinates::kDefaultSamples, reference = 1u << 22;
  std::string model = "Ogre";
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--samples" && i + 1 < argc) samples = std::uint32_t(std::atol(argv[++i]));
    else if (a == "--reference" && i + 1 < argc) reference = std::uint32_t(std::atol(argv[++i]));
    else model = a;
  }
  const std::string dir = CAGEBAKE_BENCH_DATA_DIR;
  const Cage cage = loadCage(dir + "/" + model + "_Cage.obj");
  const std::vector<Vec3> points = readMesh(dir + "/" + model + ".obj").points;
  const std::size_t nv = cage.vertexCount();
  const PositiveMeanValueCoordinates pmvc(cage, samples), fine(cage, reference);
  PositiveMeanValueCoordinates::Workspace ws(cage), wf(cage);
  std::vector<double> lambda(nv), exact(nv);
  std::size_t inside = 0, broken = 0;
  double worstLinear = 0.0, worstBound = 0.0;
  for (std::size_t p = 0; p < points.size(); ++p) {
    PositiveMeanValueCoordinates::PointReport r;
    pmvc.evaluate(points[p], lambda.data(), ws, &r);
    if (!r.inside) continue;
    ++inside;
    Vec3 s{};
    double reach = 0.0;
    for (std::size_t j = 0; j < nv; ++j) {
      s = s + lambda[j] * cage.vertices[j];
      reach = std::max(reach, norm(cage.vertices[j] - points[p]));
    }
    const double lin = norm(s - points[p]) / reach;  // a lower bound on the L1 error
    worstLinear = std::max(worstLinear, lin);
    worstBound = std::max(worstBound, r.errorBound);
    if (lin <= r.errorBound + 1e-12) continue;
    ++broken;
    PositiveMeanValueCoordinates::PointReport rf;
    fine.evaluate(points[p], exact.data(), wf, &rf);
    double l1 = 0.0;
    for (std::size_t j = 0; j < nv; ++j) l1 += std::abs(lambda[j] - exact[j]);
    std::printf("point %zu (%.17g, %.17g, %.17g): linear %.3e > bound %.3e; L1 to N=%u %.3e (its bound %.3e), rays %u leaves %u\n",
                p, points[p].x, points[p].y, points[p].z, lin, r.errorBound, reference, l1, rf.errorBound, r.rays, r.leaves);
  }
  std::printf("%s N=%u: %zu inside points, %zu above their bound; max linear error / reach %.3g, max bound %.3g\n",
              model.c_str(), samples, inside, broken, worstLinear, worstBound);
  return broken ? 1 : 0;
}
