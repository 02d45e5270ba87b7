// One-off differential check (scripts/band_plan_diffcheck.sh): BandPlanner (new) against an older
// commit's planValuedSamples (old), same inputs, every array and counter compared exactly.
#include "cagebake/bake/bake_domain.h"
#include "cagebake/bake/cage_voxelizer.h"
#include "cagebake/bake/exterior_band.h"
#include "cagebake/bake/surface_cells.h"
#include "cagebake/grids/mesh_io.h"
#include <cstdio>
#include <cstring>
namespace cagebake::harmonic {
ValuedSamples planValuedSamplesOld(const LaplaceSystem&, const std::vector<Cut>&, int, const std::vector<std::uint8_t>*, const std::vector<WallCut>*);
}
using namespace cagebake;
template <class T> bool same(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}
bool equal(const harmonic::ValuedSamples& a, const harmonic::ValuedSamples& b) {
  bool ok = same(a.samples, b.samples) && same(a.kind, b.kind) && same(a.source, b.source) && a.recipes.size() == b.recipes.size() &&
            a.ghostTerms.size() == b.ghostTerms.size() && a.lineTerms.size() == b.lineTerms.size() && a.planeTerms.size() == b.planeTerms.size() &&
            a.wallTerms.size() == b.wallTerms.size();
  for (std::size_t i = 0; ok && i < a.recipes.size(); ++i) ok = a.recipes[i].target == b.recipes[i].target && a.recipes[i].termBegin == b.recipes[i].termBegin && a.recipes[i].termEnd == b.recipes[i].termEnd && a.recipes[i].kind == b.recipes[i].kind;
  for (std::size_t i = 0; ok && i < a.ghostTerms.size(); ++i) ok = a.ghostTerms[i].inside == b.ghostTerms[i].inside && std::memcmp(&a.ghostTerms[i].theta, &b.ghostTerms[i].theta, 8) == 0 && a.ghostTerms[i].row == b.ghostTerms[i].row;
  for (std::size_t i = 0; ok && i < a.lineTerms.size(); ++i) ok = a.lineTerms[i].near == b.lineTerms[i].near && a.lineTerms[i].far == b.lineTerms[i].far && a.lineTerms[i].steps == b.lineTerms[i].steps;
  for (std::size_t i = 0; ok && i < a.planeTerms.size(); ++i) ok = a.planeTerms[i].a == b.planeTerms[i].a && a.planeTerms[i].b == b.planeTerms[i].b && a.planeTerms[i].c == b.planeTerms[i].c;
  for (std::size_t i = 0; ok && i < a.wallTerms.size(); ++i) ok = a.wallTerms[i].row1 == b.wallTerms[i].row1 && a.wallTerms[i].row2 == b.wallTerms[i].row2 && std::memcmp(&a.wallTerms[i].a, &b.wallTerms[i].a, 8) == 0;
  ok = ok && a.bandSamples == b.bandSamples && a.wallBand == b.wallBand && a.thinGhostBand == b.thinGhostBand && a.planeBand == b.planeBand &&
       a.averagedBand == b.averagedBand && a.unresolvedBand == b.unresolvedBand && a.passes == b.passes;
  return ok;
}
int main(int argc, char** argv) {
  int bad = 0;
  for (int k = 1; k + 1 < argc; k += 2) {
    const Cage cage = loadCage(argv[k]);
    const int res = std::atoi(argv[k + 1]);
    const BakeDomain domain = makeBakeDomain(cage, res);
    CageVoxelization vox = voxelizeCage(cage, domain);
    const harmonic::LaplaceSystem sys = harmonic::buildLaplaceSystem(vox.system);
    const std::vector<std::uint8_t> clipped = surfaceCellCorners(cage, domain);
    const std::vector<harmonic::WallCut> walls = wallCuts(vox, cage);
    // As the bake calls it; then width 1 with every 97th sample also valued (isolated ones stay
    // unresolved: the compaction path); then width 3 without the extras.
    std::vector<std::uint8_t> sparse(clipped.size(), 0);
    for (std::size_t s = 0; s < sparse.size(); s += 97) sparse[s] = 1;
    struct Case { int width; const std::vector<std::uint8_t>* also; const std::vector<harmonic::WallCut>* walls; const char* what; };
    const Case cases[] = {{2, &clipped, &walls, "bake"}, {1, &sparse, &walls, "sparse extras"}, {3, nullptr, nullptr, "width 3, no walls"}};
    for (const Case& c : cases) {
      const auto a = harmonic::planValuedSamples(sys, vox.system.cuts, c.width, c.also, c.walls);
      const auto b = harmonic::planValuedSamplesOld(sys, vox.system.cuts, c.width, c.also, c.walls);
      const bool ok = equal(a, b);
      bad += !ok;
      std::printf("%s %s at %d, %s: %zu valued, %lld band (%lld wall, %lld thin ghost, %lld plane, %lld averaged), %lld unresolved, %d passes\n",
                  ok ? "SAME" : "DIFF", argv[k], res, c.what, a.size(), (long long)a.bandSamples, (long long)a.wallBand, (long long)a.thinGhostBand,
                  (long long)a.planeBand, (long long)a.averagedBand, (long long)a.unresolvedBand, a.passes);
    }
  }
  return bad ? 1 : 0;
}
