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
  const std::string name = cagebake::weightGridName(spec.vertex, meta.cageVertices.size());
  openvdb::FloatGrid::Ptr target;
  for (const auto& g : *grids)
    if (g->getName() == name) target = openvdb::gridPtrCast<openvdb::FloatGrid>(g);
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
