// BakeGridReader (bake_file_vdb.h): single grids of a bake decoded from memory.
//
// io::File reads through an std::ifstream: every leaf's mask skip is a seekg, which flushes the
// stream buffer and costs an lseek and a read system call (46,000 leaves in the Ogre's bake at
// 128). Here each grid's bytes, [descriptorOffset, endOffset) of the grid table, come in with one
// pread and OpenVDB's own archive reader (Archive::readGrid, as io::File and io::Stream call it)
// decodes them from an istream over that memory.
#include <fcntl.h>
#include <fmt/format.h>
#include <openvdb/io/GridDescriptor.h>
#include <openvdb/io/Stream.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <istream>
#include <streambuf>

#include "cagebake/grids/bake_file_vdb.h"
#include "cagebake/grids/error.h"

namespace cagebake {
namespace {

// A read-only stream buffer over [begin, end) whose positions are file offsets (base + index),
// so tellg() reports what it would in the file. Seeking outside the range fails.
class MemoryStreamBuffer : public std::streambuf {
 public:
  MemoryStreamBuffer(char* begin, std::size_t size, std::uint64_t base) : base_(base) { setg(begin, begin, begin + size); }

 protected:
  pos_type seekoff(off_type off, std::ios_base::seekdir dir, std::ios_base::openmode which) override {
    if (!(which & std::ios_base::in)) return pos_type(off_type(-1));
    const off_type size = egptr() - eback();
    off_type at = dir == std::ios_base::beg   ? off - off_type(base_)
                  : dir == std::ios_base::cur ? (gptr() - eback()) + off
                                              : size + off;
    if (at < 0 || at > size) return pos_type(off_type(-1));
    setg(eback(), eback() + at, egptr());
    return pos_type(off_type(base_) + at);
  }
  pos_type seekpos(pos_type pos, std::ios_base::openmode which) override {
    return seekoff(off_type(pos), std::ios_base::beg, which);
  }

 private:
  std::uint64_t base_;
};

// The protected parts of Archive that reading one grid needs.
class MemoryArchive : public openvdb::io::Archive {
 public:
  void readFileHeader(std::istream& is) { readHeader(is); }

  openvdb::GridBase::Ptr readOneGrid(std::istream& is) const {
    // As io::File tags its stream after the header: versions, compression, seekable.
    auto meta = std::make_shared<openvdb::io::StreamMetadata>();
    meta->setSeekable(true);
    openvdb::io::setStreamMetadataPtr(is, meta, /*transfer=*/false);
    openvdb::io::setVersion(is, libraryVersion(), fileVersion());
    openvdb::io::setDataCompression(is, compression());
    openvdb::io::GridDescriptor descriptor;
    openvdb::GridBase::Ptr grid = descriptor.read(is);  // throws for an unregistered grid type
    if (!grid) return grid;
    Archive::readGrid(grid, descriptor, is);
    return grid;
  }
};

// pread until n bytes or end of file; false on an error.
bool readAt(int fd, char* out, std::size_t n, std::uint64_t offset, std::size_t* got) {
  *got = 0;
  while (*got < n) {
    const ssize_t r = ::pread(fd, out + *got, n - *got, off_t(offset + *got));
    if (r < 0 && errno == EINTR) continue;
    if (r < 0) return false;
    if (r == 0) break;
    *got += std::size_t(r);
  }
  return true;
}

}  // namespace

struct BakeGridReader::Impl {
  std::string path;
  std::vector<BakeGridEntry> grids;
  int fd = -1;
  MemoryArchive archive;  // the file header's versions and compression (read-only after open)
};

char* BakeGridReader::Scratch::reserve(std::size_t bytes) {
  if (bytes > bytes_.size()) {
    bytes_ = {};  // free the old buffer before mapping a larger one (not written: fresh pages)
    bytes_.resize(bytes);
  }
  return bytes_.data();
}

BakeGridReader::BakeGridReader(const std::string& path, const BakeFileIndex& index) : impl_(std::make_unique<Impl>()) {
  initializeOpenVdb();
  impl_->path = path;
  impl_->grids = index.grids;
  impl_->fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (impl_->fd < 0) throw Error(ExitCode::NoInput, path, fmt::format("cannot open: {}", std::strerror(errno)));
  // The header (magic, versions, offsets flag, UUID: 57 bytes for file versions 222-224, which
  // readBakeFileIndex accepted) for the versions and compression every grid is read with.
  char header[64];
  std::size_t got = 0;
  if (!readAt(impl_->fd, header, sizeof header, 0, &got))
    throw Error(ExitCode::NoInput, path, fmt::format("read error: {}", std::strerror(errno)));
  MemoryStreamBuffer buffer(header, got, 0);
  std::istream is(&buffer);
  try {
    impl_->archive.readFileHeader(is);
  } catch (const std::exception& e) {
    throwReadFailure(path, "not a readable OpenVDB file", e);
  }
  if (!is) throw Error(ExitCode::DataError, path, "truncated OpenVDB file (in the header)");
}

const std::vector<BakeGridEntry>& BakeGridReader::grids() const { return impl_->grids; }

BakeGridReader::~BakeGridReader() {
  if (impl_ && impl_->fd >= 0) ::close(impl_->fd);
}

openvdb::GridBase::Ptr BakeGridReader::read(std::size_t entry, Scratch& scratch) const {
  const BakeGridEntry& e = impl_->grids.at(entry);
  const std::string& path = impl_->path;
  if (!e.instanceParent.empty())
    throw Error(ExitCode::DataError, path,
                fmt::format("grid '{}' is an instance of grid '{}' (cagebake bakes have none)", e.name, e.instanceParent));
  const std::size_t bytes = std::size_t(e.endOffset - e.descriptorOffset);
  char* data = scratch.reserve(bytes);
  std::size_t got = 0;
  if (!readAt(impl_->fd, data, bytes, e.descriptorOffset, &got))
    throw Error(ExitCode::NoInput, path, fmt::format("read error: {}", std::strerror(errno)));
  if (got != bytes) throw Error(ExitCode::DataError, path, fmt::format("truncated OpenVDB file (in grid '{}')", e.name));
  MemoryStreamBuffer buffer(data, bytes, e.descriptorOffset);
  std::istream is(&buffer);
  openvdb::GridBase::Ptr grid;
  try {
    grid = impl_->archive.readOneGrid(is);
  } catch (const std::exception& ex) {
    throwReadFailure(path, fmt::format("grid '{}' is not readable", e.name), ex);
  }
  // A grid that reads past its end (the stream fails) or stops short of it is damaged: its
  // lengths disagree with the grid table.
  if (!grid || !is || std::uint64_t(is.tellg()) != e.endOffset)
    throw Error(ExitCode::DataError, path,
                fmt::format("damaged OpenVDB file: grid '{}' does not end where the grid table says", e.name));
  return grid;
}

}  // namespace cagebake
