#include "verify_bake_defects.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <openvdb/io/File.h>

#include "cagebake/grids/bake_file_vdb.h"
#include "cagebake/grids/cage.h"

namespace cagebake_cli_test {

void plantBakeDefect(const std::string& in, const std::string& out, const DefectSpec& spec) {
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
