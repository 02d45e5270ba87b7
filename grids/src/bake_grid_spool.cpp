// Spooled grids (bake_grid_spool.h).
#include "cagebake/grids/bake_grid_spool.h"

#include <openvdb/io/Archive.h>
#include <openvdb/io/GridDescriptor.h>
#include <openvdb/io/io.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <stdexcept>

#include "cagebake/grids/error.h"

namespace cagebake {
namespace {

// Archive::write's stream settings and per-grid step (OpenVDB 10 io/Archive.cc), one grid at a
// time: the same compression and grid-statistics flags, a descriptor of the grid's own name (the
// names are unique), no instancing (every grid has its own tree).
class SpoolArchive : public openvdb::io::Archive {
 public:
  void begin(std::ostream& os, openvdb::io::StreamMetadata::Ptr& meta) const {
    openvdb::io::setStreamMetadataPtr(os, meta, /*transfer=*/false);
    openvdb::io::setDataCompression(os, compression());
    openvdb::io::setWriteGridStatsMetadata(os, isGridStatsMetadataEnabled());
    writeHeader(os, /*seekable=*/true);  // the stream's header (never copied)
  }
  // Returns the grid's descriptor (its stream positions set).
  openvdb::io::GridDescriptor grid(std::ostream& os, const openvdb::GridBase::ConstPtr& g) const {
    openvdb::io::GridDescriptor gd(g->getName(), g->type(), g->saveFloatAsHalf());
    writeGrid(gd, g, os, /*seekable=*/true);
    openvdb::io::setDataCompression(os, compression());
    return gd;
  }
};

constexpr std::size_t kBuffer = std::size_t(1) << 20;
std::atomic<int> spoolCounter{0};

}  // namespace

struct BakeGridSpool::Section {
  std::string path;
  std::vector<char> buffer = std::vector<char>(kBuffer);
  std::fstream file;
  openvdb::io::StreamMetadata::Ptr meta = std::make_shared<openvdb::io::StreamMetadata>();
  // Per grid: its descriptor's start, its stream-offset triple's position, its end.
  struct Entry {
    std::uint64_t descriptor, offsets, end;
  };
  std::vector<Entry> entries;
};

BakeGridSpool::BakeGridSpool(const std::string& target, int sections) : target_(target) {
  for (int s = 0; s < sections; ++s) {
    auto sec = std::make_unique<Section>();
    sec->path = target + ".cagebake-spool." + std::to_string(::getpid()) + "." + std::to_string(spoolCounter++);
    sec->file.rdbuf()->pubsetbuf(sec->buffer.data(), std::streamsize(sec->buffer.size()));
    sec->file.open(sec->path, std::ios::in | std::ios::out | std::ios::binary | std::ios::trunc);
    if (!sec->file)
      throw Error(ExitCode::CannotCreate, target, std::string("cannot create a spool file beside it: ") + std::strerror(errno));
    std::remove(sec->path.c_str());  // open, unlinked: gone with the process whatever happens
    SpoolArchive().begin(sec->file, sec->meta);
    sections_.push_back(std::move(sec));
  }
}

BakeGridSpool::~BakeGridSpool() = default;

void BakeGridSpool::append(int section, const openvdb::GridBase::ConstPtr& grid) {
  Section& s = *sections_.at(std::size_t(section));
  const std::uint64_t start = std::uint64_t(s.file.tellp());
  const openvdb::io::GridDescriptor gd = SpoolArchive().grid(s.file, grid);
  const std::uint64_t end = std::uint64_t(s.file.tellp());
  if (!s.file || std::uint64_t(gd.getEndPos()) != end)
    throw Error(ExitCode::CannotCreate, target_,
                std::string("cannot write the bake (spool: ") + (errno ? std::strerror(errno) : "write error") + "): no file written");
  s.entries.push_back({start, std::uint64_t(gd.getGridPos()) - 24, end});
}

std::int32_t BakeGridSpool::gridCount() const {
  std::size_t n = 0;
  for (const auto& s : sections_) n += s->entries.size();
  return std::int32_t(n);
}

std::uint64_t BakeGridSpool::bytes() const {
  std::uint64_t n = 0;
  for (const auto& s : sections_)
    for (const auto& e : s->entries) n += e.end - e.descriptor;
  return n;
}

void BakeGridSpool::copyTo(std::ostream& os) {
  std::vector<char> chunk(kBuffer);
  for (auto& sp : sections_) {
    Section& s = *sp;
    s.file.flush();
    for (const Section::Entry& e : s.entries) {
      // The descriptor (name, type, instance parent), its three stream offsets shifted by where
      // the grid now starts, then the grid itself.
      const std::int64_t shift = std::int64_t(os.tellp()) - std::int64_t(e.descriptor);
      s.file.seekg(std::streamoff(e.descriptor));
      std::uint64_t at = e.descriptor;
      auto copy = [&](std::uint64_t to) {
        while (at < to && s.file) {
          const std::size_t n = std::size_t(std::min<std::uint64_t>(to - at, chunk.size()));
          s.file.read(chunk.data(), std::streamsize(n));
          os.write(chunk.data(), std::streamsize(n));
          at += n;
        }
      };
      copy(e.offsets);
      std::int64_t offsets[3];
      s.file.read(reinterpret_cast<char*>(offsets), sizeof offsets);
      at += sizeof offsets;
      for (std::int64_t& o : offsets) o += shift;
      os.write(reinterpret_cast<const char*>(offsets), sizeof offsets);
      copy(e.end);
      if (!s.file)
        throw Error(ExitCode::CannotCreate, target_,
                    std::string("cannot write the bake (reading its spool: ") + (errno ? std::strerror(errno) : "read error") +
                        "): no file written");
    }
  }
}

}  // namespace cagebake
