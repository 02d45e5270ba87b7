// Partial bakes: vertex ranges, the whole bake's identity, the check-sum blob (partial_bake.h).
#include "cagebake/bake/partial_bake.h"

#include <algorithm>
#include <cstring>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "cagebake/bake/bake_writer.h"
#include "cagebake/bake/cage_sdf.h"
#include "cagebake/grids/error.h"

namespace cagebake {
namespace {

constexpr char kMagic[9] = "CBPCHK01";

std::uint64_t fnv1a(const char* p, std::size_t n) {
  std::uint64_t h = 0xcbf29ce484222325ull;
  for (std::size_t i = 0; i < n; ++i) {
    h ^= static_cast<unsigned char>(p[i]);
    h *= 0x100000001b3ull;
  }
  return h;
}

template <class T>
void put(std::string& out, const T* v, std::size_t n) {
  out.append(reinterpret_cast<const char*>(v), n * sizeof(T));
}

bool parseInt(const std::string& text, int& out) {
  if (text.empty() || text.size() > 9) return false;
  for (char c : text)
    if (c < '0' || c > '9') return false;
  out = std::stoi(text);
  return true;
}

}  // namespace

VertexRange balancedPart(int index, int parts, int vertices, int blockLanes, const std::string& option) {
  const int blocks = (vertices + blockLanes - 1) / blockLanes;
  if (parts < 1 || parts > blocks)
    throw Error(ExitCode::Usage, option,
                "cannot split " + std::to_string(vertices) + " cage vertices (" + std::to_string(blocks) + " blocks of " +
                    std::to_string(blockLanes) + ") into " + std::to_string(parts) + " parts",
                "use at most " + std::to_string(blocks) + " parts, or explicit ranges A-B");
  if (index < 0 || index >= parts)
    throw Error(ExitCode::Usage, option, "part " + std::to_string(index) + " of " + std::to_string(parts) +
                                             ": parts are numbered 0 to " + std::to_string(parts - 1));
  const int b0 = int(std::int64_t(index) * blocks / parts), b1 = int(std::int64_t(index + 1) * blocks / parts);
  return {b0 * blockLanes, std::min(b1 * blockLanes, vertices) - 1};
}

VertexRange parseVertexRange(const std::string& text, int vertices, int blockLanes, const std::string& option) {
  const auto slash = text.find('/'), dash = text.find('-');
  int a = 0, b = 0;
  if (slash != std::string::npos && parseInt(text.substr(0, slash), a) && parseInt(text.substr(slash + 1), b))
    return balancedPart(a, b, vertices, blockLanes, option);
  if (dash == std::string::npos || !parseInt(text.substr(0, dash), a) || !parseInt(text.substr(dash + 1), b))
    throw Error(ExitCode::Usage, option, "expected A-B (cage vertices, 0-based, both included) or i/n, got '" + text + "'");
  if (a > b || b >= vertices)
    throw Error(ExitCode::Usage, option,
                "vertices " + text + " are not a range of the cage's 0-" + std::to_string(vertices - 1));
  return {a, b};
}

std::string partBakeIdentity(const std::string& toolVersion, const std::string& cageFingerprint, int vertices,
                             int resolution, double tolerance, int maxIterations, double prune,
                             const std::string& edgeRefinement, int blockLanes, bool allowInexact,
                             const std::string& handles) {
  nlohmann::ordered_json j;
  j["format_version"] = 1;
  j["tool_version"] = toolVersion;
  j["cage_fingerprint"] = cageFingerprint;
  j["cage_vertices"] = vertices;
  j["resolution"] = resolution;
  j["tolerance"] = tolerance;
  j["max_iterations"] = maxIterations;
  j["prune_tolerance"] = prune;
  j["edge_refinement"] = edgeRefinement;
  j["block_lanes"] = blockLanes;
  j["allow_inexact"] = allowInexact;
  if (!handles.empty()) j["handles"] = handles;  // control handles (controlHandlesIdentity): absent without
  return j.dump();
}

void PartialCheckSums::add(const BakeBlock& block, const double* unity, const double* linear, const HarmonicBake& bake) {
  const auto& valued = bake.valued;
  if (samples.empty())
    for (std::size_t i = 0; i < valued.size(); ++i)
      if (valued.kind[i] != harmonic::ValuedKind::Band) samples.push_back(valued.samples[i]);
  Block b;
  b.firstVertex = block.firstVertex;
  b.lanes = block.lanes;
  b.unity.reserve(samples.size());
  b.linear.reserve(3 * samples.size());
  for (std::size_t i = 0; i < valued.size(); ++i) {
    if (valued.kind[i] == harmonic::ValuedKind::Band) continue;
    b.unity.push_back(unity[i]);
    b.linear.insert(b.linear.end(), linear + 3 * i, linear + 3 * i + 3);
  }
  blocks.push_back(std::move(b));
}

std::string PartialCheckSums::encode() const {
  std::string out(kMagic, 8);
  const std::int64_t n = std::int64_t(samples.size()), k = std::int64_t(blocks.size());
  out.reserve(std::size_t(24 + 8 * n + k * (16 + 32 * n) + 8));
  put(out, &n, 1);
  put(out, &k, 1);
  put(out, samples.data(), samples.size());
  for (const Block& b : blocks) {
    const std::int64_t head[2] = {b.firstVertex, b.lanes};
    put(out, head, 2);
    put(out, b.unity.data(), b.unity.size());
    put(out, b.linear.data(), b.linear.size());
  }
  const std::uint64_t h = fnv1a(out.data(), out.size());
  put(out, &h, 1);
  return out;
}

PartialCheckSums::View PartialCheckSums::view(const std::string& path, const std::string& bytes) {
  const auto bad = [&](const std::string& what) {
    throw Error(ExitCode::DataError, path, "partial bake: cagebake.part_checks " + what + " (damaged file)");
  };
  if (bytes.size() < 32 || std::memcmp(bytes.data(), kMagic, 8) != 0) bad("is not a check-sum blob");
  std::uint64_t stored;
  std::memcpy(&stored, bytes.data() + bytes.size() - 8, 8);
  if (fnv1a(bytes.data(), bytes.size() - 8) != stored) bad("fails its checksum");
  std::int64_t n, k;
  std::memcpy(&n, bytes.data() + 8, 8);
  std::memcpy(&k, bytes.data() + 16, 8);
  const std::uint64_t body = bytes.size() - 32;
  if (n < 0 || k < 0 || std::uint64_t(n) > body / 8 ||
      std::uint64_t(8 * n) + std::uint64_t(k) * std::uint64_t(16 + 32 * n) != body)
    bad("has inconsistent sizes");
  View v;
  const char* p = bytes.data() + 24;
  v.samples = std::size_t(n);
  v.sampleBytes = p;
  p += 8 * n;
  v.blocks.resize(std::size_t(k));
  for (View::Block& b : v.blocks) {
    std::int64_t head[2];
    std::memcpy(head, p, 16);
    b.firstVertex = int(head[0]);
    b.lanes = int(head[1]);
    b.unity = p + 16;
    b.linear = b.unity + 8 * n;
    p = b.linear + 24 * n;
  }
  return v;
}

PartialCheckSums PartialCheckSums::decode(const std::string& path, const std::string& bytes) {
  const View v = view(path, bytes);
  const std::size_t n = v.samples;
  PartialCheckSums c;
  c.samples.resize(n);
  std::memcpy(c.samples.data(), v.sampleBytes, 8 * n);
  for (const View::Block& vb : v.blocks) {
    Block b;
    b.firstVertex = vb.firstVertex;
    b.lanes = vb.lanes;
    b.unity.resize(n);
    b.linear.resize(3 * n);
    std::memcpy(b.unity.data(), vb.unity, 8 * n);
    std::memcpy(b.linear.data(), vb.linear, 24 * n);
    c.blocks.push_back(std::move(b));
  }
  return c;
}

void fillPartialMetadata(BakeMetadata& meta, const HarmonicBake& bake, const SignFixes& fixes, VertexRange range,
                         const std::string& partBake, const PartialCheckSums& checks) {
  HarmonicBake view;  // the part's statistics: its blocks, its range's vertices
  view.stats = bake.stats;
  view.blocks = bake.blocks;
  view.vertexReports.assign(bake.vertexReports.begin() + range.first, bake.vertexReports.begin() + range.last + 1);
  view.stats.maxResidual = 0.0;
  for (const auto& r : view.vertexReports) view.stats.maxResidual = std::max(view.stats.maxResidual, r.residual);
  view.stats.maxUnityError = view.stats.maxLinearError = -1.0;
  meta.statsJson = solverStatsJson(view, fixes);
  meta.maxResidual = view.stats.maxResidual;
  meta.maxUnityError = meta.maxLinearError = -1.0;
  meta.partial = true;
  meta.partFirst = range.first;
  meta.partLast = range.last;
  meta.partBake = partBake;
  meta.partChecks = checks.encode();
  if (meta.partChecks.size() > std::size_t(0x7fffffff))
    throw Error(ExitCode::Resources, "--vertices",
                "the part's check sums (" + std::to_string(meta.partChecks.size() >> 20) +
                    " MiB) exceed what an OpenVDB metadata entry holds (2 GiB)",
                "split the bake into more parts");
}

}  // namespace cagebake
