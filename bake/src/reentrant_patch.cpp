// The refined patch around re-entrant edges (reentrant_patch.h).
#include "cagebake/bake/reentrant_patch.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <stdexcept>

#include "cagebake/bake/cage_voxelizer.h"
#include "extra_terms.h"

namespace cagebake {
namespace {

// Squared distance from p to the segment [a, b].
double squaredDistanceToSegment(const Vec3& p, const Vec3& a, const Vec3& b) {
  const Vec3 ab = b - a;
  const double len2 = dot(ab, ab);
  const double t = len2 > 0.0 ? std::clamp(dot(p - a, ab) / len2, 0.0, 1.0) : 0.0;
  return squaredNorm(p - (a + t * ab));
}

// Calls f(sample, squared distance in voxels) for every sample of `domain` (dims) within
// `radius` voxels of the bounding box of some segment, once per segment; samples of one z slice
// run in one task, so f may write per-sample state without races for a fixed segment.
template <class F>
void forEachSampleNear(const std::array<std::int32_t, 3>& dims, const std::vector<Segment>& segments, const BakeDomain& domain,
                       double radius, F&& f) {
  for (const Segment& sg : segments) {
    const Vec3 pa = domain.toIndex(sg.a), pb = domain.toIndex(sg.b);
    const double ca[3] = {pa.x, pa.y, pa.z}, cb[3] = {pb.x, pb.y, pb.z};
    std::int64_t lo[3], hi[3];
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::max<std::int64_t>(0, std::int64_t(std::floor(std::min(ca[a], cb[a]) - radius)));
      hi[a] = std::min<std::int64_t>(dims[std::size_t(a)] - 1, std::int64_t(std::ceil(std::max(ca[a], cb[a]) + radius)));
    }
    if (lo[0] > hi[0] || lo[1] > hi[1] || lo[2] > hi[2]) continue;
    tbb::parallel_for(tbb::blocked_range<std::int64_t>(lo[2], hi[2] + 1), [&](const tbb::blocked_range<std::int64_t>& rz) {
      for (std::int64_t z = rz.begin(); z != rz.end(); ++z)
        for (std::int64_t y = lo[1]; y <= hi[1]; ++y)
          for (std::int64_t x = lo[0]; x <= hi[0]; ++x)
            f(x + std::int64_t(dims[0]) * (y + std::int64_t(dims[1]) * z), squaredDistanceToSegment(Vec3(double(x), double(y), double(z)), pa, pb));
    });
  }
}

}  // namespace

std::vector<Segment> reentrantEdges(const Cage& cage, double minDihedralDegrees) {
  std::vector<std::array<std::int32_t, 2>> faces(cage.edges.size(), {-1, -1});
  for (std::size_t t = 0; t < cage.triangleCount(); ++t)
    for (int k = 0; k < 3; ++k) {
      auto& f = faces[cage.triangleEdges[t][std::size_t(k)]];
      f[f[0] < 0 ? 0 : 1] = std::int32_t(t);
    }
  std::vector<Segment> segments;
  const double minTurn = (minDihedralDegrees - 180.0) * M_PI / 180.0;
  for (std::size_t e = 0; e < cage.edges.size(); ++e) {
    const auto [t1, t2] = faces[e];
    if (t1 < 0 || t2 < 0) continue;
    const Vec3& a = cage.vertices[cage.edges[e][0]];
    const Vec3& b = cage.vertices[cage.edges[e][1]];
    // The vertex of t2 off the edge lies on t1's outer side exactly when the edge is re-entrant.
    std::uint32_t opposite = 0;
    for (std::uint32_t v : cage.triangles[std::size_t(t2)])
      if (v != cage.edges[e][0] && v != cage.edges[e][1]) opposite = v;
    const Vec3& n1 = cage.normals[std::size_t(t1)];
    const Vec3& n2 = cage.normals[std::size_t(t2)];
    if (dot(n1, cage.vertices[opposite] - a) <= 0.0) continue;
    const double turn = std::acos(std::clamp(dot(n1, n2), -1.0, 1.0));  // interior dihedral = 180 degrees + turn
    if (turn > minTurn) segments.push_back({a, b});
  }
  return segments;
}

std::int64_t countSamplesNear(const BakeDomain& domain, const std::vector<Segment>& segments, double radius,
                              const std::function<bool(std::int64_t)>& counted) {
  std::vector<std::uint8_t> near(std::size_t(domain.sampleCount()), 0);
  forEachSampleNear(domain.dims, segments, domain, radius, [&](std::int64_t s, double d2) {
    if (d2 <= radius * radius && counted(s)) near[std::size_t(s)] = 1;
  });
  return std::count(near.begin(), near.end(), std::uint8_t(1));
}

PatchFineGrid buildPatchFineGrid(const Cage& cage, const BakeDomain& coarse, const std::vector<Segment>& segments,
                                 double tinyTheta, const ReentrantPatchOptions& options) {
  PatchFineGrid g;
  // The fine grid: the coarse samples are its even samples (same origin), cut off above the
  // patch (the low side keeps the coarse margin, so every x line starts outside the cage).
  BakeDomain& fine = g.domain;
  fine = coarse;
  fine.voxelSize = 0.5 * coarse.voxelSize;
  const double reach = options.radius + 2.0;
  for (int a = 0; a < 3; ++a) {
    double hi = 0.0;
    for (const Segment& s : segments) {
      const Vec3 pa = coarse.toIndex(s.a), pb = coarse.toIndex(s.b);
      const double ca[3] = {pa.x, pa.y, pa.z}, cb[3] = {pb.x, pb.y, pb.z};
      hi = std::max({hi, ca[a], cb[a]});
    }
    const std::int32_t top = std::min<std::int32_t>(coarse.dims[std::size_t(a)] - 1, std::int32_t(std::ceil(hi + reach)));
    fine.dims[std::size_t(a)] = 2 * top + 1;
  }
  CageVoxelization vox = voxelizeCage(cage, fine, tinyTheta);
  const std::int64_t fx = fine.dims[0], fy = fine.dims[1], fz = fine.dims[2];
  const std::int64_t total = fine.sampleCount();

  // Squared distance to the nearest re-entrant edge, in coarse voxels, where below reach^2.
  g.distance2.assign(std::size_t(total), std::numeric_limits<float>::infinity());
  forEachSampleNear(fine.dims, segments, fine, 2.0 * options.radius, [&](std::int64_t s, double d2) {
    float& slot = g.distance2[std::size_t(s)];
    slot = std::min(slot, float(0.25 * d2));  // in coarse voxels
  });

  // Classes of the patch system: inside samples within the radius are unknowns, their uncut
  // inside neighbours beyond it the ring (Dirichlet), everything else outside.
  const double r2 = options.radius * options.radius;
  const auto& inside = vox.system.classes;
  std::vector<std::uint8_t> cutMask(std::size_t(total), 0);
  for (const harmonic::Cut& c : vox.system.cuts) cutMask[std::size_t(c.sample)] |= std::uint8_t(1u << c.direction);
  std::vector<harmonic::SampleClass> classes(std::size_t(total), harmonic::SampleClass::Outside);
  for (std::int64_t s = 0; s < total; ++s)
    if (inside[std::size_t(s)] == harmonic::SampleClass::Unknown && g.distance2[std::size_t(s)] <= r2)
      classes[std::size_t(s)] = harmonic::SampleClass::Unknown;
  const std::int64_t strides[6] = {-1, 1, -fx, fx, -fx * fy, fx * fy};
  g.values = vox.boundaryValues;
  g.ringRowBase = g.values.rows();
  std::vector<harmonic::DirichletSample> ring;
  for (std::int64_t s = 0; s < total; ++s) {
    if (inside[std::size_t(s)] != harmonic::SampleClass::Unknown || classes[std::size_t(s)] == harmonic::SampleClass::Unknown) continue;
    const std::int64_t x = s % fx, y = (s / fx) % fy, z = s / (fx * fy);
    if (x == 0 || y == 0 || z == 0 || x == fx - 1 || y == fy - 1 || z == fz - 1) continue;  // never beside the patch
    bool touches = false;
    for (int d = 0; d < 6 && !touches; ++d)
      touches = classes[std::size_t(s + strides[d])] == harmonic::SampleClass::Unknown && !(cutMask[std::size_t(s)] & (1u << d));
    if (!touches) continue;
    ring.push_back({s, g.values.addRow(nullptr, nullptr, 0)});
  }
  for (const auto& d : ring) classes[std::size_t(d.sample)] = harmonic::SampleClass::Dirichlet;

  g.input.nx = fine.dims[0];
  g.input.ny = fine.dims[1];
  g.input.nz = fine.dims[2];
  g.input.classes = std::move(classes);
  g.input.cuts = std::move(vox.system.cuts);
  g.input.dirichlet = std::move(ring);
  g.input.tinyTheta = tinyTheta;
  return g;
}

void PatchRingCorners::build(const PatchFineGrid& grid, const std::array<std::int32_t, 3>& coarseDims,
                             const std::function<std::int32_t(std::int64_t)>& indexOf) {
  const std::int64_t fx = grid.domain.dims[0], fy = grid.domain.dims[1];
  for (const auto& d : grid.input.dirichlet) {
    const std::int64_t s = d.sample;
    const std::int64_t c[3] = {s % fx, (s / fx) % fy, s / (fx * fy)};
    double sum = 0.0;
    const std::size_t begin = corner.size();
    for (int k = 0; k < 8; ++k) {
      std::int64_t q[3];
      double w = 1.0;
      bool used = true;
      for (int a = 0; a < 3; ++a) {
        const int bit = (k >> a) & 1;
        if (c[a] % 2 == 0) {
          if (bit) used = false;
          q[a] = c[a] / 2;
        } else {
          q[a] = c[a] / 2 + bit;
          w *= 0.5;
        }
      }
      if (!used) continue;
      const std::int32_t index = indexOf(q[0] + std::int64_t(coarseDims[0]) * (q[1] + std::int64_t(coarseDims[1]) * q[2]));
      if (index < 0) continue;
      corner.push_back(index);
      weight.push_back(w);
      sum += w;
    }
    if (!(sum > 0.0)) throw std::logic_error("ReentrantPatch: a ring sample has no valued coarse corner");
    for (std::size_t e = begin; e < weight.size(); ++e) weight[e] /= sum;
    start.push_back(std::int64_t(corner.size()));
  }
}

ReentrantPatch::~ReentrantPatch() = default;

std::int64_t ReentrantPatch::fineUnknowns() const { return fine_ ? fine_->unknownCount : 0; }

ReentrantPatch::ReentrantPatch(const Cage& cage, const BakeDomain& coarse, const harmonic::LaplaceSystemInput& coarseInput,
                               const harmonic::LaplaceSystem& coarseSystem, const harmonic::BoundaryValues& coarseValues,
                               const harmonic::ValuedSamples& valued, const harmonic::MgpcgOptions& solverOptions,
                               const ReentrantPatchOptions& options)
    : coarseSystem_(coarseSystem), coarseValues_(coarseValues), valued_(valued), options_(options) {
  const std::vector<Segment> segments = reentrantEdges(cage, options.minDihedralDegrees);
  if (segments.empty()) return;

  // Budget: the patch's fine unknowns (~8 per coarse unknown within the radius) may cost at most
  // maxFineUnknownsRatio coarse solves; a cage creased all over (the Ogre: 3.1x) keeps the plain grid.
  estimatedFineUnknowns_ = 8 * countSamplesNear(coarse, segments, options.radius, [&](std::int64_t s) {
                             return coarseSystem.unknownOfSample[std::size_t(s)] >= 0;
                           });
  if (double(estimatedFineUnknowns_) > options.maxFineUnknownsRatio * double(coarseSystem.unknownCount)) {
    overBudget_ = true;
    return;
  }

  PatchFineGrid grid = buildPatchFineGrid(cage, coarse, segments, coarseInput.tinyTheta, options);
  const std::int64_t fx = grid.domain.dims[0], fy = grid.domain.dims[1], fz = grid.domain.dims[2];
  const std::vector<float>& distance2 = grid.distance2;
  fineValues_ = std::move(grid.values);
  ringRowBase_ = grid.ringRowBase;
  // Each ring sample's trilinear corners among the coarse valued samples.
  ring_.build(grid, coarse.dims, [&](std::int64_t coarseSample) -> std::int32_t {
    const auto it = std::lower_bound(valued.samples.begin(), valued.samples.end(), coarseSample);
    return it != valued.samples.end() && *it == coarseSample ? std::int32_t(it - valued.samples.begin()) : -1;
  });
  fine_ = std::make_unique<harmonic::LaplaceSystem>(harmonic::buildLaplaceSystem(grid.input));
  if (fine_->unknownCount == 0) return;

  // Inner samples: coarse unknowns well inside the patch whose fine sample is a fine unknown.
  const double inner2 = (options.radius - options.overlap) * (options.radius - options.overlap);
  std::vector<harmonic::DirichletSample> innerDirichlet;
  innerValues_ = coarseValues;
  innerRowBase_ = innerValues_.rows();
  for (std::int32_t i = 0; i < coarseSystem.unknownCount; ++i) {
    std::int32_t x, y, z;
    coarseSystem.coordinates(i, x, y, z);
    if (2 * x >= fx || 2 * y >= fy || 2 * z >= fz) continue;
    const std::int64_t fs = 2 * x + fx * (2 * y + fy * 2 * std::int64_t(z));
    if (!(distance2[std::size_t(fs)] <= inner2)) continue;
    const std::int32_t f = fine_->unknownOfSample[std::size_t(fs)];
    if (f < 0) continue;
    inner_.push_back(i);
    innerFine_.push_back(f);
    innerDirichlet.push_back({coarseSystem.sampleOfUnknown[std::size_t(i)], innerValues_.addRow(nullptr, nullptr, 0)});
  }
  if (inner_.empty()) return;
  harmonic::LaplaceSystemInput outerInput = coarseInput;
  for (const auto& d : innerDirichlet) outerInput.classes[std::size_t(d.sample)] = harmonic::SampleClass::Dirichlet;
  outerInput.dirichlet.insert(outerInput.dirichlet.end(), innerDirichlet.begin(), innerDirichlet.end());
  outer_ = std::make_unique<harmonic::LaplaceSystem>(harmonic::buildLaplaceSystem(outerInput));
  outerOfCoarse_.resize(std::size_t(coarseSystem.unknownCount));
  for (std::int32_t i = 0; i < coarseSystem.unknownCount; ++i)
    outerOfCoarse_[std::size_t(i)] = outer_->unknownOfSample[std::size_t(coarseSystem.sampleOfUnknown[std::size_t(i)])];
  fineSolver_ = std::make_unique<harmonic::Mgpcg>(*fine_, solverOptions);
  outerSolver_ = std::make_unique<harmonic::Mgpcg>(*outer_, solverOptions);
}

harmonic::SolveReport ReentrantPatch::improve(std::int32_t first, int lanes, double* x, double* values) const {
  harmonic::SolveReport report;
  if (empty()) return report;
  const std::size_t L = std::size_t(lanes);
  std::vector<double> ringValues(std::size_t(ringCount()) * L), innerSolution(inner_.size() * L);
  std::vector<double> bFine(std::size_t(fine_->unknownCount) * L), xFine(bFine.size());
  std::vector<double> bOuter(std::size_t(outer_->unknownCount) * L), xOuter(bOuter.size());
  // Coarse unknowns <-> outer unknowns (the inner samples have no outer unknown).
  const auto copyOuter = [&](double* coarse, double* outer, bool toOuter) {
    tbb::parallel_for(tbb::blocked_range<std::int32_t>(0, coarseSystem_.unknownCount, 4096), [&](const tbb::blocked_range<std::int32_t>& r) {
      for (std::int32_t i = r.begin(); i != r.end(); ++i) {
        const std::int32_t o = outerOfCoarse_[std::size_t(i)];
        if (o < 0) continue;
        double* c = coarse + std::size_t(i) * L;
        double* u = outer + std::size_t(o) * L;
        if (toOuter) std::copy_n(c, L, u);
        else std::copy_n(u, L, c);
      }
    });
  };
  for (int it = 0; it < options_.iterations; ++it) {
    valued_.evaluate(coarseSystem_, coarseValues_, first, lanes, x, values);
    tbb::parallel_for(tbb::blocked_range<std::int64_t>(0, ringCount(), 4096), [&](const tbb::blocked_range<std::int64_t>& r) {
      for (std::int64_t k = r.begin(); k != r.end(); ++k) {
        double* o = ringValues.data() + std::size_t(k) * L;
        std::fill(o, o + L, 0.0);
        for (std::int64_t e = ring_.start[std::size_t(k)]; e < ring_.start[std::size_t(k) + 1]; ++e) {
          const double* v = values + std::size_t(ring_.corner[std::size_t(e)]) * L;
          for (std::size_t l = 0; l < L; ++l) o[l] += ring_.weight[std::size_t(e)] * v[l];
        }
      }
    });
    fine_->assembleRhs(fineValues_, first, lanes, bFine.data());
    detail::addExtraTerms(*fine_, ringRowBase_, ringValues, lanes, bFine.data());
    const harmonic::SolveReport fineReport = fineSolver_->solve(bFine.data(), xFine.data(), lanes);
    for (std::size_t k = 0; k < inner_.size(); ++k)
      std::copy_n(xFine.data() + std::size_t(innerFine_[k]) * L, L, innerSolution.data() + k * L);
    outer_->assembleRhs(innerValues_, first, lanes, bOuter.data());
    detail::addExtraTerms(*outer_, innerRowBase_, innerSolution, lanes, bOuter.data());
    // Start from the current coarse solution: only the change near the patch is left to solve.
    copyOuter(x, xOuter.data(), true);
    harmonic::SolveControl warm;
    warm.initialGuess = true;
    report = outerSolver_->solve(bOuter.data(), xOuter.data(), lanes, warm);
    // A lane is as converged as the worse of its two solves (the bake reports the outer one's).
    for (int l = 0; l < lanes; ++l) harmonic::keepWorse(report.lanes[std::size_t(l)], fineReport.lanes[std::size_t(l)]);
    copyOuter(x, xOuter.data(), false);
    for (std::size_t k = 0; k < inner_.size(); ++k)
      std::copy_n(innerSolution.data() + k * L, L, x + std::size_t(inner_[k]) * L);
  }
  return report;
}

}  // namespace cagebake
