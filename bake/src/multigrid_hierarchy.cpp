// Building the multigrid level hierarchy (multigrid_hierarchy.h).
#include "multigrid_hierarchy.h"

#include <utility>

namespace cagebake::harmonic::multigrid {
namespace {

// The coarse cells of a 2x2x2 coarsening, over the coarse level's (dense) box: cell index of a
// coarse coordinate, -1 where no fine cell falls.
class CoarseIndex {
 public:
  explicit CoarseIndex(const std::int32_t dims[3]) : dx_(dims[0]), dy_(dims[1]), dz_(dims[2]), map_(std::size_t(dx_ * dy_ * dz_), -1) {}
  std::int64_t flat(std::int64_t x, std::int64_t y, std::int64_t z) const { return x + dx_ * (y + dy_ * z); }
  std::int32_t lookup(std::int64_t x, std::int64_t y, std::int64_t z) const {
    if (x < 0 || y < 0 || z < 0 || x >= dx_ || y >= dy_ || z >= dz_) return -1;
    return map_[std::size_t(flat(x, y, z))];
  }
  // Marks the parents of the fine level's cells, then numbers them in flat order into `coarse`
  // (its n and coord).
  void number(const MultigridLevel& fine, MultigridLevel& coarse) {
    for (std::int32_t i = 0; i < fine.n; ++i) {
      const std::int32_t* fc = &fine.coord[3 * std::size_t(i)];
      map_[std::size_t(flat(fc[0] >> 1, fc[1] >> 1, fc[2] >> 1))] = 0;
    }
    for (std::int64_t s = 0; s < std::int64_t(map_.size()); ++s) {
      if (map_[std::size_t(s)] < 0) continue;
      map_[std::size_t(s)] = coarse.n++;
      coarse.coord.push_back(static_cast<std::int32_t>(s % dx_));
      coarse.coord.push_back(static_cast<std::int32_t>((s / dx_) % dy_));
      coarse.coord.push_back(static_cast<std::int32_t>(s / (dx_ * dy_)));
    }
  }

 private:
  std::int64_t dx_, dy_, dz_;
  std::vector<std::int32_t> map_;
};

std::unique_ptr<MultigridLevel> finestLevel(const LaplaceSystem& system) {
  auto top = std::make_unique<MultigridLevel>();
  top->n = system.unknownCount;
  top->dims[0] = system.nx;
  top->dims[1] = system.ny;
  top->dims[2] = system.nz;
  top->nbr = system.neighbours.data();
  top->diag = system.diagonal.data();
  top->off = 1.0;
  top->coord.resize(std::size_t(top->n) * 3);
  for (std::int32_t i = 0; i < top->n; ++i)
    system.coordinates(i, top->coord[3 * std::size_t(i)], top->coord[3 * std::size_t(i) + 1], top->coord[3 * std::size_t(i) + 2]);
  return top;
}

// The plain 7-point stencil scaled to the coarse spacing (A = 4^-l (6 I - adjacency)), zero
// Dirichlet outside.
void plainStencil(const MultigridLevel& fine, const CoarseIndex& index, MultigridLevel& c) {
  c.off = fine.off * 0.25;
  c.ownNbr.resize(std::size_t(c.n) * 6);
  c.ownDiag.assign(std::size_t(c.n), 6.0 * c.off);
  static constexpr int kStep[6][3] = {{-1, 0, 0}, {1, 0, 0}, {0, -1, 0}, {0, 1, 0}, {0, 0, -1}, {0, 0, 1}};
  for (std::int32_t I = 0; I < c.n; ++I) {
    const std::int32_t* cc = &c.coord[3 * std::size_t(I)];
    for (int d = 0; d < 6; ++d)
      c.ownNbr[6 * std::size_t(I) + d] = index.lookup(cc[0] + kStep[d][0], cc[1] + kStep[d][1], cc[2] + kStep[d][2]);
  }
  c.nbr = c.ownNbr.data();
  c.diag = c.ownDiag.data();
}

// The trilinear parents of each fine cell (fine.parent) and the transposed gather lists
// (c.childStart, child, childSlot), in fine-cell order.
void transfers(MultigridLevel& f, const CoarseIndex& index, MultigridLevel& c) {
  f.parent.resize(std::size_t(f.n) * 8);
  std::vector<std::int64_t> count(std::size_t(c.n) + 1, 0);
  for (std::int32_t i = 0; i < f.n; ++i) {
    const std::int32_t* fc = &f.coord[3 * std::size_t(i)];
    const int side[3] = {(fc[0] & 1) ? 1 : -1, (fc[1] & 1) ? 1 : -1, (fc[2] & 1) ? 1 : -1};
    for (int k = 0; k < 8; ++k) {
      const std::int32_t P = index.lookup((fc[0] >> 1) + ((k & 1) ? side[0] : 0), (fc[1] >> 1) + ((k & 2) ? side[1] : 0),
                                          (fc[2] >> 1) + ((k & 4) ? side[2] : 0));
      f.parent[8 * std::size_t(i) + k] = P;
      if (P >= 0) ++count[std::size_t(P) + 1];
    }
  }
  for (std::int32_t I = 0; I < c.n; ++I) count[std::size_t(I) + 1] += count[I];
  c.childStart = count;
  c.child.resize(std::size_t(count.back()));
  c.childSlot.resize(std::size_t(count.back()));
  for (std::int32_t i = 0; i < f.n; ++i)
    for (int k = 0; k < 8; ++k) {
      const std::int32_t P = f.parent[8 * std::size_t(i) + k];
      if (P < 0) continue;
      const std::int64_t at = count[P]++;
      c.child[at] = i;
      c.childSlot[at] = static_cast<std::uint8_t>(k);
    }
}

// Boundary terms on the coarse level: E = A_f - (plain 7-point part) is diagonal and >= 0 (sum
// over cuts of 1/theta - 1, then what coarser levels add); the coarse diagonal gets weight x
// diag(R E P) = sum over children of weight x w_k^2 / 8 x E_child.
void coarseBoundaryTerms(const MultigridLevel& f, double weight, MultigridLevel& c) {
  if (!(weight > 0.0)) return;
  for (std::int32_t I = 0; I < c.n; ++I) {
    double excess = 0.0;
    for (std::int64_t q = c.childStart[I]; q < c.childStart[std::size_t(I) + 1]; ++q) {
      const double w = kParentWeight[c.childSlot[q]];
      excess += w * w * 0.125 * (f.diag[c.child[q]] - 6.0 * f.off);
    }
    c.ownDiag[I] += weight * excess;
  }
}

// The boundary cells (a missing neighbour) and the colour classes of a level (needs coord).
void classifyCells(MultigridLevel& lv) {
  for (std::int32_t i = 0; i < lv.n; ++i) {
    const std::int32_t* c = &lv.coord[3 * std::size_t(i)];
    const int colour = (c[0] + c[1] + c[2]) & 1;
    lv.colour[colour].push_back(i);
    for (int d = 0; d < 6; ++d)
      if (lv.nbr[6 * std::size_t(i) + d] < 0) {
        lv.boundary.push_back(i);
        lv.boundaryColour[colour].push_back(i);
        break;
      }
  }
}

// The next coarser level of f (whose transfers it fills in); f's coord is then released.
std::unique_ptr<MultigridLevel> coarsen(MultigridLevel& f, double coarseBoundaryWeight) {
  auto c = std::make_unique<MultigridLevel>();
  for (int a = 0; a < 3; ++a) c->dims[a] = (f.dims[a] + 1) / 2;
  CoarseIndex index(c->dims);
  index.number(f, *c);
  plainStencil(f, index, *c);
  transfers(f, index, *c);
  coarseBoundaryTerms(f, coarseBoundaryWeight, *c);
  classifyCells(f);
  f.coord.clear();  // not needed below the next level; keep memory down
  f.coord.shrink_to_fit();
  return c;
}

// The V-cycle's single-precision copies of a level's operator and the smoother's scaled inverse
// diagonal.
void roundForVcycle(MultigridLevel& lv, double relaxation) {
  lv.wInvDiag.resize(std::size_t(lv.n));
  lv.diagV.resize(std::size_t(lv.n));
  lv.offV = static_cast<VReal>(lv.off);
  for (std::int32_t i = 0; i < lv.n; ++i) {
    lv.wInvDiag[i] = static_cast<VReal>(relaxation / lv.diag[i]);
    lv.diagV[i] = static_cast<VReal>(lv.diag[i]);
  }
}

}  // namespace

MultigridHierarchy::MultigridHierarchy(const LaplaceSystem& system, const HierarchyOptions& options) {
  levels_.push_back(finestLevel(system));
  while (levels_.back()->n > options.maxCoarsestUnknowns) {
    MultigridLevel& f = *levels_.back();
    if (f.dims[0] == 1 && f.dims[1] == 1 && f.dims[2] == 1) break;
    levels_.push_back(coarsen(f, options.coarseBoundaryWeight));
  }
  classifyCells(*levels_.back());
  for (auto& lv : levels_) roundForVcycle(*lv, options.relaxation);
  levels_.back()->coord.clear();
  levels_.back()->coord.shrink_to_fit();
}

std::size_t MultigridHierarchy::bytes() const {
  std::size_t b = 0;
  for (const auto& l : levels_) b += l->bytes();
  return b;
}

}  // namespace cagebake::harmonic::multigrid
