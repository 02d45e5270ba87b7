#include "verify_bake_defects.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <openvdb/io/File.h>

#include <cmath>

#include "cagebake/grids/bake_file_vdb.h"
#include "cagebake/grids/cage.h"

namespace cagebake_cli_test {

void plantBakeDefect(const std::string& in, const std::string& out, DefectSpec& spec) {
  cagebake::initializeOpenVdb();
  cagebake::BakeMetadata meta = cagebake::readBakeMetadata(in);
  openvdb::io::File file(in);
  file.setCopyMaxBytes(0);
  file.open(false);
  openvdb::GridPtrVecPtr grids = file.getGrids();
  file.close();
  const std::size_t V = meta.cageVertices.size();
  const auto gridName = [&](std::size_t vertex, int level) {
    const std::string base = cagebake::weightGridName(vertex, V);
    return level < 0 ? base : cagebake::levelGridName(base, level);
  };
  const auto findFloat = [&](const std::string& name) {
    openvdb::FloatGrid::Ptr out;
    for (const auto& g : *grids)
      if (g->getName() == name) out = openvdb::gridPtrCast<openvdb::FloatGrid>(g);
    return out;
  };
  const std::string name = gridName(spec.vertex, spec.kind == BakeDefect::BreakInterface ? 0 : spec.level);
  openvdb::FloatGrid::Ptr target = findFloat(name);
  ASSERT_TRUE(target) << "no grid " << name << " in " << in;

  switch (spec.kind) {
    case BakeDefect::ScaleGrid:
      for (auto it = target->tree().beginValueOn(); it; ++it) it.setValue(float(*it * spec.factor));
      break;
    case BakeDefect::SetValue: {
      std::array<int, 3> c = spec.sample;
      if (c[0] < 0)
        for (int a = 0; a < 3; ++a) c[std::size_t(a)] = meta.layout.dims[std::size_t(a)] / 2;
      target->getAccessor().setValue(openvdb::Coord(c[0], c[1], c[2]), float(spec.value));
      break;
    }
    case BakeDefect::ScaleBandValue: {
      openvdb::FloatGrid::Ptr sdf;
      for (const auto& g : *grids)
        if (g->getName() == cagebake::kSignedDistanceGridName) sdf = openvdb::gridPtrCast<openvdb::FloatGrid>(g);
      ASSERT_TRUE(sdf) << "no cage.sdf in " << in;
      const auto sdfAccessor = sdf->getConstAccessor();
      openvdb::Coord best;
      float largest = -1.0f;
      // Beside an interior sample (cage.sdf < 0 among its 26 neighbours): a sample trilinear
      // sampling reads for points inside the cage. Leaf order: deterministic.
      const auto besideInterior = [&](const openvdb::Coord& c) {
        for (int dz = -1; dz <= 1; ++dz)
          for (int dy = -1; dy <= 1; ++dy)
            for (int dx = -1; dx <= 1; ++dx)
              if (sdfAccessor.getValue(c.offsetBy(dx, dy, dz)) < 0.0f) return true;
        return false;
      };
      for (auto it = target->tree().cbeginValueOn(); it; ++it)
        if (sdfAccessor.getValue(it.getCoord()) >= 0.0f && std::fabs(*it) > largest && besideInterior(it.getCoord()))
          largest = std::fabs(*it), best = it.getCoord();
      ASSERT_GT(largest, 0.0f) << "no exterior-band value in " << name;
      auto accessor = target->getAccessor();
      accessor.setValue(best, float(accessor.getValue(best) * spec.factor));
      spec.sample = {best.x(), best.y(), best.z()};
      break;
    }
    case BakeDefect::MoveCageVertex:
    case BakeDefect::StaleFingerprint: {
      cagebake::Vec3& v = meta.cageVertices[spec.vertex];
      v = v + cagebake::Vec3{spec.offset[0], spec.offset[1], spec.offset[2]};
      if (spec.kind == BakeDefect::MoveCageVertex) meta.cageFingerprint = cagebake::cageFingerprint(meta.cageVertices, meta.cageTriangles);
      break;
    }
    case BakeDefect::ScaleLargestValue: {
      openvdb::Coord best;
      float largest = -1.0f;
      for (auto it = target->tree().cbeginValueOn(); it; ++it)
        if (std::fabs(*it) > largest) largest = std::fabs(*it), best = it.getCoord();
      ASSERT_GT(largest, 0.0f) << "no value in " << name;
      auto accessor = target->getAccessor();
      accessor.setValue(best, float(accessor.getValue(best) * spec.factor));
      const int scale = spec.level > 0 ? 1 << spec.level : 1;
      spec.sample = {best.x() * scale, best.y() * scale, best.z() * scale};
      break;
    }
    case BakeDefect::BreakInterface: {
      // A parallelogram of cage vertices: v_a + v_d = v_b + v_c.
      std::array<std::size_t, 4> q{};
      bool found = false;
      const auto& v = meta.cageVertices;
      for (std::size_t a = 0; a < V && !found; ++a)
        for (std::size_t b = 0; b < V && !found; ++b)
          for (std::size_t c = b + 1; c < V && !found; ++c)
            for (std::size_t d = a + 1; d < V && !found; ++d) {
              if (a == b || a == c || d == b || d == c) continue;
              const cagebake::Vec3 e = v[a] + v[d] - v[b] - v[c];
              if (std::fabs(e.x) + std::fabs(e.y) + std::fabs(e.z) < 1e-12) q = {a, b, c, d}, found = true;
            }
      ASSERT_TRUE(found) << "the cage has no parallelogram of vertices";
      openvdb::MaskGrid::Ptr leaves;
      for (const auto& g : *grids)
        if (g->getName() == cagebake::leafMaskGridName(1)) leaves = openvdb::gridPtrCast<openvdb::MaskGrid>(g);
      ASSERT_TRUE(leaves) << "no leaves_level_1 in " << in;
      const auto leafAccessor = leaves->getConstAccessor();
      const auto onLeaf = [&](const openvdb::Coord& p) {  // p in the closed box of a level-1 leaf
        int lo[3], hi[3];
        for (int a = 0; a < 3; ++a) hi[a] = p[a] >> 1, lo[a] = (p[a] & 1) ? hi[a] : hi[a] - 1;
        for (int z = lo[2]; z <= hi[2]; ++z)
          for (int y = lo[1]; y <= hi[1]; ++y)
            for (int x = lo[0]; x <= hi[0]; ++x)
              if (leafAccessor.isValueOn(openvdb::Coord(x, y, z))) return true;
        return false;
      };
      std::array<openvdb::FloatGrid::Ptr, 4> g;
      for (int k = 0; k < 4; ++k) g[std::size_t(k)] = findFloat(gridName(q[std::size_t(k)], 0));
      openvdb::Coord node;
      bool hanging = false;
      for (auto it = g[0]->tree().cbeginValueOn(); it && !hanging; ++it) {
        const openvdb::Coord p = it.getCoord();
        if (((p.x() & 1) || (p.y() & 1) || (p.z() & 1)) && onLeaf(p)) node = p, hanging = true;
      }
      ASSERT_TRUE(hanging) << "no hanging node of level 0 on a level-1 leaf in " << in;
      const double sign[4] = {1.0, -1.0, -1.0, 1.0};
      for (int k = 0; k < 4; ++k) {
        auto accessor = g[std::size_t(k)]->getAccessor();
        accessor.setValue(node, float(double(accessor.getValue(node)) + sign[k] * spec.factor));
        cagebake::setGridChecksum(*g[std::size_t(k)]);
      }
      spec.sample = {node.x(), node.y(), node.z()};
      break;
    }
    case BakeDefect::MissedTolerance: {
      const double residual = spec.factor * meta.residualTarget;
      meta.maxResidual = residual;
      nlohmann::json stats = nlohmann::json::parse(meta.statsJson);
      stats["residual_max"] = residual;
      stats["residual_per_vertex"][spec.vertex] = residual;
      meta.statsJson = stats.dump();
      break;
    }
  }
  cagebake::setGridChecksum(*target);
  cagebake::writeBakeFile(out, meta, *grids);
}

}  // namespace cagebake_cli_test
