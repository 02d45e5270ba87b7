// cagebake merge (merge_bake.h): partial bakes into the whole bake, bit for bit.
#include "cagebake/bake/merge_bake.h"

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <ctime>
#include <cstring>
#include <map>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "adaptive_checks.h"
#include "cagebake/bake/bake_writer.h"
#include "cagebake/bake/partial_bake.h"
#include "cagebake/grids/atomic_file.h"
#include "cagebake/grids/bake_file_vdb.h"
#include "cagebake/grids/error.h"
#include "cagebake/runtime/harmonic_bake_file_vdb.h"

namespace cagebake {
namespace {

double secondsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// Wall and process-CPU time since the last mark (all threads: CPU is what a loaded machine
// cannot inflate much).
class PhaseClock {
 public:
  void mark(std::vector<MergeResult::Phase>& out, const char* name) {
    const auto now = std::chrono::steady_clock::now();
    const std::clock_t cpu = std::clock();
    out.push_back({name, std::chrono::duration<double>(now - wall_).count(), double(cpu - cpu_) / CLOCKS_PER_SEC});
    wall_ = now;
    cpu_ = cpu;
  }

 private:
  std::chrono::steady_clock::time_point wall_ = std::chrono::steady_clock::now();
  std::clock_t cpu_ = std::clock();
};

struct Part {
  std::string path;
  BakeFileIndex index;
  nlohmann::json stats;      // its solver_stats
  nlohmann::json identity;   // its cagebake.part_bake
  PartialCheckSums::View checks;  // into index.metadata.partChecks, kept until the fold
  std::vector<openvdb::FloatGrid::Ptr> weights;  // its range's, in vertex order (decoded path only)
  openvdb::FloatGrid::Ptr sdf;                   // with vertex 0 only
  std::shared_ptr<BakePartTable> table;          // its part table (copying path only)
  bool adaptive() const { return index.metadata.formatVersion == kBakeFormatVersionAdaptive; }
  std::string range() const {
    return fmt::format("cage vertices {}-{}", index.metadata.partFirst, index.metadata.partLast);
  }
};

[[noreturn]] void bad(const Part& p, const std::string& what) { throw Error(ExitCode::DataError, p.path, p.range() + ": " + what); }

// f(0) .. f(n - 1) in parallel; then the exception of the lowest k that threw, if any (so the
// error reported does not depend on the threads).
template <class F>
void forEachPart(std::size_t n, const F& f) {
  std::vector<std::exception_ptr> failures(n);
  tbb::parallel_for(std::size_t(0), n, [&](std::size_t k) {
    try {
      f(k);
    } catch (...) {
      failures[k] = std::current_exception();
    }
  });
  for (const auto& e : failures)
    if (e) std::rethrow_exception(e);
}

// A version-2 part's grids in file order (adaptive_bake_file_vdb.h): per level its range's
// weight grids, then (with vertex 0) the level's leaf mask; cage.sdf last (with vertex 0).
std::vector<std::string> adaptivePartGridNames(const BakeMetadata& m) {
  const std::size_t V = m.cageVertices.size();
  std::vector<std::string> names;
  for (int k = 0; k < m.levels; ++k) {
    for (std::int64_t v = m.partFirst; v <= m.partLast; ++v) names.push_back(levelGridName(weightGridName(std::size_t(v), V), k));
    if (m.partFirst == 0) names.push_back(leafMaskGridName(k));
  }
  if (m.partFirst == 0) names.push_back(kSignedDistanceGridName);
  return names;
}

// The metadata, identity and statistics of one part; the grid table checked against its range.
Part indexPart(const std::string& path) {
  Part p;
  p.path = path;
  try {
    p.index = readBakeFileIndex(path);
  } catch (const Error& e) {  // a truncated or damaged grid table: name the range when the metadata has it
    BakeMetadata m;
    try {
      m = readBakeMetadata(path);
    } catch (const Error&) {
      throw e;
    }
    if (!m.partial) throw;
    throw Error(e.code(), path, fmt::format("cage vertices {}-{}: {}", m.partFirst, m.partLast, e.what()), e.hint());
  }
  const BakeMetadata& m = p.index.metadata;
  if (!m.partial)
    throw Error(ExitCode::DataError, path, "not a partial bake (a whole bake, or one without cagebake.part_* metadata)",
                "merge the files cagebake bake --vertices wrote");
  p.identity = nlohmann::json::parse(m.partBake, nullptr, false);
  p.stats = nlohmann::json::parse(m.statsJson, nullptr, false);
  if (p.identity.is_discarded() || p.stats.is_discarded()) bad(p, "unreadable part metadata (damaged file)");
  const std::size_t V = m.cageVertices.size();
  if (p.adaptive()) {  // exactly the grids of its range, in the writer's order
    const std::vector<std::string> names = adaptivePartGridNames(m);
    for (std::size_t g = 0; g < names.size(); ++g)
      if (g >= p.index.grids.size() || p.index.grids[g].name != names[g])
        bad(p, "has no grid " + names[g] + " where its range's grids are listed (incomplete or damaged part)");
    if (p.index.grids.size() != names.size()) bad(p, fmt::format("holds {} grids, expected {}", p.index.grids.size(), names.size()));
    return p;
  }
  std::size_t expected = std::size_t(m.partLast - m.partFirst + 1) + (m.partFirst == 0 ? 1 : 0);
  for (std::int64_t v = m.partFirst; v <= m.partLast; ++v) {
    const std::string name = weightGridName(std::size_t(v), V);
    if (std::none_of(p.index.grids.begin(), p.index.grids.end(), [&](const BakeGridEntry& e) { return e.name == name; }))
      bad(p, "has no grid " + name + " (incomplete or damaged part)");
  }
  if (m.partFirst == 0 && std::none_of(p.index.grids.begin(), p.index.grids.end(),
                                       [](const BakeGridEntry& e) { return e.name == kSignedDistanceGridName; }))
    bad(p, "has no grid cage.sdf (the part with vertex 0 carries it)");
  if (p.index.grids.size() != expected) bad(p, fmt::format("holds {} grids, expected {}", p.index.grids.size(), expected));
  return p;
}

// The first difference between this part's bake and the reference part's, or "".
std::string foreignKey(const Part& p, const Part& ref) {
  const auto version = [](const Part& q) { return q.index.metadata.formatVersion == kBakeFormatVersionAdaptive ? "version-2 (adaptive)" : "version-1 (uniform)"; };
  if (p.index.metadata.formatVersion != ref.index.metadata.formatVersion)
    return fmt::format("it is a {} part, {} a {} one (bake both with the same --levels)", version(p), ref.path, version(ref));
  for (auto it = ref.identity.begin(); it != ref.identity.end(); ++it)
    if (!p.identity.contains(it.key()) || p.identity[it.key()] != it.value())
      return fmt::format("{} is {} here, {} in {}", it.key(), p.identity.value(it.key(), nlohmann::json()).dump(),
                         it.value().dump(), ref.path);
  if (p.identity.size() != ref.identity.size()) return "its identity has other fields than " + ref.path + "'s";
  for (const char* k : {"voxels", "refined", "crossings", "cuts", "repaired_segments", "levels", "adaptive"})
    if (p.stats.value(k, nlohmann::json()) != ref.stats.value(k, nlohmann::json()))
      return fmt::format("its grid's solver figure '{}' differs from {}'s", k, ref.path);
  return "";
}

// Exact cover of 0..V-1, parts sorted by first vertex.
void checkCover(const std::vector<Part>& parts, std::int64_t V) {
  std::int64_t next = 0;
  for (std::size_t k = 0; k < parts.size(); ++k) {
    const BakeMetadata& m = parts[k].index.metadata;
    if (m.partFirst > next)
      bad(parts[k], fmt::format("no part holds cage vertices {}-{} (each vertex must be in exactly one part)", next,
                                m.partFirst - 1));
    if (m.partFirst < next)
      bad(parts[k], fmt::format("overlaps {} of {} (each vertex must be in exactly one part)", parts[k - 1].range(),
                                parts[k - 1].path));
    next = m.partLast + 1;
  }
  if (next < V)
    bad(parts.back(), fmt::format("no part holds cage vertices {}-{} (each vertex must be in exactly one part)", next, V - 1));
}

// Every grid of every part, read and checksummed in parallel.
void readGrids(std::vector<Part>& parts) {
  struct Job {
    Part* part;
    std::size_t entry;
  };
  std::vector<Job> jobs;
  std::vector<std::unique_ptr<BakeGridReader>> readers;
  for (Part& p : parts) {
    readers.push_back(std::make_unique<BakeGridReader>(p.path, p.index));
    p.weights.resize(std::size_t(p.index.metadata.partLast - p.index.metadata.partFirst + 1));
    for (std::size_t g = 0; g < p.index.grids.size(); ++g) jobs.push_back({&p, g});
  }
  std::vector<std::exception_ptr> failures(jobs.size());
  tbb::enumerable_thread_specific<BakeGridReader::Scratch> scratch;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, jobs.size(), 1), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t j = r.begin(); j != r.end(); ++j) {
      Part& p = *jobs[j].part;
      const std::size_t reader = std::size_t(&p - parts.data());
      try {
        const BakeGridEntry& e = p.index.grids[jobs[j].entry];
        auto grid = openvdb::gridPtrCast<openvdb::FloatGrid>(readers[reader]->read(jobs[j].entry, scratch.local()));
        if (!grid) bad(p, "grid " + e.name + " is not a float grid");
        checkGridChecksum(p.path, *grid);
        if (e.name == kSignedDistanceGridName) {
          p.sdf = grid;
          continue;
        }
        const auto vm = std::dynamic_pointer_cast<const openvdb::Int64Metadata>((*grid)["cagebake.vertex"]);
        const std::int64_t v = vm ? vm->value() : -1;
        if (v < p.index.metadata.partFirst || v > p.index.metadata.partLast ||
            e.name != weightGridName(std::size_t(v), p.index.metadata.cageVertices.size()))
          bad(p, "grid " + e.name + " is not a weight grid of its range");
        p.weights[std::size_t(v - p.index.metadata.partFirst)] = grid;
      } catch (const Error& e) {  // a damaged grid: name the part's range too
        const std::string what = e.what();
        failures[j] = what.rfind(p.range(), 0) == 0 ? std::current_exception()
                                                    : std::make_exception_ptr(Error(e.code(), p.path, p.range() + ": " + what, e.hint()));
      } catch (...) {
        failures[j] = std::current_exception();
      }
    }
  });
  for (const auto& f : failures)
    if (f) std::rethrow_exception(f);
}

// An Error about part p, with its range in the message (unless it is there already).
std::exception_ptr withRange(const Part& p, const Error& e) {
  const std::string what = e.what();
  return what.rfind(p.range(), 0) == 0 ? std::make_exception_ptr(e)
                                       : std::make_exception_ptr(Error(e.code(), p.path, p.range() + ": " + what, e.hint()));
}

// The copying path (every part has a part table): each part mapped with its part table checked,
// every grid's bytes against the CRC-32 the part recorded when it wrote them (in parallel), and
// only cage.sdf decoded (the table section needs it) and checksummed. The weight grids are not
// decoded: their bytes are what the part wrote, which the part checked as it made them.
void checkPartTables(std::vector<Part>& parts) {
  for (Part& p : parts) {
    try {
      p.table = std::make_shared<BakePartTable>(p.path, p.index);
    } catch (const Error& e) {
      std::rethrow_exception(withRange(p, e));
    }
  }
  struct Job {
    Part* part;
    std::size_t entry;
  };
  std::vector<Job> jobs;
  for (Part& p : parts)
    for (std::size_t g = 0; g < p.index.grids.size(); ++g) jobs.push_back({&p, g});
  std::vector<std::uint8_t> intact(jobs.size(), 0);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, jobs.size(), 1), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t j = r.begin(); j != r.end(); ++j) intact[j] = jobs[j].part->table->gridIntact(jobs[j].entry);
  });
  for (std::size_t j = 0; j < jobs.size(); ++j) {
    const Part& p = *jobs[j].part;
    const BakeGridEntry& e = p.index.grids[jobs[j].entry];
    if (!intact[j]) bad(p, "grid " + e.name + " fails its checksum (damaged file)");
    const bool mask = p.adaptive() && e.name.rfind("leaves_level_", 0) == 0;  // version 2's leaf masks
    if (e.type != (mask ? openvdb::MaskGrid::gridType() : openvdb::FloatGrid::gridType()) || !e.instanceParent.empty())
      bad(p, "grid " + e.name + (mask ? " is not a mask grid" : " is not a float grid"));
  }
  Part& first = parts.front();
  if (first.adaptive()) return;  // no table section to build: cage.sdf is copied as the rest
  const auto sdf = std::find_if(first.index.grids.begin(), first.index.grids.end(),
                                [](const BakeGridEntry& e) { return e.name == kSignedDistanceGridName; });
  try {
    BakeGridReader reader(first.path, first.index);
    BakeGridReader::Scratch scratch;
    first.sdf = openvdb::gridPtrCast<openvdb::FloatGrid>(reader.read(std::size_t(sdf - first.index.grids.begin()), scratch));
    if (!first.sdf) bad(first, "grid cage.sdf is not a float grid");
    checkGridChecksum(first.path, *first.sdf);
  } catch (const Error& e) {
    std::rethrow_exception(withRange(first, e));
  }
}

// The grids of the whole bake as the parts stored them: w.<i> in vertex order, then cage.sdf.
std::vector<CopiedGrid> copiedGrids(const std::vector<Part>& parts) {
  std::vector<CopiedGrid> out;
  const std::size_t V = parts.front().index.metadata.cageVertices.size();
  for (const Part& p : parts) {
    std::map<std::string, const BakeGridEntry*> byName;
    for (const BakeGridEntry& e : p.index.grids) byName[e.name] = &e;
    for (std::int64_t v = p.index.metadata.partFirst; v <= p.index.metadata.partLast; ++v) {
      const BakeGridEntry& e = *byName.at(weightGridName(std::size_t(v), V));
      out.push_back({p.table->bytes() + e.descriptorOffset, e, p.path});
    }
  }
  const Part& first = parts.front();
  for (const BakeGridEntry& e : first.index.grids)
    if (e.name == kSignedDistanceGridName) out.push_back({first.table->bytes() + e.descriptorOffset, e, first.path});
  return out;
}

// Version 2 (adaptive_bake_file_vdb.h): per level every part's weight grids in vertex order,
// then the level's leaf mask; cage.sdf last (both from the part with vertex 0). Each part's own
// grids are in that order (level-major), so they are taken in turn.
std::vector<CopiedGrid> copiedAdaptiveGrids(const std::vector<Part>& parts) {
  std::vector<CopiedGrid> out;
  std::vector<std::size_t> at(parts.size(), 0);  // each part's next grid
  const auto take = [&](std::size_t q) {
    const BakeGridEntry& e = parts[q].index.grids[at[q]++];
    out.push_back({parts[q].table->bytes() + e.descriptorOffset, e, parts[q].path});
  };
  for (int k = 0; k < parts.front().index.metadata.levels; ++k) {
    for (std::size_t q = 0; q < parts.size(); ++q)
      for (std::int64_t v = parts[q].index.metadata.partFirst; v <= parts[q].index.metadata.partLast; ++v) take(q);
    take(0);  // leaves_level_k
  }
  take(0);  // cage.sdf
  return out;
}

// The whole bake's statistics from the parts' (bake_writer.cpp's solverStatsJson gives the text).
HarmonicBake mergedStatistics(const std::vector<Part>& parts, std::int64_t V) {
  HarmonicBake bake;
  const nlohmann::json& s = parts.front().stats;
  auto& st = bake.stats;
  const auto& vox = s.at("voxels");
  st.samples = vox.at("samples");
  st.insideSamples = vox.at("inside");
  st.unknowns = vox.at("unknowns");
  st.dirichletSamples = vox.at("dirichlet");
  st.bandSamples = vox.at("band");
  st.wallBand = vox.at("band_wall");
  st.thinGhostBand = vox.at("band_thin_ghost");
  st.planeBand = vox.at("band_plane");
  st.averagedBand = vox.at("band_averaged");
  st.unresolvedBand = vox.at("band_unresolved");
  st.refinedUnknowns = s.at("refined").at("unknowns");
  st.refinedSamples = s.at("refined").at("samples");
  st.refinementOverBudget = s.at("refined").at("over_budget");
  st.crossings = s.at("crossings");
  st.cuts = s.at("cuts");
  st.repairedSegments = s.at("repaired_segments");
  st.levels = s.at("levels");
  std::map<int, BakeBlock> blocks;  // by first vertex: a block two parts share is listed once
  bake.vertexReports.resize(std::size_t(V));
  for (const Part& p : parts) {
    for (const auto& b : p.stats.at("blocks")) {
      const BakeBlock block{b.at("first_vertex").get<int>(), b.at("lanes").get<int>(), b.at("iterations").get<int>(), 0.0};
      const auto [it, added] = blocks.emplace(block.firstVertex, block);
      if (!added && (it->second.lanes != block.lanes || it->second.iterations != block.iterations))
        bad(p, fmt::format("its block at vertex {} differs from another part's (foreign or damaged part)", block.firstVertex));
    }
    const auto& its = p.stats.at("iterations_per_vertex");
    const auto& res = p.stats.at("residual_per_vertex");
    const std::int64_t first = p.index.metadata.partFirst, n = p.index.metadata.partLast - first + 1;
    if (std::int64_t(its.size()) != n || std::int64_t(res.size()) != n) bad(p, "per-vertex figures do not match its range");
    for (std::int64_t k = 0; k < n; ++k) {
      auto& r = bake.vertexReports[std::size_t(first + k)];
      r.iterations = its[std::size_t(k)];
      r.residual = res[std::size_t(k)];
      st.maxResidual = std::max(st.maxResidual, r.residual);
    }
  }
  for (const auto& [first, b] : blocks) {
    bake.blocks.push_back(b);
    st.maxIterations = std::max(st.maxIterations, b.iterations);
  }
  return bake;
}

// max |sum w - 1| and max |sum w v - x| folded from the blocks' sums in block order, as
// bakeHarmonic folds them (harmonic_bake.h).
void foldChecks(std::vector<Part>& parts, const Cage& cage, const BakeGridLayout& layout, HarmonicBake& bake) {
  const PartialCheckSums::View& ref = parts.front().checks;
  std::map<int, const PartialCheckSums::View::Block*> blocks;
  for (const Part& p : parts) {
    if (p.checks.samples != ref.samples || std::memcmp(p.checks.sampleBytes, ref.sampleBytes, 8 * ref.samples) != 0)
      bad(p, "its interior samples differ from " + parts.front().path + "'s (foreign part)");
    for (const auto& b : p.checks.blocks) blocks.emplace(b.firstVertex, &b);
  }
  std::vector<std::int64_t> samples(ref.samples);
  std::memcpy(samples.data(), ref.sampleBytes, 8 * ref.samples);
  if (blocks.size() != bake.blocks.size()) bad(parts.front(), "the parts' check sums do not cover every block");
  const std::size_t n = samples.size();
  std::vector<double> unity(n, 0.0), linear(3 * n, 0.0);
  for (const auto& [first, b] : blocks)
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 8192), [&](const tbb::blocked_range<std::size_t>& r) {
      for (std::size_t i = r.begin(); i != r.end(); ++i) {
        unity[i] += PartialCheckSums::View::at(b->unity, i);
        for (std::size_t a = 0; a < 3; ++a) linear[3 * i + a] += PartialCheckSums::View::at(b->linear, 3 * i + a);
      }
    });
  const BakeDomain domain{layout};
  const Vec3 centre = 0.5 * (cage.boundsMin + cage.boundsMax);
  double unityError = 0.0, linearError = 0.0;
  if (parts.front().adaptive())  // samples: stored interior nodes (adaptive_checks.h), as the whole bake's order
    for (std::size_t i = 0; i < n; ++i)
      detail::foldAdaptiveNodeCheck(domain.origin, domain.voxelSize, detail::adaptiveNodeLevel(samples[i]),
                                    detail::adaptiveNodeCoords(samples[i]), centre, unity[i], &linear[3 * i], unityError,
                                    linearError);
  else
    for (std::size_t i = 0; i < n; ++i) foldSampleCheck(domain, samples[i], centre, unity[i], &linear[3 * i], unityError, linearError);
  bake.stats.maxUnityError = unityError;
  bake.stats.maxLinearError = linearError;
}

// Every part's metadata, checked to belong to one bake and to cover its vertices, in range order.
std::vector<Part> indexParts(const std::vector<std::string>& paths) {
  std::vector<Part> parts(paths.size());
  // Each part's metadata (its check sums' tens of MB at 256) read in parallel; a failure is
  // reported for the first failing part in the order given, as a serial loop would.
  forEachPart(parts.size(), [&](std::size_t k) { parts[k] = indexPart(paths[k]); });
  for (std::size_t k = 1; k < parts.size(); ++k) {
    const std::string diff = foreignKey(parts[k], parts.front());
    if (!diff.empty()) bad(parts[k], "belongs to another bake: " + diff);
  }
  std::stable_sort(parts.begin(), parts.end(),
                   [](const Part& a, const Part& b) { return a.index.metadata.partFirst < b.index.metadata.partFirst; });
  checkCover(parts, std::int64_t(parts.front().index.metadata.cageVertices.size()));
  forEachPart(parts.size(), [&](std::size_t k) {
    Part& p = parts[k];
    p.checks = PartialCheckSums::view(p.path, p.index.metadata.partChecks);
  });
  return parts;
}

// Checks every part's grids. Parts with part tables (every part this build writes) are checked
// against their CRCs and later copied; older parts are decoded. Version 2 parts always have
// one (checksums only: decoding damaged bytes is not safe). Returns whether the grids are copied.
bool checkPartGrids(std::vector<Part>& parts) {
  const bool adaptive = parts.front().adaptive();
  const bool copy = std::all_of(parts.begin(), parts.end(), [](const Part& p) { return p.index.metadata.partTableVersion > 0; });
  for (const Part& p : parts)
    if (adaptive && p.index.metadata.partTableVersion == 0) bad(p, "has no part table (damaged file, or an older build's part)");
  if (copy)
    checkPartTables(parts);
  else
    readGrids(parts);
  return copy;
}

// The whole bake's solver statistics and folded check sums; frees the parts' check-sum blobs.
HarmonicBake foldParts(std::vector<Part>& parts, const Cage& cage) {
  const BakeMetadata& first = parts.front().index.metadata;
  HarmonicBake bake;
  try {
    bake = mergedStatistics(parts, std::int64_t(first.cageVertices.size()));
  } catch (const nlohmann::json::exception& e) {
    throw Error(ExitCode::DataError, parts.front().path, std::string("partial bake: unreadable solver statistics (") + e.what() + ")");
  }
  foldChecks(parts, cage, first.layout, bake);
  for (Part& p : parts) {  // the blobs the views read are not needed any more
    p.checks = {};
    std::string().swap(p.index.metadata.partChecks);
  }
  return bake;
}

// The whole bake's accuracy check (bake_writer.cpp), on the folded figures.
void checkMergedAccuracy(const std::vector<Part>& parts, const Cage& cage, const HarmonicBake& bake, MergeResult& result) {
  const double tolerance = parts.front().index.metadata.tolerance;
  const double unityAllowed = tolerance, linearAllowed = 10.0 * tolerance;
  const double linearRelative = cage.diagonal > 0.0 ? bake.stats.maxLinearError / cage.diagonal : 0.0;
  if (bake.stats.maxUnityError <= unityAllowed && linearRelative <= linearAllowed) return;
  const std::string message = fmt::format("the weights miss their accuracy check: max |sum w - 1| = {:.3g} (allowed "
                                          "{:.3g}), max |sum w v - x| = {:.3g} x diagonal (allowed {:.3g})",
                                          bake.stats.maxUnityError, unityAllowed, linearRelative, linearAllowed);
  if (!parts.front().identity.value("allow_inexact", false))
    throw Error(ExitCode::CheckFailed, parts.front().path, message, "lower --tolerance (e.g. 1e-7), or pass --allow-inexact");
  result.warnings.push_back(message + " (--allow-inexact: written anyway)");
}

// The whole bake's metadata: the first part's, less the part keys, with the merged figures.
BakeMetadata mergedMetadata(const std::vector<Part>& parts, const HarmonicBake& bake) {
  const BakeMetadata& first = parts.front().index.metadata;
  SignFixes fixes;
  const auto& f = parts.front().stats.at("sdf_sign_fixes");
  fixes.madeInside = f.at("made_inside");
  fixes.madeOutside = f.at("made_outside");
  BakeMetadata meta = first;
  meta.partial = false;
  meta.partFirst = 0;
  meta.partLast = -1;
  meta.partBake.clear();
  meta.partChecks.clear();
  meta.maxResidual = bake.stats.maxResidual;
  meta.maxIterations = bake.stats.maxIterations;
  meta.maxUnityError = bake.stats.maxUnityError;
  meta.maxLinearError = bake.stats.maxLinearError;
  meta.statsJson = solverStatsJson(bake, fixes);
  if (parts.front().adaptive()) {  // the adaptive bake's "adaptive" object, the same in every part (foreignKey)
    nlohmann::ordered_json stats = nlohmann::ordered_json::parse(meta.statsJson);
    stats["adaptive"] = nlohmann::ordered_json::parse(first.statsJson).at("adaptive");
    meta.statsJson = stats.dump();
  }
  // As the whole bake's writer (bake_writer.cpp): the table section follows the grids;
  // as writeAdaptiveBakeFile, an adaptive bake has none.
  meta.tableVersion = parts.front().adaptive() ? 0 : kBakeTableVersion;
  meta.partTableVersion = 0;
  return meta;
}

void writeMerged(const std::string& output, const BakeMetadata& meta, const std::vector<Part>& parts, bool copy,
                 PhaseClock& clock, MergeResult& result) {
  if (parts.front().adaptive()) {
    writeBakeFileCopyingGrids(output, meta, copiedAdaptiveGrids(parts));
    clock.mark(result.phases, "grids");
  } else if (copy) {
    std::vector<const BakePartTable*> tables;
    for (const Part& p : parts) tables.push_back(p.table.get());
    writeBakeFileCopyingGrids(output, meta, copiedGrids(parts), [&](std::ostream& os, const std::string&) {
      clock.mark(result.phases, "grids");
      writeBakeTableFromParts(os, meta, tables, *parts.front().sdf);
      clock.mark(result.phases, "table");
    });
    clock.mark(result.phases, "seal");
  } else {
    openvdb::GridPtrVec grids;
    grids.reserve(meta.cageVertices.size() + 1);
    for (const Part& p : parts)
      for (const auto& g : p.weights) grids.push_back(g);
    grids.push_back(parts.front().sdf);
    writeBakeFile(output, meta, grids, [&](std::ostream& os, const std::string&) { writeBakeTable(os, meta, grids); });
  }
}

}  // namespace

MergeResult mergePartialBakes(const std::vector<std::string>& paths, const std::string& output) {
  initializeOpenVdb();
  if (paths.empty()) throw Error(ExitCode::Usage, "merge", "no parts given");
  if (output.size() < 5 || output.substr(output.size() - 4) != ".vdb")
    throw Error(ExitCode::Usage, output, "a bake is written as OpenVDB: the output must end in .vdb");
  checkOutputWritable(output, paths);
  const auto t0 = std::chrono::steady_clock::now();
  MergeResult result;
  PhaseClock clock;
  std::vector<Part> parts = indexParts(paths);
  clock.mark(result.phases, "index");
  const bool copy = checkPartGrids(parts);
  clock.mark(result.phases, "check");
  const BakeMetadata& first = parts.front().index.metadata;
  result.cageVertices = int(first.cageVertices.size());
  const Cage cage = makeCage(TriangleMesh{first.cageVertices, first.cageTriangles}, parts.front().path);
  const HarmonicBake bake = foldParts(parts, cage);
  result.secondsRead = secondsSince(t0);
  clock.mark(result.phases, "fold");
  checkMergedAccuracy(parts, cage, bake, result);
  BakeMetadata meta = mergedMetadata(parts, bake);
  const auto tw = std::chrono::steady_clock::now();
  writeMerged(output, meta, parts, copy, clock, result);
  result.secondsWrite = secondsSince(tw);
  result.metadata = std::move(meta);
  return result;
}

PartialBakeCheck checkPartialBake(const std::string& path) {
  initializeOpenVdb();
  std::vector<Part> parts;
  parts.push_back(indexPart(path));
  Part& p = parts.front();
  const PartialCheckSums checks = PartialCheckSums::decode(p.path, p.index.metadata.partChecks);
  std::string().swap(p.index.metadata.partChecks);
  if (p.adaptive()) {  // every grid's bytes against its part table's CRC-32 (decoding damaged bytes is not safe)
    if (p.index.metadata.partTableVersion == 0) bad(p, "has no part table (damaged file, or an older build's part)");
    checkPartTables(parts);
  } else {
    readGrids(parts);
  }
  PartialBakeCheck r;
  r.metadata = p.index.metadata;
  r.grids = p.index.grids.size();
  r.checkBlocks = checks.blocks.size();
  try {
    const auto& res = p.stats.at("residual_per_vertex");
    if (std::int64_t(res.size()) != r.metadata.partLast - r.metadata.partFirst + 1) bad(p, "per-vertex figures do not match its range");
    for (std::size_t k = 0; k < res.size(); ++k) {
      const double x = res[k].get<double>();
      const std::int64_t v = r.metadata.partFirst + std::int64_t(k);
      if (x > r.maxResidual || r.worstVertex < 0) {
        r.maxResidual = std::max(r.maxResidual, x);
        if (x >= r.maxResidual) r.worstVertex = v;
      }
      if (x > r.metadata.residualTarget) r.unconverged.push_back(v);
    }
  } catch (const nlohmann::json::exception& e) {
    bad(p, std::string("unreadable solver statistics (") + e.what() + ")");
  }
  return r;
}

}  // namespace cagebake
