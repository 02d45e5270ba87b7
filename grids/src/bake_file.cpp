// Bake files (.vdb): metadata encoding, weight grids, atomic writing (bake_file_vdb.h).
#include "cagebake/grids/bake_file_vdb.h"

#include <fmt/format.h>
#include <openvdb/io/File.h>
#include <tbb/task_group.h>

#include <algorithm>
#include <cctype>
#include <cstdint>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <functional>
#include <map>
#include <type_traits>
#include <mutex>
#include <sstream>

#include "cagebake/grids/atomic_file.h"
#include "cagebake/grids/bake_grid_spool.h"
#include "cagebake/grids/cage.h"
#include "cagebake/grids/error.h"
#include "cagebake/grids/input_file.h"
#include "cagebake/grids/number_text.h"
#include "text_scan.h"

namespace cagebake {
namespace {

const std::string kPrefix = "cagebake.";

std::string key(const char* name) { return kPrefix + name; }

std::string encodeVertices(const std::vector<Vec3>& v) {
  std::string out;  // "%.17g %.17g %.17g\n" per vertex, in the C locale whatever the process's
  for (const Vec3& p : v) {
    appendDouble(out, p.x, 17);
    out += ' ';
    appendDouble(out, p.y, 17);
    out += ' ';
    appendDouble(out, p.z, 17);
    out += '\n';
  }
  return out;
}

std::string encodeTriangles(const std::vector<Triangle>& t) {
  std::string out;
  char buf[64];
  for (const Triangle& f : t) {
    std::snprintf(buf, sizeof buf, "%u %u %u\n", f[0], f[1], f[2]);
    out += buf;
  }
  return out;
}

[[noreturn]] void bad(const std::string& path, const std::string& message) {
  throw Error(ExitCode::DataError, path, message);
}

// True when `token` spells zero (only '0' digits before any exponent): a number that parses
// to 0 otherwise underflowed, which strtod reported as ERANGE.
bool isZeroLiteral(std::string_view token) {
  for (char c : token) {
    if (c == 'e' || c == 'E' || c == 'p' || c == 'P') break;
    if (c >= '1' && c <= '9') return false;
    if (c == 'x' || c == 'X') continue;
  }
  return true;
}

// Strictly parses `count` whitespace-separated numbers.
std::vector<double> decodeNumbers(const std::string& path, const std::string& what, const std::string& text,
                                  std::size_t count) {
  std::vector<double> out;
  if (count > text.size()) bad(path, "metadata " + what + ": holds fewer numbers than its count says");
  out.reserve(count);
  const char* p = text.c_str();
  const char* end = p + text.size();
  while (true) {
    while (p < end && (*p == ' ' || *p == '\n' || *p == '\t' || *p == '\r')) ++p;
    if (p >= end) break;
    // One whitespace-delimited token, parsed in the C locale's syntax (number_text.h); like
    // strtod's ERANGE, a value that overflows or underflows to zero from non-zero digits is refused.
    const char* next = p;
    while (next < end && !(*next == ' ' || *next == '\n' || *next == '\t' || *next == '\r')) ++next;
    const std::string_view token(p, std::size_t(next - p));
    double x = 0;
    if (!parseDouble(token, x) || !std::isfinite(x) || (x == 0 && !isZeroLiteral(token)))
      bad(path, "metadata " + what + ": not a finite number near " + detail::quoteLine(std::string_view(p, std::min<std::size_t>(12, std::size_t(end - p)))));
    out.push_back(x);
    if (out.size() > count) bad(path, "metadata " + what + ": more numbers than its count says");
    p = next;
  }
  if (out.size() != count)
    bad(path, "metadata " + what + ": " + std::to_string(out.size()) + " numbers, expected " + std::to_string(count));
  return out;
}

// Typed metadata by name from an opened OpenVDB file's MetaMap.
struct MetaMapSource {
  const openvdb::MetaMap& meta;
  bool has(const std::string& name) const { return bool(meta[name]); }
  template <class T>
  T get(const std::string& path, const char* name) const {
    const openvdb::Metadata::ConstPtr m = meta[key(name)];
    if (!m) bad(path, "bake metadata '" + key(name) + "' is missing");
    const auto typed = std::dynamic_pointer_cast<const openvdb::TypedMetadata<T>>(m);
    if (!typed) bad(path, "bake metadata '" + key(name) + "' has type " + m->typeName());
    return typed->value();
  }
};

// Typed metadata by name from the raw bytes of the file's header (readRawMetadata).
struct RawSource {
  std::map<std::string, std::pair<std::string, std::string>> entries;  // name -> (type, bytes)
  std::vector<BakeGridEntry> grids;  // the grid table, in file order
  std::uint64_t fileBytes = 0;
  bool gridOffsets = false;
  bool has(const std::string& name) const { return entries.count(name) != 0; }
  template <class T>
  T get(const std::string& path, const char* name) const {
    const auto it = entries.find(key(name));
    if (it == entries.end()) bad(path, "bake metadata '" + key(name) + "' is missing");
    const std::string& type = it->second.first;
    const std::string& bytes = it->second.second;
    if (type != openvdb::typeNameAsString<T>()) bad(path, "bake metadata '" + key(name) + "' has type " + type);
    if constexpr (std::is_same_v<T, std::string>) {
      return bytes;
    } else {
      static_assert(std::is_trivially_copyable_v<T>);
      if (bytes.size() != sizeof(T)) bad(path, "bake metadata '" + key(name) + "' has the wrong size");
      T value;
      std::memcpy(static_cast<void*>(&value), bytes.data(), sizeof(T));
      return value;
    }
  }
};

// Reads a file front to back with every length checked against the file's size, so that a
// damaged or hostile length is refused before anything is allocated for it.
class BoundedReader {
 public:
  explicit BoundedReader(const std::string& path) : path_(path), in_(path, std::ios::binary) {
    if (!in_) throw Error(ExitCode::NoInput, path, "cannot open the file");
    in_.seekg(0, std::ios::end);
    size_ = std::uint64_t(in_.tellg());
    in_.seekg(0);
  }
  std::uint64_t size() const { return size_; }
  std::uint64_t at() const { return at_; }
  void read(void* out, std::uint64_t n, const char* what) {
    if (n > size_ - at_) bad(path_, std::string("truncated OpenVDB file (in the ") + what + ")");
    in_.read(static_cast<char*>(out), std::streamsize(n));
    if (!in_) bad(path_, std::string("read error in the ") + what);
    at_ += n;
  }
  std::string readString(std::uint64_t n, const char* what) {
    if (n > size_ - at_) bad(path_, std::string("truncated OpenVDB file (in the ") + what + ")");
    std::string text(std::size_t(n), '\0');
    read(text.data(), n, what);
    return text;
  }
  void seek(std::uint64_t to) {
    in_.seekg(std::streamoff(to));
    at_ = to;
  }

 private:
  const std::string& path_;
  std::ifstream in_;
  std::uint64_t size_ = 0, at_ = 0;
};

// The header up to the metadata; returns whether the file has grid offsets.
bool readFileHeader(const std::string& path, BoundedReader& r) {
  std::int64_t magic = 0;
  std::uint32_t version = 0, major = 0, minor = 0;
  char offsets = 0;
  r.read(&magic, 8, "header");
  if (magic != 0x56444220) bad(path, "not an OpenVDB file (bad magic number)");
  r.read(&version, 4, "header");
  // 220 and 221 have one more header byte (a compression flag) before the UUID; cagebake has
  // only ever written 224 (OpenVDB 10), so those are not parsed.
  if (version < 222 || version > 224) bad(path, fmt::format("OpenVDB file format {} is not supported (222 to 224 are)", version));
  r.read(&major, 4, "header");
  r.read(&minor, 4, "header");
  r.read(&offsets, 1, "header");
  r.readString(36, "header");  // the file's UUID
  return offsets != 0;
}

void readMetadataEntries(const std::string& path, BoundedReader& r, RawSource& raw) {
  std::int32_t count = 0;
  r.read(&count, 4, "metadata");
  if (count < 0 || count > 100000) bad(path, fmt::format("damaged OpenVDB file: {} metadata entries", count));
  for (std::int32_t k = 0; k < count; ++k) {
    std::uint32_t n = 0;
    r.read(&n, 4, "metadata");
    std::string name = r.readString(n, "metadata");
    r.read(&n, 4, "metadata");
    std::string type = r.readString(n, "metadata");
    std::int32_t bytes = 0;
    r.read(&bytes, 4, "metadata");
    if (bytes < 0) bad(path, "damaged OpenVDB file: negative metadata size");
    raw.entries[name] = {type, r.readString(std::uint64_t(bytes), "metadata")};
  }
}

// One grid descriptor (unique name, type, instance parent, then its grid, block and end
// offsets); the next descriptor starts at the end offset.
BakeGridEntry readGridDescriptor(const std::string& path, BoundedReader& r, std::int32_t g) {
  BakeGridEntry entry;
  entry.descriptorOffset = r.at();
  std::string fields[3];
  for (std::string& text : fields) {  // name, type, instance parent (all versions read here)
    std::uint32_t n = 0;
    r.read(&n, 4, "grid table");
    if (n > 4096) bad(path, fmt::format("damaged OpenVDB file: grid {} has a name or type of {} bytes", g, n));
    text = r.readString(n, "grid table");
  }
  const std::string gridName = detail::quoteLine(fields[0]);
  std::int64_t gridPos = 0, blockPos = 0, endPos = 0;
  r.read(&gridPos, 8, "grid table");
  r.read(&blockPos, 8, "grid table");
  r.read(&endPos, 8, "grid table");
  if (endPos > std::int64_t(r.size()))
    bad(path, fmt::format("truncated OpenVDB file: grid {} ends at byte {}, the file has {}", gridName, endPos, r.size()));
  if (!(std::int64_t(entry.descriptorOffset) <= gridPos && gridPos <= blockPos && blockPos <= endPos))
    bad(path, "damaged OpenVDB file: inconsistent offsets of grid " + gridName);
  entry.name = std::move(fields[0]);
  entry.type = std::move(fields[1]);
  entry.instanceParent = std::move(fields[2]);
  entry.gridOffset = std::uint64_t(gridPos);
  entry.endOffset = std::uint64_t(endPos);
  return entry;
}

// The grid table (files with grid offsets, as cagebake writes them): each descriptor is
// followed by its grid. Checked here so that a truncated file is refused before OpenVDB reads
// garbage lengths from it.
void readGridTable(const std::string& path, BoundedReader& r, RawSource& raw) {
  std::int32_t grids = 0;
  r.read(&grids, 4, "grid table");
  if (grids < 0 || grids > 10000000) bad(path, fmt::format("damaged OpenVDB file: {} grids", grids));
  raw.grids.reserve(std::size_t(std::min(grids, 100000)));
  for (std::int32_t g = 0; g < grids; ++g) {
    raw.grids.push_back(readGridDescriptor(path, r, g));
    r.seek(raw.grids.back().endOffset);
  }
}

// The file header and file-level metadata of an OpenVDB file (format 222..224), parsed
// strictly with every length checked against the file: the metadata of a damaged or hostile
// file is refused before OpenVDB itself reads anything.
RawSource readRawMetadata(const std::string& path) {
  checkInputFile(path);  // missing, unreadable or a directory (which opens, then fails on the first read): 66
  BoundedReader r(path);
  if (r.size() == 0) bad(path, "empty file: not an OpenVDB bake");
  RawSource raw;
  raw.fileBytes = r.size();
  raw.gridOffsets = readFileHeader(path, r);
  readMetadataEntries(path, r, raw);
  if (raw.gridOffsets) readGridTable(path, r, raw);
  return raw;
}


// OpenVDB writes a random UUID into every file header (bytes 21..56 of a version-224 file:
// magic, file version, library major and minor, the grid-offsets flag, then 36 ASCII
// characters). Replacing it with a hash of the rest of the file makes equal bakes bitwise equal
// and keeps the UUID's purpose: files with the same tag have the same contents.
// The file's content hash: two 64-bit FNV-style chains over every byte after the UUID, in order.
struct ContentHash {
  std::uint64_t h1 = 1469598103934665603ull, h2 = 1099511628211ull * 7919;
  void add(const unsigned char* buf, std::size_t n) {
    for (std::size_t k = 0; k < n; ++k) {
      h1 = (h1 ^ buf[k]) * 1099511628211ull;
      h2 = (h2 ^ buf[k]) * 0x100000001b3ull + 0x9e3779b97f4a7c15ull;
    }
  }
};
constexpr long kUuidOffset = 21, kUuidLength = 36;
constexpr std::uint64_t kHashedFrom = std::uint64_t(kUuidOffset + kUuidLength);

// Adds bytes [at, to) of f to h (to = UINT64_MAX: to the end); false on a short read.
bool hashFileRange(std::FILE* f, std::uint64_t at, std::uint64_t to, ContentHash& h) {
  if (std::fseek(f, long(at), SEEK_SET) != 0) return false;
  unsigned char buf[1 << 16];
  while (at < to) {
    const std::size_t want = std::size_t(std::min<std::uint64_t>(sizeof buf, to - at));
    const std::size_t n = std::fread(buf, 1, want, f);
    h.add(buf, n);
    at += n;
    if (n < want) return to == UINT64_MAX && !std::ferror(f);
  }
  return true;
}

// The hash of [kHashedFrom, to) of `path`, computed beside other work (the merge's table build):
// the bytes before `to` are final when it starts. ok is false when they could not be read.
struct PrefixHash {
  ContentHash hash;
  std::uint64_t to = kHashedFrom;
  bool ok = false;
  void run(const std::string& path) {
    std::FILE* f = std::fopen(path.c_str(), "rb");
    ok = f && hashFileRange(f, kHashedFrom, to, hash);
    if (f) std::fclose(f);
  }
};

// `prefix`: the hash of the file's first bytes, already computed (nullptr: none).
void replaceUuidWithContentHash(const std::string& path, const PrefixHash* prefix = nullptr) {
  std::FILE* f = std::fopen(path.c_str(), "r+b");
  if (!f) throw Error(ExitCode::CannotCreate, path, "cannot reopen the bake to finish it");
  char uuid[kUuidLength];
  bool ok = std::fseek(f, kUuidOffset, SEEK_SET) == 0 && std::fread(uuid, 1, kUuidLength, f) == std::size_t(kUuidLength);
  for (int k = 0; ok && k < kUuidLength; ++k) {
    const bool dash = k == 8 || k == 13 || k == 18 || k == 23;
    ok = dash ? uuid[k] == '-' : std::isxdigit(static_cast<unsigned char>(uuid[k])) != 0;
  }
  if (!ok) {  // not the layout this was written for: leave OpenVDB's tag
    std::fclose(f);
    return;
  }
  ContentHash hash = prefix && prefix->ok ? prefix->hash : ContentHash{};
  const std::uint64_t from = prefix && prefix->ok ? prefix->to : kHashedFrom;
  ok = hashFileRange(f, from, UINT64_MAX, hash);
  const std::uint64_t h1 = hash.h1, h2 = hash.h2;
  char tag[40];
  std::snprintf(tag, sizeof tag, "%08x-%04x-%04x-%04x-%04x%08x", unsigned(h1 >> 32), unsigned((h1 >> 16) & 0xffff),
                unsigned(h1 & 0xffff), unsigned(h2 >> 48), unsigned((h2 >> 32) & 0xffff), unsigned(h2 & 0xffffffff));
  ok = ok && std::fseek(f, kUuidOffset, SEEK_SET) == 0 && std::fwrite(tag, 1, kUuidLength, f) == std::size_t(kUuidLength);
  if (std::fclose(f) != 0 || !ok) throw Error(ExitCode::CannotCreate, path, "cannot finish the bake file");
}

// io::File::write ignores the stream's state, so a full disk leaves a truncated file behind a
// successful call. The same archive writer (Archive::write with seekable = true, what
// io::File uses) into a stream we check after closing it.
class CheckedArchiveWriter : public openvdb::io::Archive {
 public:
  void writeFile(const std::string& path, const std::string& target, const openvdb::GridPtrVec& grids,
                 const openvdb::MetaMap& meta, const BakeTrailerWriter& trailer) const {
    std::ofstream os(path, std::ios::out | std::ios::binary | std::ios::trunc);
    if (!os) throw Error(ExitCode::CannotCreate, target, std::string("cannot write: ") + std::strerror(errno));
    errno = 0;  // what a failed write leaves here is the reason
    Archive::write(os, grids, /*seekable=*/true, meta);
    if (trailer && os) {  // after the last grid, where OpenVDB's readers never look
      os.flush();         // the trailer may read the grids back from `path`
      trailer(os, path);
    }
    os.close();
    if (os.fail())
      throw Error(ExitCode::CannotCreate, target,
                  std::string("cannot write the bake (") + (errno ? std::strerror(errno) : "write error") +
                      "): no file written");
  }
};

}  // namespace

std::string weightGridName(std::size_t vertex, std::size_t vertexCount) {
  const std::size_t width = std::to_string(vertexCount > 0 ? vertexCount - 1 : 0).size();
  std::string index = std::to_string(vertex);
  if (index.size() < width) index.insert(0, width - index.size(), '0');
  return "w." + index;
}

std::string levelGridName(const std::string& base, int level) { return base + "_level_" + std::to_string(level); }

std::string leafMaskGridName(int level) { return levelGridName("leaves", level); }

void initializeOpenVdb() {
  static std::once_flag once;
  std::call_once(once, [] { openvdb::initialize(); });
}

openvdb::math::Transform::Ptr bakeTransform(const BakeGridLayout& layout) {
  auto xf = openvdb::math::Transform::createLinearTransform(layout.voxelSize);
  xf->postTranslate(openvdb::Vec3d(layout.origin.x, layout.origin.y, layout.origin.z));
  return xf;
}

openvdb::FloatGrid::Ptr makeWeightGrid(const BakeGridLayout& layout, std::size_t vertex, std::size_t vertexCount,
                                       const std::int64_t* samples, const double* values, std::size_t count,
                                       double pruneTolerance) {
  auto grid = openvdb::FloatGrid::create(0.0f);
  grid->setTransform(bakeTransform(layout));
  grid->setName(weightGridName(vertex, vertexCount));
  grid->setGridClass(openvdb::GRID_UNKNOWN);
  grid->insertMeta(key("vertex"), openvdb::Int64Metadata(std::int64_t(vertex)));
  auto acc = grid->getAccessor();
  const SampleIndex index = layout.index();
  for (std::size_t k = 0; k < count; ++k) {
    if (!(std::fabs(values[k]) >= pruneTolerance)) continue;
    const auto c = index.ijk(samples[k]);
    acc.setValue(openvdb::Coord(int(c[0]), int(c[1]), int(c[2])), float(values[k]));
  }
  setGridChecksum(*grid);
  return grid;
}

std::uint64_t gridChecksum(const openvdb::MaskGrid& grid) {
  // The float grids' scheme (below) with the value word 1.0f for every active voxel, and a
  // tile's voxel count after it.
  std::uint64_t h = 0x84222325cbf29ce4ull;
  const auto mix = [&h](std::uint64_t word) {
    h ^= word;
    h *= 0x9e3779b97f4a7c15ull;
    h ^= h >> 29;
  };
  constexpr std::uint64_t kOne = 0x3f800000ull;  // the bits of 1.0f
  std::uint64_t count = 0;
  for (auto it = grid.tree().cbeginValueOn(); it; ++it) {
    const openvdb::Coord c = it.getCoord();
    mix(std::uint64_t(std::uint32_t(c.x())) | (std::uint64_t(std::uint32_t(c.y())) << 32));
    mix(std::uint64_t(std::uint32_t(c.z())) | (kOne << 32));
    if (it.isTileValue()) mix(it.getVoxelCount());
    ++count;
  }
  mix(count);
  return h;
}

void setGridChecksum(openvdb::MaskGrid& grid) {
  grid.insertMeta(key("checksum"), openvdb::Int64Metadata(std::int64_t(gridChecksum(grid))));
}

void checkGridChecksum(const std::string& path, const openvdb::MaskGrid& grid) {
  const auto typed = std::dynamic_pointer_cast<const openvdb::Int64Metadata>(grid[key("checksum")]);
  if (!typed) bad(path, fmt::format("grid {} has no cagebake checksum", grid.getName()));
  if (std::uint64_t(typed->value()) != gridChecksum(grid))
    bad(path, fmt::format("grid {} fails its checksum (damaged file)", grid.getName()));
}

openvdb::math::Transform::Ptr levelTransform(const BakeGridLayout& layout, int level) {
  auto xf = openvdb::math::Transform::createLinearTransform(std::ldexp(layout.voxelSize, level));
  xf->postTranslate(openvdb::Vec3d(layout.origin.x, layout.origin.y, layout.origin.z));
  return xf;
}

std::uint64_t gridChecksum(const openvdb::FloatGrid& grid) {
  // Word-wise (GridChecksum: two 64-bit mixing rounds per value): a byte-wise hash cost more to
  // verify than reading the grids.
  GridChecksum h;
  if (grid.tree().activeTileCount() == 0) {
    // Voxels only (every weight grid): leaf by leaf, the same order as the tree's value
    // iterator, several times faster; within a leaf the mask's words and set bits directly
    // (offset n is local voxel (n >> 6, (n >> 3) & 7, n & 7)), half the time of its iterator.
    using LeafT = openvdb::FloatGrid::TreeType::LeafNodeType;
    for (auto leaf = grid.tree().cbeginLeaf(); leaf; ++leaf) {
      const openvdb::Coord o = leaf->origin();
      const float* data = leaf->buffer().data();
      const auto& mask = leaf->getValueMask();
      for (openvdb::Index w = 0; w < LeafT::NodeMaskType::WORD_COUNT; ++w)
        for (openvdb::Index64 bits = mask.template getWord<openvdb::Index64>(w); bits; bits &= bits - 1) {
          const unsigned n = unsigned(w * 64) + unsigned(__builtin_ctzll(bits));
          h.value(o.x() + int(n >> 6), o.y() + int((n >> 3) & 7u), o.z() + int(n & 7u), data[n]);
        }
    }
  } else {
    for (auto it = grid.tree().cbeginValueOn(); it; ++it) {
      const openvdb::Coord c = it.getCoord();
      h.value(c.x(), c.y(), c.z(), *it);
      if (it.isTileValue()) h.mix(it.getVoxelCount());
    }
  }
  return h.finish();
}

void setGridChecksum(openvdb::FloatGrid& grid) {
  grid.insertMeta(key("checksum"), openvdb::Int64Metadata(std::int64_t(gridChecksum(grid))));
}

std::uint64_t storedGridChecksum(const std::string& path, const openvdb::FloatGrid& grid) {
  const auto m = grid[key("checksum")];
  const auto typed = std::dynamic_pointer_cast<const openvdb::Int64Metadata>(m);
  if (!typed) bad(path, fmt::format("grid {} has no cagebake checksum", grid.getName()));
  return std::uint64_t(typed->value());
}

void throwGridChecksumMismatch(const std::string& path, const openvdb::FloatGrid& grid) {
  bad(path, fmt::format("grid {} fails its checksum (damaged file)", grid.getName()));
}

void checkGridChecksum(const std::string& path, const openvdb::FloatGrid& grid) {
  if (storedGridChecksum(path, grid) != gridChecksum(grid)) throwGridChecksumMismatch(path, grid);
}

namespace {

// The file-level metadata of bake `m`; cagebake.table / cagebake.part_table only when `trailer`
// writes that section.
openvdb::MetaMap bakeMetaMap(const BakeMetadata& m, bool trailer) {
  openvdb::MetaMap meta;
  meta.insertMeta(key("format"), openvdb::StringMetadata(kBakeFormatName));
  meta.insertMeta(key("format_version"), openvdb::Int32Metadata(m.formatVersion));
  meta.insertMeta(key("tool_version"), openvdb::StringMetadata(m.toolVersion));
  meta.insertMeta(key("method"), openvdb::StringMetadata(m.method));
  meta.insertMeta(key("cage_vertex_count"), openvdb::Int64Metadata(std::int64_t(m.cageVertices.size())));
  meta.insertMeta(key("cage_triangle_count"), openvdb::Int64Metadata(std::int64_t(m.cageTriangles.size())));
  meta.insertMeta(key("cage_vertices"), openvdb::StringMetadata(encodeVertices(m.cageVertices)));
  meta.insertMeta(key("cage_triangles"), openvdb::StringMetadata(encodeTriangles(m.cageTriangles)));
  meta.insertMeta(key("cage_fingerprint"), openvdb::StringMetadata(m.cageFingerprint));
  meta.insertMeta(key("resolution"), openvdb::Int32Metadata(m.layout.resolution));
  meta.insertMeta(key("margin"), openvdb::Int32Metadata(m.layout.margin));
  meta.insertMeta(key("voxel_size"), openvdb::DoubleMetadata(m.layout.voxelSize));
  meta.insertMeta(key("origin"), openvdb::Vec3DMetadata(openvdb::Vec3d(m.layout.origin.x, m.layout.origin.y, m.layout.origin.z)));
  meta.insertMeta(key("dims"), openvdb::Vec3IMetadata(openvdb::Vec3i(m.layout.dims[0], m.layout.dims[1], m.layout.dims[2])));
  meta.insertMeta(key("tolerance"), openvdb::DoubleMetadata(m.tolerance));
  meta.insertMeta(key("residual_target"), openvdb::DoubleMetadata(m.residualTarget));
  meta.insertMeta(key("tiny_theta"), openvdb::DoubleMetadata(m.tinyTheta));
  meta.insertMeta(key("prune_tolerance"), openvdb::DoubleMetadata(m.pruneTolerance));
  meta.insertMeta(key("max_residual"), openvdb::DoubleMetadata(m.maxResidual));
  meta.insertMeta(key("max_iterations"), openvdb::Int32Metadata(m.maxIterations));
  meta.insertMeta(key("max_unity_error"), openvdb::DoubleMetadata(m.maxUnityError));
  meta.insertMeta(key("max_linear_error"), openvdb::DoubleMetadata(m.maxLinearError));
  meta.insertMeta(key("solver_stats"), openvdb::StringMetadata(m.statsJson));
  // Only with the trailer that writes the section: a bake read and written again (tests, tools)
  // without one is a bake without a table, read from its grids.
  if (!m.handlesJson.empty()) meta.insertMeta(key("handles"), openvdb::StringMetadata(m.handlesJson));
  if (m.tableVersion > 0 && trailer) meta.insertMeta(key("table"), openvdb::Int32Metadata(m.tableVersion));
  if (m.formatVersion == kBakeFormatVersionAdaptive) {
    meta.insertMeta(key("levels"), openvdb::Int32Metadata(m.levels));
    for (int k = 0; k < m.levels; ++k) {
      meta.insertMeta(key(("level_" + std::to_string(k) + "_samples").c_str()),
                      openvdb::Int64Metadata(m.levelSamples.at(std::size_t(k))));
      meta.insertMeta(key(("level_" + std::to_string(k) + "_leaves").c_str()),
                      openvdb::Int64Metadata(m.levelLeaves.at(std::size_t(k))));
    }
  }

  if (m.partial) {  // docs/farm.md
    meta.insertMeta(key("part_first_vertex"), openvdb::Int64Metadata(m.partFirst));
    meta.insertMeta(key("part_last_vertex"), openvdb::Int64Metadata(m.partLast));
    meta.insertMeta(key("part_bake"), openvdb::StringMetadata(m.partBake));
    meta.insertMeta(key("part_checks"), openvdb::StringMetadata(m.partChecks));
    if (m.partTableVersion > 0 && trailer) meta.insertMeta(key("part_table"), openvdb::Int32Metadata(m.partTableVersion));
  }
  return meta;
}

// The OpenVDB file header (magic, versions, grid offsets, a UUID), as Archive::write starts it.
class HeaderWriter : public openvdb::io::Archive {
 public:
  void header(std::ostream& os) const { writeHeader(os, /*seekable=*/true); }
};

}  // namespace

void writeBakeFile(const std::string& path, const BakeMetadata& m, const openvdb::GridPtrVec& grids,
                   const BakeTrailerWriter& trailer) {
  initializeOpenVdb();
  const openvdb::MetaMap meta = bakeMetaMap(m, bool(trailer));

  AtomicOutput out(path);
  try {
    CheckedArchiveWriter().writeFile(out.temporaryPath(), path, grids, meta, trailer);
    replaceUuidWithContentHash(out.temporaryPath());
  } catch (const openvdb::Exception& e) {
    throw Error(ExitCode::CannotCreate, path, std::string("cannot write the bake: ") + e.what());
  }
  out.commit();
}

void writeBakeFileFromSpool(const std::string& path, const BakeMetadata& m, BakeGridSpool& spool,
                            const BakeTrailerWriter& trailer) {
  initializeOpenVdb();
  const openvdb::MetaMap meta = bakeMetaMap(m, bool(trailer));
  AtomicOutput out(path);
  {
    std::vector<char> buffer(std::size_t(1) << 20);
    std::ofstream os;
    os.rdbuf()->pubsetbuf(buffer.data(), std::streamsize(buffer.size()));
    os.open(out.temporaryPath(), std::ios::out | std::ios::binary | std::ios::trunc);
    if (!os) throw Error(ExitCode::CannotCreate, path, std::string("cannot write: ") + std::strerror(errno));
    errno = 0;
    // Archive::write's header, metadata and grid count, then the spooled grids in file order.
    HeaderWriter().header(os);
    meta.writeMeta(os);
    const std::int32_t count = spool.gridCount();
    os.write(reinterpret_cast<const char*>(&count), sizeof count);
    spool.copyTo(os);
    if (trailer && os) {
      os.flush();  // the trailer may read the grids back
      trailer(os, out.temporaryPath());
    }
    os.close();
    if (os.fail())
      throw Error(ExitCode::CannotCreate, path,
                  std::string("cannot write the bake (") + (errno ? std::strerror(errno) : "write error") + "): no file written");
  }
  replaceUuidWithContentHash(out.temporaryPath());
  out.commit();
}

void writeBakeFileCopyingGrids(const std::string& path, const BakeMetadata& m, const std::vector<CopiedGrid>& grids,
                               const BakeTrailerWriter& trailer) {
  initializeOpenVdb();
  const openvdb::MetaMap meta = bakeMetaMap(m, bool(trailer));
  AtomicOutput out(path);
  PrefixHash prefix;
  {
    std::ofstream os(out.temporaryPath(), std::ios::out | std::ios::binary | std::ios::trunc);
    if (!os) throw Error(ExitCode::CannotCreate, path, std::string("cannot write: ") + std::strerror(errno));
    errno = 0;
    HeaderWriter().header(os);
    meta.writeMeta(os);
    const std::int32_t count = std::int32_t(grids.size());
    os.write(reinterpret_cast<const char*>(&count), sizeof count);
    for (const CopiedGrid& g : grids) {
      // Archive::writeGrid: the descriptor's name, type and instance parent, then the grid's
      // start, block and end offsets in the file, then the grid. Only those offsets move.
      const BakeGridEntry& e = g.entry;
      const std::uint64_t bytes = e.endOffset - e.descriptorOffset, at = e.gridOffset - e.descriptorOffset - 24;
      std::int64_t offsets[3];
      if (e.gridOffset < e.descriptorOffset + 24 || e.endOffset < e.gridOffset) bad(g.source, "damaged grid table at grid " + e.name);
      std::memcpy(offsets, g.bytes + at, sizeof offsets);
      if (offsets[0] != std::int64_t(e.gridOffset) || offsets[2] != std::int64_t(e.endOffset))
        bad(g.source, "damaged grid table at grid " + e.name);
      const std::int64_t shift = std::int64_t(os.tellp()) - std::int64_t(e.descriptorOffset);
      for (std::int64_t& o : offsets) o += shift;
      os.write(g.bytes, std::streamsize(at));
      os.write(reinterpret_cast<const char*>(offsets), sizeof offsets);
      os.write(g.bytes + at + 24, std::streamsize(bytes - at - 24));
    }
    if (trailer && os) {
      os.flush();
      // The content hash of the header and the grids (final now) runs beside the trailer (the
      // merge's table build): the same bytes in the same order, so the same UUID, sooner.
      prefix.to = std::uint64_t(os.tellp());
      tbb::task_group hashing;
      hashing.run([&] { prefix.run(out.temporaryPath()); });
      try {
        trailer(os, out.temporaryPath());
      } catch (...) {
        hashing.wait();
        throw;
      }
      hashing.wait();
    }
    os.close();
    if (os.fail())
      throw Error(ExitCode::CannotCreate, path,
                  std::string("cannot write the bake (") + (errno ? std::strerror(errno) : "write error") + "): no file written");
  }
  replaceUuidWithContentHash(out.temporaryPath(), &prefix);
  out.commit();
}

// Version 2: cagebake.levels and the per-level counts. The coarsest level's grid spacing
// 2^(levels-1) voxels must still fit the layout (its first cell spans the dims).
template <class Source>
void parseLevels(const std::string& path, const Source& meta, BakeMetadata& m) {
  m.levels = meta.template get<std::int32_t>(path, "levels");
  if (m.levels < 1 || m.levels > kBakeMaxLevels)
    bad(path, fmt::format("bake metadata 'cagebake.levels' is {} (expected 1 to {})", m.levels, kBakeMaxLevels));
  m.levelSamples.resize(std::size_t(m.levels));
  m.levelLeaves.resize(std::size_t(m.levels));
  for (int k = 0; k < m.levels; ++k) {
    const std::string samples = "level_" + std::to_string(k) + "_samples", leaves = "level_" + std::to_string(k) + "_leaves";
    m.levelSamples[std::size_t(k)] = meta.template get<std::int64_t>(path, samples.c_str());
    m.levelLeaves[std::size_t(k)] = meta.template get<std::int64_t>(path, leaves.c_str());
    if (m.levelSamples[std::size_t(k)] < 0 || m.levelLeaves[std::size_t(k)] < 0)
      bad(path, fmt::format("bake metadata: level {} has a negative sample or leaf count", k));
  }
}

template <class Source>
void parseFormat(const std::string& path, const Source& meta, BakeMetadata& m) {
  if (meta.template get<std::string>(path, "format") != kBakeFormatName)
    bad(path, "bake metadata 'cagebake.format' is not '" + std::string(kBakeFormatName) + "'");
  m.formatVersion = meta.template get<std::int32_t>(path, "format_version");
  if (m.formatVersion != kBakeFormatVersion && m.formatVersion != kBakeFormatVersionAdaptive)
    bad(path, fmt::format("bake format version {} (this build reads versions {} and {})", m.formatVersion,
                          kBakeFormatVersion, kBakeFormatVersionAdaptive));
  m.toolVersion = meta.template get<std::string>(path, "tool_version");
  m.method = meta.template get<std::string>(path, "method");
  if (m.method != "harmonic") bad(path, "bake method '" + m.method + "' (expected 'harmonic')");
}

// The cage as stored (vertices, triangles), checked against its fingerprint.
template <class Source>
void parseCage(const std::string& path, const Source& meta, BakeMetadata& m) {
  const std::int64_t nv = meta.template get<std::int64_t>(path, "cage_vertex_count");
  const std::int64_t nt = meta.template get<std::int64_t>(path, "cage_triangle_count");
  if (nv < 4 || nt < 4 || nv > (std::int64_t(1) << 26) || nt > (std::int64_t(1) << 27))
    bad(path, fmt::format("bake metadata: implausible cage size ({} vertices, {} triangles)", nv, nt));
  const auto xyz = decodeNumbers(path, "cage_vertices", meta.template get<std::string>(path, "cage_vertices"), std::size_t(3 * nv));
  const auto tri = decodeNumbers(path, "cage_triangles", meta.template get<std::string>(path, "cage_triangles"), std::size_t(3 * nt));
  m.cageVertices.resize(std::size_t(nv));
  for (std::int64_t v = 0; v < nv; ++v) m.cageVertices[std::size_t(v)] = {xyz[std::size_t(3 * v)], xyz[std::size_t(3 * v + 1)], xyz[std::size_t(3 * v + 2)]};
  m.cageTriangles.resize(std::size_t(nt));
  for (std::int64_t t = 0; t < nt; ++t)
    for (int k = 0; k < 3; ++k) {
      const double x = tri[std::size_t(3 * t + k)];
      if (x < 0 || x >= double(nv) || x != std::floor(x)) bad(path, fmt::format("bake metadata: cage triangle {} has a bad vertex index", t));
      m.cageTriangles[std::size_t(t)][std::size_t(k)] = std::uint32_t(x);
    }
  m.cageFingerprint = meta.template get<std::string>(path, "cage_fingerprint");
  if (cageFingerprint(m.cageVertices, m.cageTriangles) != m.cageFingerprint)
    bad(path, "bake metadata: the stored cage does not match its fingerprint (damaged file)");
}

template <class Source>
void parseGridLayout(const std::string& path, const Source& meta, BakeMetadata& m) {
  m.layout.resolution = meta.template get<std::int32_t>(path, "resolution");
  m.layout.margin = meta.template get<std::int32_t>(path, "margin");
  m.layout.voxelSize = meta.template get<double>(path, "voxel_size");
  const auto o = meta.template get<openvdb::Vec3d>(path, "origin");
  const auto d = meta.template get<openvdb::Vec3i>(path, "dims");
  m.layout.origin = {o[0], o[1], o[2]};
  m.layout.dims = {d[0], d[1], d[2]};
  if (!(m.layout.voxelSize > 0) || !std::isfinite(m.layout.voxelSize) || !std::isfinite(o[0] + o[1] + o[2]) ||
      d[0] < 1 || d[1] < 1 || d[2] < 1 || d[0] > 65536 || d[1] > 65536 || d[2] > 65536)
    bad(path, "bake metadata: bad grid layout (voxel size, origin or dims)");
}

template <class Source>
void parseSolverFigures(const std::string& path, const Source& meta, BakeMetadata& m) {
  m.tolerance = meta.template get<double>(path, "tolerance");
  m.residualTarget = meta.template get<double>(path, "residual_target");
  m.tinyTheta = meta.template get<double>(path, "tiny_theta");
  m.pruneTolerance = meta.template get<double>(path, "prune_tolerance");
  m.maxResidual = meta.template get<double>(path, "max_residual");
  m.maxIterations = meta.template get<std::int32_t>(path, "max_iterations");
  m.maxUnityError = meta.template get<double>(path, "max_unity_error");
  m.maxLinearError = meta.template get<double>(path, "max_linear_error");
  m.statsJson = meta.template get<std::string>(path, "solver_stats");
  if (meta.has(key("handles"))) m.handlesJson = meta.template get<std::string>(path, "handles");
}

// A partial bake's range and identity (docs/farm.md), and the table sections' versions.
template <class Source>
void parsePartAndTables(const std::string& path, const Source& meta, BakeMetadata& m) {
  const std::int64_t nv = std::int64_t(m.cageVertices.size());
  if (meta.has(key("part_bake"))) {  // a partial bake (docs/farm.md)
    m.partial = true;
    m.partFirst = meta.template get<std::int64_t>(path, "part_first_vertex");
    m.partLast = meta.template get<std::int64_t>(path, "part_last_vertex");
    m.partBake = meta.template get<std::string>(path, "part_bake");
    m.partChecks = meta.template get<std::string>(path, "part_checks");
    if (m.partFirst < 0 || m.partFirst > m.partLast || m.partLast >= nv)
      bad(path, fmt::format("partial bake: vertex range {}-{} is not in the cage's 0-{}", m.partFirst, m.partLast, nv - 1));
  }
  if (m.partial && meta.has(key("part_table"))) {
    m.partTableVersion = meta.template get<std::int32_t>(path, "part_table");
    if (m.partTableVersion != kBakePartTableVersion)
      bad(path, fmt::format("bake metadata 'cagebake.part_table' is {} (this build reads part table {})",
                            m.partTableVersion, kBakePartTableVersion));
  }
  if (meta.has(key("table"))) {
    m.tableVersion = meta.template get<std::int32_t>(path, "table");
    if (m.tableVersion != kBakeTableVersion)
      bad(path, fmt::format("bake metadata 'cagebake.table' is {} (this build reads table section {})", m.tableVersion,
                            kBakeTableVersion));
  }
}

template <class Source>
BakeMetadata parseWith(const std::string& path, const Source& meta) {
  if (!meta.has(key("format"))) bad(path, "an OpenVDB file without cagebake metadata (not a cagebake bake)");
  BakeMetadata m;
  parseFormat(path, meta, m);
  parseCage(path, meta, m);
  parseGridLayout(path, meta, m);
  parseSolverFigures(path, meta, m);
  if (m.formatVersion == kBakeFormatVersionAdaptive) parseLevels(path, meta, m);
  parsePartAndTables(path, meta, m);
  return m;
}

BakeMetadata parseBakeMetadata(const std::string& path, const openvdb::MetaMap& meta) {
  return parseWith(path, MetaMapSource{meta});
}

BakeMetadata readBakeMetadata(const std::string& path) { return parseWith(path, readRawMetadata(path)); }

BakeFileIndex readBakeFileIndex(const std::string& path) {
  RawSource raw = readRawMetadata(path);
  BakeFileIndex index;
  index.metadata = parseWith(path, raw);
  // cagebake writes every bake with grid offsets (a seekable archive); without them no grid
  // could be read on its own.
  if (!raw.gridOffsets) bad(path, "an OpenVDB file without grid offsets (not written by cagebake)");
  index.grids = std::move(raw.grids);
  index.fileBytes = raw.fileBytes;
  return index;
}

std::string describeReadFailure(const std::exception& e) {
  if (dynamic_cast<const std::bad_alloc*>(&e))
    return "an allocation failed while decoding it (a damaged size field, or more data than free memory)";
  std::string text = detail::quoteLine(e.what(), 200);
  return text.substr(1, text.size() - 2);  // without the quotes
}

void throwReadFailure(const std::string& path, const std::string& what, const std::exception& e) {
  if (isThreadStartFailure(e)) throw;  // called from the handler of e: rethrows it
  throw Error(ExitCode::DataError, path, what + ": " + describeReadFailure(e));
}

}  // namespace cagebake
