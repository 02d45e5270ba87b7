// OpenVDB Poisson baseline (openvdb_poisson_baseline.h). The only translation unit of the
// harmonic benchmark that includes OpenVDB's tools headers.
#include "openvdb_poisson_baseline.h"

#include <openvdb/openvdb.h>
#include <openvdb/math/ConjGradient.h>
#include <openvdb/tools/PoissonSolver.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <memory>
#include <stdexcept>

namespace cagebake::bench {
namespace {

using openvdb::Coord;
namespace pcg = openvdb::math::pcg;
namespace poisson = openvdb::tools::poisson;
using harmonic::BoundaryValues;
using harmonic::LaplaceSystem;
using harmonic::SampleClass;

double secondsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// g of value row `row` for one column (a CSR row has <= 3 entries).
double valueAt(const BoundaryValues& values, std::int32_t row, std::int32_t column) {
  for (std::int64_t e = values.rowStart[row]; e < values.rowStart[std::size_t(row) + 1]; ++e)
    if (values.column[e] == column) return values.value[e];
  return 0.0;
}

int directionOf(const Coord& from, const Coord& to) {
  const Coord d = to - from;
  if (d.x() == -1) return 0;
  if (d.x() == 1) return 1;
  if (d.y() == -1) return 2;
  if (d.y() == 1) return 3;
  if (d.z() == -1) return 4;
  return 5;
}

// The Gibou boundary rows in OpenVDB's sign convention (diagonal -6, +1 off the diagonal):
// called for each neighbour of an active voxel that is not active itself.
struct GibouBoundaryOp {
  using ValueType = poisson::LaplacianMatrix::ValueType;
  const LaplaceSystem* system;
  const std::int64_t* termOf;  // #U x 6: index of the boundary term of (unknown, direction), -1 if coupled
  const BoundaryValues* values;
  std::int32_t column;         // the vertex whose source is assembled (the first solved one)
  std::atomic<std::int64_t>* anomalies;

  void operator()(const Coord& ijk, const Coord& neighbor, ValueType& source, ValueType& diagonal) const {
    const std::int64_t s = ijk.x() + std::int64_t(system->nx) * (ijk.y() + std::int64_t(system->ny) * ijk.z());
    const std::int32_t i = system->unknownOfSample[std::size_t(s)];
    const std::int64_t t = i < 0 ? -1 : termOf[std::size_t(i) * 6 + std::size_t(directionOf(ijk, neighbor))];
    if (t < 0) {
      anomalies->fetch_add(1);
      return;
    }
    const double w = system->termWeight[std::size_t(t)];  // 1/theta for a cut, 1 for a Dirichlet neighbour
    diagonal -= w;
    source -= w * valueAt(*values, system->termRow[std::size_t(t)], column);
  }
};

}  // namespace

VdbPoissonResult solveWithOpenVdbPoisson(const LaplaceSystem& sys, const BoundaryValues& values,
                                         const std::vector<int>& vertices, const std::vector<int>& keep,
                                         const VdbPoissonOptions& options, std::vector<double>& kept) {
  openvdb::initialize();
  VdbPoissonResult result;
  const std::int32_t n = sys.unknownCount;
  result.unknowns = n;
  if (n == 0 || vertices.empty()) return result;
  const std::int64_t nx = sys.nx, ny = sys.ny, nz = sys.nz;
  static const int kOffset[6][3] = {{-1, 0, 0}, {1, 0, 0}, {0, -1, 0}, {0, 1, 0}, {0, 0, -1}, {0, 0, 1}};
  const auto neighbourSample = [&](std::int32_t x, std::int32_t y, std::int32_t z, int d) -> std::int64_t {
    const std::int64_t a = x + kOffset[d][0], b = y + kOffset[d][1], c = z + kOffset[d][2];
    if (a < 0 || b < 0 || c < 0 || a >= nx || b >= ny || c >= nz) return -1;
    return a + nx * (b + ny * c);
  };

  // Boundary term of each (unknown, direction): the system pushes exactly one term, in direction
  // order, for every direction without coupling (a cut, or a Dirichlet neighbour).
  std::vector<std::int64_t> termOf(std::size_t(n) * 6, -1);
  std::vector<char> thinWall(std::size_t(n) * 6, 0);  // cut, but the neighbour is an Unknown sample
  for (std::int32_t i = 0; i < n; ++i) {
    std::int64_t t = sys.termStart[std::size_t(i)];
    std::int32_t x, y, z;
    sys.coordinates(i, x, y, z);
    for (int d = 0; d < 6; ++d) {
      if (sys.neighbours[std::size_t(i) * 6 + d] >= 0) continue;
      termOf[std::size_t(i) * 6 + d] = t++;
      const std::int64_t s = neighbourSample(x, y, z, d);
      if (s >= 0 && sys.classes[std::size_t(s)] == SampleClass::Unknown) {
        thinWall[std::size_t(i) * 6 + d] = 1;
        if (d & 1) ++result.thinWallSegments;  // each segment once, from its lower end
      }
    }
    if (t != sys.termStart[std::size_t(i) + 1]) throw std::logic_error("OpenVDB baseline: boundary terms out of step");
  }

  auto t0 = std::chrono::steady_clock::now();
  // Domain and interior mask (all six face neighbours active: OpenVDB's full-stencil rows).
  openvdb::BoolTree domain(false), interior(false);
  {
    openvdb::tree::ValueAccessor<openvdb::BoolTree> dom(domain), in(interior);
    for (std::int32_t i = 0; i < n; ++i) {
      std::int32_t x, y, z;
      sys.coordinates(i, x, y, z);
      dom.setValueOn(Coord(x, y, z), true);
      bool all = true;
      for (int d = 0; d < 6 && all; ++d) {
        const std::int64_t s = neighbourSample(x, y, z, d);
        all = s >= 0 && sys.classes[std::size_t(s)] == SampleClass::Unknown;
      }
      if (all) in.setValueOn(Coord(x, y, z), true);
    }
  }
  const openvdb::Int32Tree::Ptr index = poisson::createIndexTree(domain);
  std::vector<std::int32_t> unknownOfRow(std::size_t(n), -1), rowOfUnknown(std::size_t(n), -1);
  for (auto it = index->cbeginValueOn(); it; ++it) {
    const Coord c = it.getCoord();
    const std::int64_t s = c.x() + nx * (c.y() + ny * std::int64_t(c.z()));
    const std::int32_t u = sys.unknownOfSample[std::size_t(s)];
    const std::int32_t row = *it;
    if (u < 0 || row < 0 || row >= n) throw std::logic_error("OpenVDB baseline: index tree does not match the unknowns");
    unknownOfRow[std::size_t(row)] = u;
    rowOfUnknown[std::size_t(u)] = row;
  }

  std::atomic<std::int64_t> anomalies{0};
  const GibouBoundaryOp op{&sys, termOf.data(), &values, vertices.front(), &anomalies};
  pcg::Vector<double> source(pcg::SizeType(n), 0.0);
  poisson::LaplacianMatrix::Ptr laplacian =
      poisson::createISLaplacianWithBoundaryConditions(*index, interior, op, source, /*staggered=*/true);
  laplacian->scale(-1.0);  // negative definite as built: solve -L x = -source
  // The factorisation serves only the build-once path (the one-call API makes its own).
  pcg::Preconditioner<double>::Ptr precond;
  if (!options.perVertexApi) {
    precond.reset(new pcg::IncompleteCholeskyPreconditioner<poisson::LaplacianMatrix>(*laplacian));
    if (!precond->isValid()) {
      result.incompleteCholesky = false;
      precond.reset(new pcg::JacobiPreconditioner<poisson::LaplacianMatrix>(*laplacian));
    }
  }
  result.setupSeconds = secondsSince(t0);
  result.anomalies = anomalies.load();

  // Right-hand sides by vertex: the same terms as the functor's (thin-wall cuts dropped), in
  // CSR by column: for column c, (row, coefficient) pairs.
  const std::int32_t columns = values.columns;
  std::vector<std::int64_t> colStart(std::size_t(columns) + 1, 0);
  for (std::int32_t i = 0; i < n; ++i)
    for (int d = 0; d < 6; ++d) {
      const std::int64_t t = termOf[std::size_t(i) * 6 + d];
      if (t < 0 || thinWall[std::size_t(i) * 6 + d]) continue;
      const std::int32_t r = sys.termRow[std::size_t(t)];
      for (std::int64_t e = values.rowStart[r]; e < values.rowStart[std::size_t(r) + 1]; ++e)
        ++colStart[std::size_t(values.column[e]) + 1];
    }
  for (std::int32_t c = 0; c < columns; ++c) colStart[std::size_t(c) + 1] += colStart[std::size_t(c)];
  std::vector<std::int32_t> entryRow(std::size_t(colStart.back()));
  std::vector<double> entryValue(std::size_t(colStart.back()));
  {
    std::vector<std::int64_t> fill(colStart.begin(), colStart.end() - 1);
    for (std::int32_t i = 0; i < n; ++i)
      for (int d = 0; d < 6; ++d) {
        const std::int64_t t = termOf[std::size_t(i) * 6 + d];
        if (t < 0 || thinWall[std::size_t(i) * 6 + d]) continue;
        const std::int32_t r = sys.termRow[std::size_t(t)];
        const double w = sys.termWeight[std::size_t(t)];
        for (std::int64_t e = values.rowStart[r]; e < values.rowStart[std::size_t(r) + 1]; ++e) {
          const std::size_t k = std::size_t(fill[std::size_t(values.column[e])]++);
          entryRow[k] = rowOfUnknown[std::size_t(i)];
          entryValue[k] = w * values.value[e];
        }
      }
  }

  pcg::Vector<double> b(pcg::SizeType(n), 0.0), x(pcg::SizeType(n), 0.0);
  pcg::State termination = pcg::terminationDefaults<double>();
  termination.iterations = options.maxIterations;
  termination.relativeError = options.relativeTolerance;
  openvdb::util::NullInterrupter interrupter;
  kept.assign(std::size_t(n) * keep.size(), 0.0);
  // The functor's source (first vertex) against our right-hand side from the same terms.
  for (std::int64_t k = colStart[std::size_t(vertices.front())]; k < colStart[std::size_t(vertices.front()) + 1]; ++k)
    b[pcg::SizeType(entryRow[std::size_t(k)])] += entryValue[std::size_t(k)];
  for (std::int32_t r = 0; r < n; ++r)
    result.sourceCheck = std::max(result.sourceCheck, std::abs(-source[pcg::SizeType(r)] - b[pcg::SizeType(r)]));
  if (options.perVertexApi) {
    // The user's domain: a zero source on every unknown (Laplace), built once.
    openvdb::DoubleTree zeroSource(0.0);
    zeroSource.topologyUnion(domain);
    for (std::size_t v = 0; v < vertices.size(); ++v) {
      const int column = vertices[v];
      t0 = std::chrono::steady_clock::now();
      pcg::State state = termination;
      const GibouBoundaryOp columnOp{&sys, termOf.data(), &values, column, &anomalies};
      const openvdb::DoubleTree::Ptr solution =
          poisson::solveWithBoundaryConditions(zeroSource, columnOp, state, interrupter, /*staggered=*/true);
      result.solveSeconds += secondsSince(t0);
      result.iterations.push_back(state.iterations);
      result.relativeError.push_back(state.relativeError);
      result.success.push_back(state.success ? 1 : 0);
      const openvdb::tree::ValueAccessor<const openvdb::DoubleTree> acc(*solution);
      for (std::size_t k = 0; k < keep.size(); ++k) {
        if (keep[k] != column) continue;
        for (std::int32_t u = 0; u < n; ++u) {
          std::int32_t cx, cy, cz;
          sys.coordinates(u, cx, cy, cz);
          kept[std::size_t(u) * keep.size() + k] = acc.getValue(Coord(cx, cy, cz));
        }
      }
    }
    result.anomalies = anomalies.load();
    return result;
  }
  for (std::size_t v = 0; v < vertices.size(); ++v) {
    const int column = vertices[v];
    t0 = std::chrono::steady_clock::now();
    b.fill(0.0);
    for (std::int64_t k = colStart[std::size_t(column)]; k < colStart[std::size_t(column) + 1]; ++k)
      b[pcg::SizeType(entryRow[std::size_t(k)])] += entryValue[std::size_t(k)];
    x.fill(0.0);
    const pcg::State state = pcg::solve(*laplacian, b, x, *precond, interrupter, termination);
    result.solveSeconds += secondsSince(t0);
    result.iterations.push_back(state.iterations);
    result.relativeError.push_back(state.relativeError);
    result.success.push_back(state.success ? 1 : 0);
    for (std::size_t k = 0; k < keep.size(); ++k) {
      if (keep[k] != column) continue;
      for (std::int32_t r = 0; r < n; ++r)
        kept[std::size_t(unknownOfRow[std::size_t(r)]) * keep.size() + k] = x[pcg::SizeType(r)];
    }
  }
  return result;
}

}  // namespace cagebake::bench
