// BakeSamples: the OpenVDB-free sample table of a bake (harmonic_bake_file.h): coordinates,
// the boundary k-d tree and the nearest inside sample.
#include <algorithm>
#include <cmath>
#include <limits>

#include "cagebake/runtime/harmonic_bake_file.h"

namespace cagebake {
namespace {

struct Best {
  double distance2 = std::numeric_limits<double>::infinity();
  std::int64_t sample = std::numeric_limits<std::int64_t>::max();
  std::int64_t row = -1;

  void offer(double d2, std::int64_t s, std::int64_t r) {
    if (d2 < distance2 || (d2 == distance2 && s < sample)) {
      distance2 = d2;
      sample = s;
      row = r;
    }
  }
};

double squaredDistance(const std::array<std::int32_t, 3>& c, const Vec3& u) {
  const double dx = u.x - c[0], dy = u.y - c[1], dz = u.z - c[2];
  return dx * dx + dy * dy + dz * dz;
}

}  // namespace

std::array<std::int32_t, 3> BakeSamples::coordinates(std::int64_t row) const {
  const auto c = layout.index().ijk(rowSample[std::size_t(row)]);
  return {std::int32_t(c[0]), std::int32_t(c[1]), std::int32_t(c[2])};
}

void BakeSamples::buildBoundary() {
  boundaryRows.clear();
  for (std::size_t r = 0; r < rows(); ++r) {
    if (!rowInside[r]) continue;
    const auto c = coordinates(std::int64_t(r));
    bool boundary = false;
    for (int axis = 0; axis < 3 && !boundary; ++axis)
      for (int step = -1; step <= 1 && !boundary; step += 2) {
        auto n = c;
        n[std::size_t(axis)] += step;
        const std::int64_t nr = rowAt(n[0], n[1], n[2]);
        boundary = nr < 0 || !rowInside[std::size_t(nr)];
      }
    if (boundary) boundaryRows.push_back(std::int32_t(r));
  }
  // Balanced k-d tree in place: the node of [lo, hi) is its median mid, split on the axis of
  // largest extent; ties in the coordinate are ordered by row, so the layout is deterministic.
  boundaryCoords.resize(boundaryRows.size());
  boundaryAxis.assign(boundaryRows.size(), 0);
  std::vector<std::size_t> order(boundaryRows.size());
  for (std::size_t k = 0; k < order.size(); ++k) order[k] = k;
  std::vector<std::array<std::int32_t, 3>> coords(boundaryRows.size());
  for (std::size_t k = 0; k < coords.size(); ++k) coords[k] = coordinates(boundaryRows[k]);
  struct Range {
    std::size_t lo, hi;
  };
  std::vector<Range> stack{{0, order.size()}};
  while (!stack.empty()) {
    const Range r = stack.back();
    stack.pop_back();
    if (r.hi <= r.lo) continue;
    std::array<std::int32_t, 3> lo = coords[order[r.lo]], hi = lo;
    for (std::size_t k = r.lo; k < r.hi; ++k)
      for (int a = 0; a < 3; ++a) {
        lo[std::size_t(a)] = std::min(lo[std::size_t(a)], coords[order[k]][std::size_t(a)]);
        hi[std::size_t(a)] = std::max(hi[std::size_t(a)], coords[order[k]][std::size_t(a)]);
      }
    int axis = 0;
    for (int a = 1; a < 3; ++a)
      if (hi[std::size_t(a)] - lo[std::size_t(a)] > hi[std::size_t(axis)] - lo[std::size_t(axis)]) axis = a;
    const std::size_t mid = r.lo + (r.hi - r.lo) / 2;
    std::nth_element(order.begin() + std::ptrdiff_t(r.lo), order.begin() + std::ptrdiff_t(mid),
                     order.begin() + std::ptrdiff_t(r.hi), [&](std::size_t a, std::size_t b) {
                       const auto ca = coords[a][std::size_t(axis)], cb = coords[b][std::size_t(axis)];
                       return ca < cb || (ca == cb && boundaryRows[a] < boundaryRows[b]);
                     });
    boundaryAxis[mid] = std::uint8_t(axis);
    stack.push_back({r.lo, mid});
    stack.push_back({mid + 1, r.hi});
  }
  std::vector<std::int32_t> rowsOrdered(order.size());
  for (std::size_t k = 0; k < order.size(); ++k) {
    rowsOrdered[k] = boundaryRows[order[k]];
    boundaryCoords[k] = coords[order[k]];
  }
  boundaryRows = std::move(rowsOrdered);
}

std::int64_t BakeSamples::nearestInsideRow(const Vec3& u) const {
  Best best;
  // A nearest inside sample s is a corner of u's cell (then |u - s| <= 1/2 on every axis), or
  // it has an axis neighbour that is not inside: otherwise the neighbour one step towards u
  // along an axis where |u - s| > 1/2 would be an inside sample closer to u. So the corners
  // that are inside and the boundary samples (k-d tree) hold every candidate, ties included.
  const double fx = std::floor(u.x), fy = std::floor(u.y), fz = std::floor(u.z);
  if (fx >= -1 && fy >= -1 && fz >= -1 && fx < layout.dims[0] && fy < layout.dims[1] && fz < layout.dims[2])
    for (int c = 0; c < 8; ++c) {
      const std::int64_t r = rowAt(std::int32_t(fx) + (c & 1), std::int32_t(fy) + ((c >> 1) & 1), std::int32_t(fz) + (c >> 2));
      if (r >= 0 && rowInside[std::size_t(r)]) best.offer(squaredDistance(coordinates(r), u), rowSample[std::size_t(r)], r);
    }
  if (boundaryRows.empty()) return best.row;
  struct Node {
    std::size_t lo, hi;
    double bound;  // a lower bound of the squared distance to the node's points
  };
  Node stack[128];
  int top = 0;
  stack[top++] = {0, boundaryRows.size(), 0.0};
  while (top > 0) {
    const Node n = stack[--top];
    if (n.hi <= n.lo || n.bound > best.distance2) continue;
    const std::size_t mid = n.lo + (n.hi - n.lo) / 2;
    const auto& c = boundaryCoords[mid];
    const std::int64_t row = boundaryRows[mid];
    best.offer(squaredDistance(c, u), rowSample[std::size_t(row)], row);
    const int axis = boundaryAxis[mid];
    const double diff = u[axis] - double(c[std::size_t(axis)]);
    const Node nearSide = diff < 0 ? Node{n.lo, mid, n.bound} : Node{mid + 1, n.hi, n.bound};
    // The far side's points are at least |diff| away (kept on equality: ties by sample index).
    const double far = std::max(n.bound, diff * diff);
    const Node farSide = diff < 0 ? Node{mid + 1, n.hi, far} : Node{n.lo, mid, far};
    if (far <= best.distance2) stack[top++] = farSide;
    stack[top++] = nearSide;  // popped first
  }
  return best.row;
}

std::size_t BakeSamples::bytes() const {
  return blockSlot.size() * sizeof(std::int32_t) + slotRow.size() * sizeof(std::int32_t) +
         slotSdf.size() * sizeof(float) + slotCellCut.size() + rowSample.size() * sizeof(std::int64_t) + rowSample.size() * vertexCount * sizeof(float) +
         rowInside.size() + boundaryRows.size() * (sizeof(std::int32_t) + 3 * sizeof(std::int32_t) + 1) + coarseBytes();
}

std::size_t BakeSamples::coarseBytes() const {
  std::size_t n = 0;
  for (const BakeLevel& level : coarseLevels) n += level.bytes();
  return n;
}

}  // namespace cagebake
