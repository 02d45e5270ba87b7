// Compares two .vdb files grid by grid: same grid names, and for every FloatGrid (except the ones
// named with --skip) the same active voxels with bitwise-equal values. Exit 0 when equal, 1 with
// the first difference otherwise. Used by tests/bench/adaptive_scale.sh to check that the sparse
// adaptive input gives the weight grids of the dense one (main's binary).
// Build: g++ -O2 -std=c++17 tests/bench/vdb_grids_equal.cpp -o build/vdb_grids_equal -lopenvdb -ltbb -lImath-3_1
#include <openvdb/openvdb.h>

#include <cstring>
#include <iostream>
#include <map>
#include <set>
#include <string>

int main(int argc, char** argv) {
  if (argc < 3) {
    std::cerr << "usage: vdb_grids_equal A.vdb B.vdb [--skip NAME]...\n";
    return 2;
  }
  std::set<std::string> skip;
  for (int i = 3; i + 1 < argc; i += 2)
    if (std::string(argv[i]) == "--skip") skip.insert(argv[i + 1]);
  openvdb::initialize();
  auto readAll = [](const char* path) {
    openvdb::io::File f(path);
    f.setCopyMaxBytes(0);
    f.open(false);
    std::map<std::string, openvdb::GridBase::Ptr> out;
    for (auto it = f.beginName(); it != f.endName(); ++it) out[*it] = f.readGrid(*it);
    return out;
  };
  const auto a = readAll(argv[1]), b = readAll(argv[2]);
  if (a.size() != b.size()) {
    std::cout << "grid counts differ: " << a.size() << " vs " << b.size() << "\n";
    return 1;
  }
  std::size_t compared = 0, voxels = 0;
  for (const auto& [name, ga] : a) {
    const auto it = b.find(name);
    if (it == b.end()) {
      std::cout << "grid " << name << " missing in " << argv[2] << "\n";
      return 1;
    }
    if (skip.count(name)) continue;
    auto fa = openvdb::gridPtrCast<openvdb::FloatGrid>(ga);
    auto fb = openvdb::gridPtrCast<openvdb::FloatGrid>(it->second);
    if (!fa || !fb) {
      if (ga->activeVoxelCount() != it->second->activeVoxelCount()) {
        std::cout << "grid " << name << ": active voxels " << ga->activeVoxelCount() << " vs " << it->second->activeVoxelCount() << "\n";
        return 1;
      }
      continue;
    }
    if (fa->activeVoxelCount() != fb->activeVoxelCount()) {
      std::cout << "grid " << name << ": active voxels " << fa->activeVoxelCount() << " vs " << fb->activeVoxelCount() << "\n";
      return 1;
    }
    auto acc = fb->getConstAccessor();
    for (auto v = fa->cbeginValueOn(); v; ++v) {
      float other;
      const bool on = acc.probeValue(v.getCoord(), other);
      const float mine = *v;
      if (!on || std::memcmp(&mine, &other, sizeof mine) != 0) {
        std::cout << "grid " << name << " differs at " << v.getCoord() << ": " << mine << " vs " << other << (on ? "" : " (inactive)") << "\n";
        return 1;
      }
      ++voxels;
    }
    ++compared;
  }
  std::cout << "equal: " << compared << " grids, " << voxels << " active voxels compared bitwise";
  if (!skip.empty()) std::cout << " (skipped:";
  for (const auto& s : skip) std::cout << " " << s;
  std::cout << (skip.empty() ? "" : ")") << "\n";
  return 0;
}
