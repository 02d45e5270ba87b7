#include "cagebake/grids/posed_cage.h"

#include <cstdint>
#include <unordered_map>

namespace cagebake {
namespace {

// An oriented triangle as one 96-bit key: rotated so its smallest index comes first (the
// three rotations are the same oriented triangle; the reflection is not).
struct Key {
  std::uint32_t a, b, c;
  bool operator==(const Key& o) const { return a == o.a && b == o.b && c == o.c; }
};
struct KeyHash {
  std::size_t operator()(const Key& k) const {
    std::uint64_t h = (std::uint64_t(k.a) << 32 | k.b) * 0x9E3779B97F4A7C15ull;
    return std::size_t(h ^ (std::uint64_t(k.c) * 0xC2B2AE3D27D4EB4Full) ^ (h >> 29));
  }
};

Key canonical(std::uint32_t a, std::uint32_t b, std::uint32_t c) {
  if (a <= b && a <= c) return {a, b, c};
  if (b <= a && b <= c) return {b, c, a};
  return {c, a, b};
}

constexpr std::uint32_t kUnmatched = UINT32_MAX;

}  // namespace

std::vector<std::vector<std::uint32_t>> matchPosedFaces(const PolygonMesh& posed, std::size_t restVertexCount,
                                                        const std::vector<Triangle>& restTriangles) {
  std::vector<std::vector<std::uint32_t>> none;
  if (posed.points.size() != restVertexCount) return none;
  std::unordered_map<Key, std::uint32_t, KeyHash> rest;
  rest.reserve(restTriangles.size());
  for (std::uint32_t t = 0; t < restTriangles.size(); ++t)
    if (!rest.emplace(canonical(restTriangles[t][0], restTriangles[t][1], restTriangles[t][2]), t).second)
      return none;  // a repeated rest triangle: not a cage; never matched
  std::vector<std::uint32_t> used(restTriangles.size(), kUnmatched);  // posed face per rest triangle
  std::vector<std::vector<std::uint32_t>> match(posed.faceCount());
  std::size_t matched = 0;
  for (std::size_t f = 0; f < posed.faceCount(); ++f) {
    const std::uint32_t* v = posed.faceIndices.data() + posed.faceOffsets[f];
    const std::size_t k = posed.faceSize(f);
    if (k < 3) return none;
    // Try the fan from every starting vertex: the rest cage's polygon may have started
    // elsewhere (a triangle matches from any; a quad's two diagonals are two fans).
    for (std::size_t start = 0; start < k && match[f].empty(); ++start) {
      std::vector<std::uint32_t> fan;
      fan.reserve(k - 2);
      for (std::size_t i = 1; i + 1 < k; ++i) {
        const auto it = rest.find(canonical(v[start], v[(start + i) % k], v[(start + i + 1) % k]));
        if (it == rest.end() || used[it->second] != kUnmatched) break;
        fan.push_back(it->second);
      }
      if (fan.size() != k - 2) continue;
      bool distinct = true;  // a fan cannot use one rest triangle twice
      for (std::size_t i = 0; i < fan.size() && distinct; ++i)
        for (std::size_t j = i + 1; j < fan.size(); ++j) distinct = distinct && fan[i] != fan[j];
      if (!distinct) continue;
      for (std::uint32_t t : fan) used[t] = std::uint32_t(f);
      matched += fan.size();
      match[f] = std::move(fan);
    }
    if (match[f].empty()) return none;
  }
  if (matched != restTriangles.size()) return none;
  return match;
}

bool samePosedTopology(const PolygonMesh& posed, std::size_t restVertexCount, const std::vector<Triangle>& restTriangles) {
  if (posed.faceCount() == 0) return false;
  return !matchPosedFaces(posed, restVertexCount, restTriangles).empty();
}

}  // namespace cagebake
