// Interior control handles in the adaptive bake (bake/src/sparse_handles.h, docs/handles.md
// "Adaptive bakes"): on the sparse voxelisation the handle samples, their value rows and the
// classes are the dense (uniform) bake's, bitwise; the layout built on them has only level-0
// leaves within its band around every handle sample; BlockClasses::set stores a uniform block.
#include <gtest/gtest.h>

#include "adaptive_layout.h"
#include "cagebake/bake/bake_domain.h"
#include "cagebake/bake/cage_voxelizer.h"
#include "cagebake/bake/control_handles.h"
#include "sparse_checks.h"
#include "sparse_handles.h"
#include "sparse_voxelizer.h"
#include "test_cages.h"

namespace cagebake {
namespace {

using harmonic::SampleClass;

using testing::sameBits;

// A cube [0, 2]^3 (the unit cube scaled) with a point handle and a 3-vertex polyline.
struct HandleCube {
  Cage cage;
  ControlHandles handles;
  Cage control;
};

HandleCube handleCube() {
  HandleCube s;
  s.cage = makeCage(testing::transformed(testing::cubeMesh(), 2.0, Vec3(0, 0, 0), Vec3(0, 0, 0)), "cube");
  s.handles.vertices = {{0.6, 0.7, 1.0}, {1.1, 1.2, 0.8}, {1.4, 1.0, 1.3}, {1.5, 1.5, 1.1}};
  s.handles.points = {0};
  s.handles.polylines = {{1, 2, 3}};
  s.control = makeControlCage(s.cage, s.handles);
  return s;
}

TEST(SparseHandles, SamplesRowsAndClassesAreTheDenseBakesBitwise) {
  HandleCube s = handleCube();
  // 37: dims not a multiple of 8, so some stored blocks stick out of the grid.
  const BakeDomain d = makeBakeDomain(s.control, 37);
  checkControlHandles(s.cage, s.handles, d.voxelSize, "h.json");
  CageVoxelization dense = voxelizeCage(s.control, d);
  SparseCageVoxelization sparse = voxelizeCageSparse(s.control, d);
  const std::int64_t blocksBefore = sparse.classes.surfaceBlocks();
  double minDense = 1.0, minSparse = 1.0;
  const std::int64_t nd = addHandleSamples(s.control, s.handles, dense, "h.json", minDense);
  const std::int64_t ns = addHandleSamplesSparse(s.control, s.handles, sparse, "h.json", minSparse);
  ASSERT_GT(nd, 0);
  EXPECT_EQ(ns, nd);
  EXPECT_TRUE(sameBits(minSparse, minDense));
  EXPECT_LT(minDense, 0.0);  // MVC(s) - MVC(p) has entries of both signs
  EXPECT_GT(sparse.classes.surfaceBlocks(), blocksBefore);  // the handles' blocks were uniform (deep inside)
  ASSERT_EQ(sparse.dirichlet.size(), dense.system.dirichlet.size());
  for (std::size_t k = 0; k < sparse.dirichlet.size(); ++k) {
    EXPECT_EQ(sparse.dirichlet[k].sample, dense.system.dirichlet[k].sample);
    EXPECT_EQ(sparse.dirichlet[k].valueRow, dense.system.dirichlet[k].valueRow);
  }
  const auto& a = sparse.boundaryValues;
  const auto& b = dense.boundaryValues;
  ASSERT_EQ(a.rowStart, b.rowStart);
  ASSERT_EQ(a.column, b.column);
  for (std::size_t e = 0; e < a.value.size(); ++e) ASSERT_TRUE(sameBits(a.value[e], b.value[e])) << e;
  EXPECT_EQ(testing::classMismatches(sparse.classes, dense.system.classes, d), 0);
  EXPECT_EQ(sparse.classes.count(SampleClass::Dirichlet), nd);
}

TEST(SparseHandles, LayoutKeepsLevelZeroInTheBandAroundHandleSamples) {
  HandleCube s = handleCube();
  const BakeDomain d = makeBakeDomain(s.control, 64);
  checkControlHandles(s.cage, s.handles, d.voxelSize, "h.json");
  SparseCageVoxelization vox = voxelizeCageSparse(s.control, d);
  double minValue = 0.0;
  addHandleSamplesSparse(s.control, s.handles, vox, "h.json", minValue);
  harmonic::AdaptiveLayoutOptions lo;
  lo.maxLevels = 4;
  lo.bandWidth = 4;
  const harmonic::AdaptiveLayout layout = harmonic::buildAdaptiveLayout(vox.input(), lo);
  std::int64_t coarse = 0;
  for (int l = 1; l < layout.levels(); ++l) coarse += layout.leaves[std::size_t(l)].size();
  EXPECT_GT(coarse, 0);  // a real adaptive layout: the cube's middle is coarse
  // Every active fine cell within the band (Chebyshev, cells) of a cell with a handle-sample corner
  // is a level-0 leaf (adaptive_layout.h rule (a)); so trilinear reads on a handle see level 0 only.
  std::int64_t checked = 0;
  for (const harmonic::DirichletSample& ds : vox.dirichlet) {
    std::int32_t i, j, k;
    d.coordinates(ds.sample, i, j, k);
    for (int z = k - 1 - lo.bandWidth; z <= k + lo.bandWidth; ++z)
      for (int y = j - 1 - lo.bandWidth; y <= j + lo.bandWidth; ++y)
        for (int x = i - 1 - lo.bandWidth; x <= i + lo.bandWidth; ++x) {
          bool active = false;  // a cell whose 8 corners are all handle samples is no leaf (not active)
          for (int c = 0; c < 8; ++c)
            active = active || vox.classes.at(x + (c & 1), y + ((c >> 1) & 1), z + (c >> 2)) == SampleClass::Unknown;
          ASSERT_EQ(harmonic::leafLevelOfFineCell(layout, x, y, z), active ? 0 : -1) << "cell " << x << " " << y << " " << z;
          checked += active;
        }
  }
  EXPECT_GT(checked, 0);
}

TEST(BlockClasses, SetStoresAUniformBlockFirst) {
  harmonic::BlockClasses bc;
  bc.dims = {10, 9, 8};
  bc.blocks = {2, 2, 1};
  bc.table.assign(4, -1 - int(SampleClass::Unknown));
  bc.set(9, 8, 7, SampleClass::Dirichlet);  // block (1, 1, 0), partly outside the grid
  EXPECT_EQ(bc.surfaceBlocks(), 1);
  EXPECT_EQ(bc.at(9, 8, 7), SampleClass::Dirichlet);
  EXPECT_EQ(bc.at(8, 8, 7), SampleClass::Unknown);
  EXPECT_EQ(bc.count(SampleClass::Dirichlet), 1);
  EXPECT_EQ(bc.count(SampleClass::Unknown), 10 * 9 * 8 - 1);  // the stored samples past dims are Outside
  bc.set(8, 8, 0, SampleClass::Dirichlet);  // same block: no second copy
  EXPECT_EQ(bc.surfaceBlocks(), 1);
  EXPECT_THROW(bc.set(10, 0, 0, SampleClass::Dirichlet), std::out_of_range);
}

}  // namespace
}  // namespace cagebake
