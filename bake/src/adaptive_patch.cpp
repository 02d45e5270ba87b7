// The 2x re-entrant patch of the adaptive bake (adaptive_patch.h).
#include "adaptive_patch.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "extra_terms.h"

namespace cagebake {
namespace {

std::int32_t valuedIndexOf(const harmonic::ValuedSamples& v, std::int64_t sample) {
  const auto it = std::lower_bound(v.samples.begin(), v.samples.end(), sample);
  return it != v.samples.end() && *it == sample ? std::int32_t(it - v.samples.begin()) : -1;
}

// Sets one sample's class in a copy of the voxeliser's blocks (the sample lies in a surface block:
// the inner nodes are within a few voxels of the cage's edges, inside the blocks' reach).
void setClass(harmonic::BlockClasses& c, std::int64_t i, std::int64_t j, std::int64_t k, harmonic::SampleClass cls) {
  const std::int32_t t = c.table[std::size_t(c.blockIndex(i >> harmonic::kClassBlockLog2, j >> harmonic::kClassBlockLog2,
                                                          k >> harmonic::kClassBlockLog2))];
  if (t < 0) throw std::logic_error("AdaptivePatch: an inner node outside the surface blocks");
  const int m = harmonic::kClassBlockSide - 1;
  c.stored[std::size_t(t) * harmonic::kClassBlockVolume +
           std::size_t((i & m) + harmonic::kClassBlockSide * ((j & m) + harmonic::kClassBlockSide * (k & m)))] = cls;
}

}  // namespace

std::vector<harmonic::LevelDemand> adaptivePatchDemand(const std::vector<Segment>& segments, const BakeDomain& domain,
                                                       const ReentrantPatchOptions& options, double gradedLevel0Voxels,
                                                       int maxLevels) {
  const double reach = options.radius + 3.0;
  if (segments.empty() || maxLevels < 2 || gradedLevel0Voxels >= reach) return {};
  std::vector<std::array<std::array<double, 3>, 2>> index;
  for (const Segment& s : segments) {
    const Vec3 p = domain.toIndex(s.a), q = domain.toIndex(s.b);
    index.push_back({std::array<double, 3>{p.x, p.y, p.z}, std::array<double, 3>{q.x, q.y, q.z}});
  }
  // gradedSegmentDemand's level-0 boxes reach 4c (mu = 1/2): c = reach / 4.
  return harmonic::gradedSegmentDemand(index, reach / 4.0, 0.5, 2);
}

AdaptivePatch::~AdaptivePatch() = default;

AdaptivePatch::AdaptivePatch(const Cage& cage, const BakeDomain& domain, const std::vector<Segment>& segments,
                             const SparseCageVoxelization& vox, const harmonic::AdaptiveLayout& layout,
                             const harmonic::CompositeSystem& system, const harmonic::ValuedSamples& valued, int mgLevels,
                             const ReentrantPatchOptions& options)
    : unknownCount_(system.unknownCount), nodeCount_(std::int32_t(system.nodes.size())) {
  if (segments.empty()) return;
  const auto& classes = vox.classes;
  const SampleIndex index = domain.index();
  // Budget, as the uniform patch's, against the composite unknowns.
  estimatedFineUnknowns_ = 8 * countSamplesNear(domain, segments, options.radius, [&](std::int64_t s) {
                             const auto c = index.ijk(s);
                             return classes.at(c[0], c[1], c[2]) == harmonic::SampleClass::Unknown;
                           });
  if (double(estimatedFineUnknowns_) > options.maxFineUnknownsRatio * double(system.unknownCount)) {
    overBudget_ = true;
    return;
  }

  PatchFineGrid grid = buildPatchFineGrid(cage, domain, segments, vox.tinyTheta, options);
  const std::int64_t fx = grid.domain.dims[0], fy = grid.domain.dims[1], fz = grid.domain.dims[2];
  fineValues_ = std::move(grid.values);
  ringRowBase_ = grid.ringRowBase;
  // Ring corners: a composite node inside the cage (its expanded value), else the band's value.
  // The patch's cells must be level-0 leaves for the corners' trilinear value to be the field's.
  ring_.build(grid, domain.dims, [&](std::int64_t s) -> std::int32_t {
    const auto [i, j, k] = index.ijk(s);
    const std::int32_t n = system.nodes.find(i, j, k);
    if (n >= 0 && system.kind[std::size_t(n)] != harmonic::NodeKind::Outside) return n;
    const std::int32_t v = valuedIndexOf(valued, s);
    if (v >= 0 && valued.kind[std::size_t(v)] == harmonic::ValuedKind::Band) return nodeCount_ + v;
    if (classes.at(i, j, k) != harmonic::SampleClass::Outside)
      throw std::logic_error("AdaptivePatch: a ring corner inside the cage is not a level-0 node");
    return -1;
  });
  for (const auto& d : grid.input.dirichlet) {
    const std::int64_t s = d.sample;
    const std::int64_t c[3] = {(s % fx) / 2, ((s / fx) % fy) / 2, (s / (fx * fy)) / 2};
    if (harmonic::leafLevelOfFineCell(layout, c[0], c[1], c[2]) > 0)
      throw std::logic_error("AdaptivePatch: a ring sample lies in a coarse leaf");
  }
  fine_ = std::make_unique<harmonic::LaplaceSystem>(harmonic::buildLaplaceSystem(grid.input));
  if (fine_->unknownCount == 0) return;

  // Inner nodes: composite unknowns well inside the patch whose fine sample is a fine unknown
  // (level-0 nodes: the patch's demand keeps this neighbourhood at level 0).
  const double inner2 = (options.radius - options.overlap) * (options.radius - options.overlap);
  std::vector<harmonic::DirichletSample> innerDirichlet;
  innerValues_ = vox.boundaryValues;
  innerRowBase_ = innerValues_.rows();
  harmonic::BlockClasses outerClasses = classes;
  for (std::int32_t u = 0; u < system.unknownCount; ++u) {
    const auto p = system.position(system.nodeOfUnknown[std::size_t(u)]);
    if (2 * std::int64_t(p[0]) >= fx || 2 * std::int64_t(p[1]) >= fy || 2 * std::int64_t(p[2]) >= fz) continue;
    const std::int64_t fs = 2 * p[0] + fx * (2 * p[1] + fy * 2 * std::int64_t(p[2]));
    if (!(grid.distance2[std::size_t(fs)] <= inner2)) continue;
    const std::int32_t f = fine_->unknownOfSample[std::size_t(fs)];
    if (f < 0) continue;
    if (harmonic::leafLevelOfFineCell(layout, p[0], p[1], p[2]) != 0) continue;  // only level-0 neighbourhoods
    inner_.push_back(u);
    innerFine_.push_back(f);
    innerDirichlet.push_back({index.flat(p[0], p[1], p[2]), innerValues_.addRow(nullptr, nullptr, 0)});
    setClass(outerClasses, p[0], p[1], p[2], harmonic::SampleClass::Dirichlet);
  }
  if (inner_.empty()) return;
  harmonic::SystemInputView view = vox.input();
  view.classes.blocks = &outerClasses;
  view.dirichlet = &innerDirichlet;
  outer_ = harmonic::buildCompositeSystem(view, layout);
  std::vector<harmonic::StoredNode>().swap(outer_.stored);  // the bake's own system stores
  outerOfUnknown_.resize(std::size_t(system.unknownCount));
  for (std::int32_t u = 0; u < system.unknownCount; ++u)
    outerOfUnknown_[std::size_t(u)] = outer_.unknownOfNode[std::size_t(system.nodeOfUnknown[std::size_t(u)])];
  outerHierarchy_ = harmonic::buildCompositeHierarchy(outer_, layout, mgLevels);
  outer_.matrix = harmonic::CsrMatrix{};  // the hierarchy holds A_0
}

double AdaptivePatch::heldBytes() const {
  if (empty()) return 0.0;
  double bytes = double(fine_->sampleOfUnknown.size()) * 8 + double(fine_->unknownOfSample.size()) * 4 +
                 double(fine_->classes.size()) + double(fineValues_.value.size()) * 12 + double(innerValues_.value.size()) * 12;
  bytes += double(ring_.corner.size()) * 12 + double(inner_.size()) * 8 + double(outerOfUnknown_.size()) * 4;
  bytes += double(outer_.nodes.size()) * 40 + double(outer_.termRow.size()) * 12;
  for (const auto& P : outerHierarchy_.prolongation) bytes += double(P.value.size()) * 12 + double(P.rows) * 8;
  bytes += double(outerHierarchy_.matrix.value.size()) * 12;
  return bytes;
}

double AdaptivePatch::solveBytes(int lanes) const {
  if (empty()) return 0.0;
  double bytes = double(harmonic::Mgpcg::estimateBytes(fine_->unknownCount, lanes));
  bytes += double(harmonic::CompositeMgpcg::estimateBytes(outerHierarchy_, lanes));
  bytes += double(fine_->unknownCount) * lanes * 16 + double(outer_.unknownCount) * lanes * 16;  // b, x of each
  bytes += double(ring_.count() + std::int64_t(inner_.size())) * lanes * 8;
  return bytes;
}

void AdaptivePatch::prepare(const harmonic::MgpcgOptions& fineOptions, const harmonic::CompositeMgpcgOptions& outerOptions) {
  if (empty()) return;
  fineSolver_ = std::make_unique<harmonic::Mgpcg>(*fine_, fineOptions);
  outerSolver_ = std::make_unique<harmonic::CompositeMgpcg>(outerHierarchy_, outerOptions);
}

harmonic::SolveReport AdaptivePatch::improve(std::int32_t first, int lanes, double* x, const double* nodeValues,
                                             const double* band) const {
  harmonic::SolveReport report;
  if (empty()) return report;
  if (!fineSolver_ || !outerSolver_) throw std::logic_error("AdaptivePatch::improve before prepare");
  const std::size_t L = std::size_t(lanes);
  std::vector<double> ringValues(std::size_t(ringCount()) * L), innerSolution(inner_.size() * L);
  std::vector<double> bFine(std::size_t(fine_->unknownCount) * L), xFine(bFine.size());
  std::vector<double> bOuter(std::size_t(outer_.unknownCount) * L), xOuter(bOuter.size());
  tbb::parallel_for(tbb::blocked_range<std::int64_t>(0, ringCount(), 4096), [&](const tbb::blocked_range<std::int64_t>& r) {
    for (std::int64_t k = r.begin(); k != r.end(); ++k) {
      double* o = ringValues.data() + std::size_t(k) * L;
      std::fill(o, o + L, 0.0);
      for (std::int64_t e = ring_.start[std::size_t(k)]; e < ring_.start[std::size_t(k) + 1]; ++e) {
        const std::int32_t c = ring_.corner[std::size_t(e)];
        const double* v = c < nodeCount_ ? nodeValues + std::size_t(c) * L : band + std::size_t(c - nodeCount_) * L;
        for (std::size_t l = 0; l < L; ++l) o[l] += ring_.weight[std::size_t(e)] * v[l];
      }
    }
  });
  fine_->assembleRhs(fineValues_, first, lanes, bFine.data());
  // The ring's rows come after the fine crossings' rows: their terms are added here.
  tbb::parallel_for(tbb::blocked_range<std::int32_t>(0, fine_->unknownCount, 4096), [&](const tbb::blocked_range<std::int32_t>& r) {
    for (std::int32_t i = r.begin(); i != r.end(); ++i)
      for (std::int64_t t = fine_->termStart[std::size_t(i)]; t < fine_->termStart[std::size_t(i) + 1]; ++t) {
        const std::int32_t row = fine_->termRow[std::size_t(t)];
        if (row < ringRowBase_) continue;
        const double* e = ringValues.data() + std::size_t(row - ringRowBase_) * L;
        double* o = bFine.data() + std::size_t(i) * L;
        for (std::size_t l = 0; l < L; ++l) o[l] += fine_->termWeight[std::size_t(t)] * e[l];
      }
  });
  const harmonic::SolveReport fineReport = fineSolver_->solve(bFine.data(), xFine.data(), lanes);
  for (std::size_t k = 0; k < inner_.size(); ++k)
    std::copy_n(xFine.data() + std::size_t(innerFine_[k]) * L, L, innerSolution.data() + k * L);
  outer_.assembleRhs(innerValues_, first, lanes, bOuter.data());
  detail::addExtraTerms(outer_, innerRowBase_, innerSolution, lanes, bOuter.data());
  // Start from the first solution: only the change near the patch is left to solve.
  const auto copyOuter = [&](bool toOuter) {
    tbb::parallel_for(tbb::blocked_range<std::int32_t>(0, unknownCount_, 4096), [&](const tbb::blocked_range<std::int32_t>& r) {
      for (std::int32_t u = r.begin(); u != r.end(); ++u) {
        const std::int32_t o = outerOfUnknown_[std::size_t(u)];
        if (o < 0) continue;
        double* c = x + std::size_t(u) * L;
        double* w = xOuter.data() + std::size_t(o) * L;
        if (toOuter) std::copy_n(c, L, w);
        else std::copy_n(w, L, c);
      }
    });
  };
  copyOuter(true);
  harmonic::SolveControl warm;
  warm.initialGuess = true;
  report = outerSolver_->solve(bOuter.data(), xOuter.data(), lanes, warm);
  for (int l = 0; l < lanes; ++l) harmonic::keepWorse(report.lanes[std::size_t(l)], fineReport.lanes[std::size_t(l)]);
  copyOuter(false);
  for (std::size_t k = 0; k < inner_.size(); ++k) std::copy_n(innerSolution.data() + k * L, L, x + std::size_t(inner_[k]) * L);
  return report;
}

}  // namespace cagebake
