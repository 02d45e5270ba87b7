#include "cagebake/grids/weights_file.h"

#include <fmt/format.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>

#include "cagebake/grids/atomic_file.h"
#include "cagebake/grids/error.h"
#include "cagebake/grids/input_file.h"
#include "cagebake/grids/number_text.h"
#include "crc32.h"

namespace cagebake {
namespace {

constexpr char kMagic[8] = {'C', 'A', 'G', 'E', 'B', 'K', 'W', 'T'};
constexpr std::size_t kHeaderBytes = 96;
// No count in a valid file comes near this; larger ones are corrupt headers, refused
// before any arithmetic can overflow.
constexpr std::uint64_t kMaxCount = std::uint64_t(1) << 40;

struct Header {
  std::uint32_t version = kWeightsFormatVersion;
  std::uint32_t method = 0;
  std::uint64_t cageVertices = 0, cageTriangles = 0, points = 0, faces = 0, faceIndices = 0;
  std::uint64_t vertexNonZeros = 0, faceNonZeros = 0;
  char fingerprint[16] = {};
};

std::uint64_t bodyBytes(const Header& h) {
  return 24 * h.cageVertices + 12 * h.cageTriangles + 24 * h.points + 4 * (h.faces + 1) + 4 * h.faceIndices +
         8 * (h.points + 1) + 12 * h.vertexNonZeros + 8 * (h.points + 1) + 12 * h.faceNonZeros + h.points;
}

// Writes little-endian values straight to the output stream with a running CRC-32 (no copy of
// the file in memory: a 20 MB weights file cost 20 MB of fresh pages).
class Writer {
 public:
  explicit Writer(std::ostream& out) : out_(out) {}
  void raw(const void* p, std::size_t n) {
    if (n == 0) return;  // empty arrays: data() may be null
    crc_.update(p, n);
    out_.write(static_cast<const char*>(p), static_cast<std::streamsize>(n));
  }
  void u32(std::uint32_t v) { raw(&v, 4); }
  void u64(std::uint64_t v) { raw(&v, 8); }
  template <class T>
  void array(const std::vector<T>& v) { raw(v.data(), v.size() * sizeof(T)); }
  // The checksum of everything written so far, written after it (not part of itself).
  void crcTrailer() {
    const std::uint32_t c = crc_.value();
    out_.write(reinterpret_cast<const char*>(&c), 4);
  }

 private:
  std::ostream& out_;
  detail::Crc32 crc_;
};

class Reader {
 public:
  Reader(const std::vector<char>& data, const std::string& path) : data_(data), path_(path) {}
  void raw(void* p, std::size_t n) {
    if (n > data_.size() - pos_) throw Error(ExitCode::DataError, path_, "truncated weights file");
    if (n == 0) return;  // empty arrays: data() may be null, which memcpy must not see
    std::memcpy(p, data_.data() + pos_, n);
    pos_ += n;
  }
  std::uint32_t u32() { std::uint32_t v; raw(&v, 4); return v; }
  std::uint64_t u64() { std::uint64_t v; raw(&v, 8); return v; }
  template <class T>
  void array(std::vector<T>& v, std::uint64_t n) {
    v.resize(n);
    raw(v.data(), n * sizeof(T));
  }

 private:
  const std::vector<char>& data_;
  const std::string& path_;
  std::size_t pos_ = 0;
};

[[noreturn]] void corrupt(const std::string& path, const std::string& what) {
  throw Error(ExitCode::DataError, path, "corrupt weights file: " + what);
}

void checkRows(const SparseRows& rows, std::uint64_t columnLimit, const char* name, const std::string& path) {
  if (rows.offsets.front() != 0 || rows.offsets.back() != rows.values.size())
    corrupt(path, std::string(name) + " row offsets do not cover the values");
  for (std::size_t r = 0; r + 1 < rows.offsets.size(); ++r)
    if (rows.offsets[r + 1] < rows.offsets[r]) corrupt(path, fmt::format("{} row offsets decrease at row {}", name, r));
  for (std::uint32_t c : rows.columns)
    if (c >= columnLimit) corrupt(path, fmt::format("{} column {} is out of range", name, c));
  for (std::size_t k = 0; k < rows.values.size(); ++k)
    if (!std::isfinite(rows.values[k])) corrupt(path, fmt::format("{} value {} is not finite", name, k));
}

}  // namespace

const char* methodName(WeightMethod m) {
  switch (m) {
    case WeightMethod::Harmonic: return "harmonic";
    case WeightMethod::MeanValue: return "mvc";
    case WeightMethod::Green: return "green";
    case WeightMethod::PositiveMeanValue: return "pmvc";
  }
  return "unknown";
}

void SparseRows::appendDense(const double* row, std::size_t n) {
  for (std::size_t k = 0; k < n; ++k)
    if (row[k] != 0.0) {
      columns.push_back(static_cast<std::uint32_t>(k));
      values.push_back(row[k]);
    }
  offsets.push_back(values.size());
}

bool isCsvPath(const std::string& path) {
  return path.size() >= 4 && std::equal(path.end() - 4, path.end(), ".csv", [](char a, char b) {
           return std::tolower(static_cast<unsigned char>(a)) == b;
         });
}

void writeWeightsFile(const std::string& path, const BoundWeights& w) {
  const std::size_t points = w.model.points.size();
  if (w.vertexWeights.rows() != points || w.faceWeights.rows() != points || w.pointFlags.size() != points)
    throw Error(ExitCode::Internal, path, "weights rows do not match the model's points");
  checkOutputWritable(path);

  AtomicOutput output(path);
  {
    std::ofstream file(output.temporaryPath(), std::ios::binary);
    if (!file) throw Error(ExitCode::CannotCreate, path, std::string("cannot create: ") + std::strerror(errno));
    Writer out(file);
    out.raw(kMagic, 8);
    out.u32(kWeightsFormatVersion);
    out.u32(static_cast<std::uint32_t>(w.method));
    out.u64(w.cageVertices.size());
    out.u64(w.cageTriangles.size());
    out.u64(points);
    out.u64(w.model.faceCount());
    out.u64(w.model.faceIndices.size());
    out.u64(w.vertexWeights.nonZeros());
    out.u64(w.faceWeights.nonZeros());
    char fingerprint[16] = {};
    std::memcpy(fingerprint, w.cageFingerprint.data(), std::min<std::size_t>(16, w.cageFingerprint.size()));
    out.raw(fingerprint, 16);
    out.u64(0);  // reserved
    out.array(w.cageVertices);
    out.array(w.cageTriangles);
    out.array(w.model.points);
    out.array(w.model.faceOffsets);
    out.array(w.model.faceIndices);
    for (const SparseRows* rows : {&w.vertexWeights, &w.faceWeights}) {
      out.array(rows->offsets);
      out.array(rows->columns);
      out.array(rows->values);
    }
    out.array(w.pointFlags);
    out.crcTrailer();
    file.close();
    if (file.fail()) throw Error(ExitCode::CannotCreate, path, "write failed (disk full?)");
  }
  output.commit();
}

BoundWeights readWeightsFile(const std::string& path) {
  checkInputFile(path);
  std::ifstream file(path, std::ios::binary | std::ios::ate);
  if (!file) throw Error(ExitCode::NoInput, path, std::string("cannot open: ") + std::strerror(errno));
  const std::streamoff size = file.tellg();
  if (size < 0) throw Error(ExitCode::NoInput, path, "cannot read");
  if (static_cast<std::uint64_t>(size) < kHeaderBytes + 4) {
    if (size == 0) throw Error(ExitCode::DataError, path, "empty file: not a cagebake weights file");
    corrupt(path, "too short for the header");
  }
  std::vector<char> header(kHeaderBytes);
  file.seekg(0);
  file.read(header.data(), kHeaderBytes);
  if (std::memcmp(header.data(), kMagic, 8) != 0)
    throw Error(ExitCode::DataError, path, "not a cagebake weights file (bad magic)");

  Header h;
  {
    Reader r(header, path);
    char magic[8];
    r.raw(magic, 8);
    h.version = r.u32();
    h.method = r.u32();
    h.cageVertices = r.u64();
    h.cageTriangles = r.u64();
    h.points = r.u64();
    h.faces = r.u64();
    h.faceIndices = r.u64();
    h.vertexNonZeros = r.u64();
    h.faceNonZeros = r.u64();
    r.raw(h.fingerprint, 16);
  }
  if (h.version != kWeightsFormatVersion)
    throw Error(ExitCode::DataError, path,
                fmt::format("unsupported weights format version {} (this build reads version {})", h.version,
                            kWeightsFormatVersion));
  if (h.method > 3) corrupt(path, fmt::format("unknown method {}", h.method));
  for (std::uint64_t c : {h.cageVertices, h.cageTriangles, h.points, h.faces, h.faceIndices, h.vertexNonZeros, h.faceNonZeros})
    if (c > kMaxCount) corrupt(path, fmt::format("implausible count {} in the header", c));
  const std::uint64_t expected = kHeaderBytes + bodyBytes(h) + 4;
  if (expected != static_cast<std::uint64_t>(size))
    corrupt(path, fmt::format("size is {} bytes but the header describes {} (truncated or damaged)", size, expected));

  // The size now matches the header, so every allocation below is bounded by the file.
  std::vector<char> data(static_cast<std::size_t>(size));
  file.seekg(0);
  file.read(data.data(), size);
  if (!file) throw Error(ExitCode::NoInput, path, "read error");
  std::uint32_t stored;
  std::memcpy(&stored, data.data() + size - 4, 4);
  detail::Crc32 crc;
  crc.update(data.data(), static_cast<std::size_t>(size) - 4);
  if (crc.value() != stored) corrupt(path, "checksum mismatch (the file was modified or damaged)");

  BoundWeights w;
  w.method = static_cast<WeightMethod>(h.method);
  w.cageFingerprint.assign(h.fingerprint, 16);
  Reader r(data, path);
  std::vector<char> skip(kHeaderBytes);
  r.raw(skip.data(), kHeaderBytes);
  r.array(w.cageVertices, h.cageVertices);
  r.array(w.cageTriangles, h.cageTriangles);
  r.array(w.model.points, h.points);
  r.array(w.model.faceOffsets, h.faces + 1);
  r.array(w.model.faceIndices, h.faceIndices);
  for (SparseRows* rows : {&w.vertexWeights, &w.faceWeights}) {
    r.array(rows->offsets, h.points + 1);
    r.array(rows->columns, rows == &w.vertexWeights ? h.vertexNonZeros : h.faceNonZeros);
    r.array(rows->values, rows == &w.vertexWeights ? h.vertexNonZeros : h.faceNonZeros);
  }
  r.array(w.pointFlags, h.points);

  for (const Vec3& p : w.cageVertices)
    if (!isFinite(p)) corrupt(path, "non-finite cage vertex");
  for (const Triangle& t : w.cageTriangles)
    for (std::uint32_t v : t)
      if (v >= h.cageVertices) corrupt(path, "cage triangle references a missing vertex");
  for (const Vec3& p : w.model.points)
    if (!isFinite(p)) corrupt(path, "non-finite model point");
  if (w.model.faceOffsets.front() != 0 || w.model.faceOffsets.back() != h.faceIndices)
    corrupt(path, "model face offsets do not cover the face indices");
  for (std::size_t f = 0; f < h.faces; ++f)
    if (w.model.faceOffsets[f + 1] < w.model.faceOffsets[f] + 3) corrupt(path, "model face with fewer than 3 vertices");
  for (std::uint32_t v : w.model.faceIndices)
    if (v >= h.points) corrupt(path, "model face references a missing point");
  checkRows(w.vertexWeights, h.cageVertices, "vertex weight", path);
  checkRows(w.faceWeights, h.cageTriangles, "face weight", path);
  if (w.method != WeightMethod::Green && h.faceNonZeros != 0) corrupt(path, "face weights in a non-Green file");
  return w;
}

void writeWeightsCsv(const std::string& path, const BoundWeights& w) {
  checkOutputWritable(path);
  AtomicOutput output(path);
  {
    std::ofstream out(output.temporaryPath(), std::ios::binary);
    if (!out) throw Error(ExitCode::CannotCreate, path, std::string("cannot create: ") + std::strerror(errno));
    const std::size_t nv = w.cageVertices.size();
    const std::size_t nt = w.method == WeightMethod::Green ? w.cageTriangles.size() : 0;
    // Text built in a buffer with number_text.h (%.17g in the C locale, whatever the process
    // locale: an ostream would write "0,5" under a German global locale) and written in
    // chunks of about 1 MiB.
    std::string chunk;
    for (std::size_t i = 0; i < nv; ++i) {
      chunk += i ? ",w" : "w";
      appendUnsigned(chunk, i);
    }
    for (std::size_t j = 0; j < nt; ++j) {
      chunk += ",psi";
      appendUnsigned(chunk, j);
    }
    chunk += '\n';
    std::vector<double> row(nv + nt);
    for (std::size_t p = 0; p < w.model.points.size(); ++p) {
      std::fill(row.begin(), row.end(), 0.0);
      for (auto k = w.vertexWeights.offsets[p]; k < w.vertexWeights.offsets[p + 1]; ++k)
        row[w.vertexWeights.columns[k]] = w.vertexWeights.values[k];
      for (auto k = w.faceWeights.offsets[p]; k < w.faceWeights.offsets[p + 1]; ++k)
        row[nv + w.faceWeights.columns[k]] = w.faceWeights.values[k];
      for (std::size_t c = 0; c < row.size(); ++c) {
        if (c) chunk += ',';
        appendDouble(chunk, row[c], 17);
      }
      chunk += '\n';
      if (chunk.size() >= (1u << 20)) {
        out.write(chunk.data(), static_cast<std::streamsize>(chunk.size()));
        chunk.clear();
      }
    }
    out.write(chunk.data(), static_cast<std::streamsize>(chunk.size()));
    out.flush();
    if (!out) throw Error(ExitCode::CannotCreate, path, "write failed (disk full?)");
  }
  output.commit();
}

}  // namespace cagebake
