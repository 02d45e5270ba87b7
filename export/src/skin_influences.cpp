// glTF skin influences: slots, ordering and quantisation (skin_influences.h).
#include "cagebake/export/skin_influences.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>

#include "cagebake/grids/error.h"

namespace cagebake {
namespace {

constexpr int kMaxSlots = 64 * 4;

struct Influence {
  std::uint32_t joint;
  double weight;
};

// Slots of one point: influences by decreasing weight (ties: smaller joint).
int sortedInfluences(const SparseRows& rows, std::size_t p, Influence* out) {
  int n = 0;
  for (auto e = rows.offsets[p]; e < rows.offsets[p + 1]; ++e) out[n++] = {rows.columns[e], rows.values[e]};
  std::sort(out, out + n, [](const Influence& a, const Influence& b) {
    return a.weight > b.weight || (a.weight == b.weight && a.joint < b.joint);
  });
  return n;
}

// floor(w M) then +1 to the largest remainders so that the sum is exactly M.
void quantise(const Influence* in, int n, double M, std::uint16_t* q) {
  double sum = 0.0;
  for (int i = 0; i < n; ++i) sum += in[i].weight;
  std::array<double, kMaxSlots> remainder{};
  long total = 0;
  for (int i = 0; i < n; ++i) {
    const double scaled = in[i].weight / sum * M;
    const double f = std::floor(scaled);
    q[i] = std::uint16_t(f);
    remainder[std::size_t(i)] = scaled - f;
    total += long(f);
  }
  for (long missing = long(M) - total; missing > 0; --missing) {
    int best = 0;  // the largest remainder left, the earlier slot on ties
    for (int i = 1; i < n; ++i)
      if (remainder[std::size_t(i)] > remainder[std::size_t(best)]) best = i;
    ++q[best];
    remainder[std::size_t(best)] = -1.0;
  }
}

// float(w), the largest corrected so that the sum in double is 1 to its ulp.
void toFloat(const Influence* in, int n, float* w) {
  double sum = 0.0;
  for (int i = 0; i < n; ++i) sum += in[i].weight;
  double stored = 0.0;
  for (int i = 0; i < n; ++i) {
    w[i] = float(in[i].weight / sum);
    stored += double(w[i]);
  }
  w[0] = float(double(w[0]) + (1.0 - stored));  // slot 0 holds the largest
}

}  // namespace

const char* skinWeightFormatName(SkinWeightFormat f) {
  switch (f) {
    case SkinWeightFormat::Float: return "float";
    case SkinWeightFormat::Unorm8: return "unorm8";
    case SkinWeightFormat::Unorm16: return "unorm16";
  }
  return "?";
}

double SkinInfluences::weight(std::size_t i) const {
  switch (format) {
    case SkinWeightFormat::Float: return double(weightsFloat[i]);
    case SkinWeightFormat::Unorm8: return double(weightsUnorm[i]) / 255.0;
    case SkinWeightFormat::Unorm16: return double(weightsUnorm[i]) / 65535.0;
  }
  return 0.0;
}

SparseRows SkinInfluences::rows() const {
  SparseRows out;
  const std::size_t slots = std::size_t(sets) * 4;
  std::vector<Influence> row;
  for (std::size_t p = 0; p < points; ++p) {
    row.clear();
    for (std::size_t s = 0; s < slots; ++s) {
      const double w = weight(p * slots + s);
      if (w != 0.0) row.push_back({joints[p * slots + s], w});
    }
    std::sort(row.begin(), row.end(), [](const Influence& a, const Influence& b) { return a.joint < b.joint; });
    for (const Influence& i : row) {
      out.columns.push_back(i.joint);
      out.values.push_back(i.weight);
    }
    out.offsets.push_back(out.values.size());
  }
  return out;
}

SkinInfluences makeSkinInfluences(const SparseRows& rows, int K, SkinWeightFormat format, const std::string& name) {
  if (K < 1 || K > kMaxSlots) throw Error(ExitCode::Usage, "--max-influences", "must be in 1.." + std::to_string(kMaxSlots));
  const std::size_t P = rows.rows();
  std::size_t longest = 0;
  for (std::size_t p = 0; p < P; ++p) {
    const std::size_t n = rows.offsets[p + 1] - rows.offsets[p];
    if (n == 0) throw Error(ExitCode::DataError, name, "model point " + std::to_string(p) + " has no weights");
    if (n > std::size_t(K)) throw Error(ExitCode::Internal, name, "a row has more than --max-influences weights");
    longest = std::max(longest, n);
  }
  for (std::size_t p = 0; p < P; ++p) {
    double sum = 0.0;
    for (auto e = rows.offsets[p]; e < rows.offsets[p + 1]; ++e) {
      if (!(rows.values[e] >= 0.0) || !std::isfinite(rows.values[e]))
        throw Error(ExitCode::DataError, name,
                    "model point " + std::to_string(p) + " has a negative or non-finite skin weight");
      if (rows.columns[e] > 65535) throw Error(ExitCode::DataError, name, "a skin joint index is beyond 65535");
      sum += rows.values[e];
    }
    if (!(sum > 0.0)) throw Error(ExitCode::DataError, name, "model point " + std::to_string(p) + " has weights summing to 0");
  }
  SkinInfluences s;
  s.format = format;
  s.points = P;
  s.sets = int((std::min<std::size_t>(longest, std::size_t(K)) + 3) / 4);
  const std::size_t slots = std::size_t(s.sets) * 4;
  s.joints.assign(P * slots, 0);
  if (format == SkinWeightFormat::Float) s.weightsFloat.assign(P * slots, 0.0f);
  else s.weightsUnorm.assign(P * slots, 0);
  const double M = format == SkinWeightFormat::Unorm8 ? 255.0 : 65535.0;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, P, 1024), [&](const tbb::blocked_range<std::size_t>& r) {
    std::array<Influence, kMaxSlots> in;
    for (std::size_t p = r.begin(); p != r.end(); ++p) {
      const int n = sortedInfluences(rows, p, in.data());
      const std::size_t at = p * slots;
      if (format == SkinWeightFormat::Float) toFloat(in.data(), n, s.weightsFloat.data() + at);
      else quantise(in.data(), n, M, s.weightsUnorm.data() + at);
      for (int i = 0; i < n; ++i)
        s.joints[at + std::size_t(i)] = s.weight(at + std::size_t(i)) != 0.0 ? std::uint16_t(in[std::size_t(i)].joint) : 0;
    }
  });
  return s;
}

}  // namespace cagebake
