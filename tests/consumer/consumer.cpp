// Opens a bake, binds points inside its cage and deforms them with a translated and a scaled
// cage: harmonic coordinates reproduce affine maps (linear precision), so the deformed points
// must be the points mapped the same way, to the bake's accuracy. Exit 0 when they are.
#include <cmath>
#include <cstdio>
#include <vector>

#include "cagebake/grids/error.h"
#include "cagebake/runtime/binder.h"
#include "cagebake/runtime/deformer.h"
#include "cagebake/runtime/harmonic_bake_file.h"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: consumer BAKE.vdb\n");
    return 64;
  }
  using namespace cagebake;
  try {
    const HarmonicBakeFile bake = HarmonicBakeFile::open(argv[1]);
    const BakeMetadata& meta = bake.metadata();
    Vec3 lo = meta.cageVertices[0], hi = lo;
    for (const Vec3& v : meta.cageVertices) {
      lo = {std::fmin(lo.x, v.x), std::fmin(lo.y, v.y), std::fmin(lo.z, v.z)};
      hi = {std::fmax(hi.x, v.x), std::fmax(hi.y, v.y), std::fmax(hi.z, v.z)};
    }
    // Points on a small lattice around the bounding box's centre (inside a convex-ish cage).
    PolygonMesh model;
    const Vec3 c = 0.5 * (lo + hi), size = hi - lo;
    for (int i = -2; i <= 2; ++i)
      for (int j = -2; j <= 2; ++j)
        for (int k = -2; k <= 2; ++k) model.points.push_back(c + Vec3(0.05 * i * size.x, 0.05 * j * size.y, 0.05 * k * size.z));
    const std::vector<Vec3> points = model.points;
    HarmonicBindOptions options;
    options.outside = OutsidePolicy::Error;
    const BoundWeights bound = bindHarmonic(bake, std::move(model), options);
    const Deformer deformer(bound);

    const double diagonal = norm(size);
    const Vec3 shift(0.25 * diagonal, -0.5 * diagonal, 0.125 * diagonal);
    std::vector<Vec3> posed, out;
    double worst = 0.0;
    for (const double scale : {1.0, 1.5}) {
      posed.clear();
      for (const Vec3& v : meta.cageVertices) posed.push_back(scale * v + shift);
      deformer.deform(posed, out);
      for (std::size_t p = 0; p < points.size(); ++p) worst = std::fmax(worst, norm(out[p] - (scale * points[p] + shift)) / diagonal);
    }
    // The bake's linear precision (<= 1e-5 x diagonal by its own check) times the scale, and
    // the float storage of the grids (~1e-7): 1e-4 leaves room and still catches a wrong bind.
    std::printf("consumer: %zu points, %zu cage vertices, worst affine error %.3g x diagonal\n", points.size(),
                meta.cageVertices.size(), worst);
    return worst <= 1e-4 ? 0 : 1;
  } catch (const Error& e) {
    std::fprintf(stderr, "consumer: error: %s: %s\n", e.file().c_str(), e.what());
    return int(e.code());
  }
}
