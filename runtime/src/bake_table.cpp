// The table section of a bake (bake_table.h; layout in docs/formats.md "Table section").
#include "bake_table.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <sys/mman.h>
#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <ostream>
#include <utility>
#include <vector>

#include "cagebake/grids/error.h"
#include "table_bytes.h"

namespace cagebake::detail {
namespace {

constexpr char kMagic[8] = {'C', 'B', 'K', 'T', 'A', 'B', 'L', 'E'};
constexpr char kFooterMagic[8] = {'C', 'B', 'K', 'T', 'E', 'N', 'D', '1'};
constexpr std::uint64_t kAlign = 4096;         // the section's start in the file, and its weights
constexpr std::uint64_t kHeaderBytes = 4096;   // header, then zeros up to the weights
constexpr std::uint64_t kChunkBytes = kTableChunkBytes;
constexpr std::uint64_t kFooterBytes = 32;

// Where each array lies, relative to the section's start (a function of V, rows and slots only).
struct Layout {
  std::uint64_t weights = kHeaderBytes, rowSample = 0, slotBlock = 0, slotSdf = 0, crcs = 0, chunks = 0, footer = 0,
                bytes = 0;
  Layout(std::uint64_t V, std::uint64_t rows, std::uint64_t slots) {
    rowSample = alignUp(weights + rows * V * sizeof(float), 64);
    slotBlock = rowSample + rows * sizeof(std::int64_t);
    slotSdf = slotBlock + slots * sizeof(std::int64_t);
    crcs = alignUp(slotSdf + slots * BakeSamples::kBlockVolume * sizeof(float), 8);
    chunks = (crcs + kChunkBytes - 1) / kChunkBytes;
    footer = alignUp(crcs + chunks * sizeof(std::uint32_t), 8);
    bytes = footer + kFooterBytes;
  }
};

[[noreturn]] void damaged(const std::string& path, const std::string& what) {
  throw Error(ExitCode::DataError, path, "the bake's table section " + what, "re-bake the cage");
}

bool readAt(int fd, void* out, std::size_t n, std::uint64_t offset) {
  std::size_t got = 0;
  while (got < n) {
    const ssize_t r = ::pread(fd, static_cast<char*>(out) + got, n - got, off_t(offset + got));
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) return false;
    got += std::size_t(r);
  }
  return true;
}

}  // namespace

void writeBakeTableSection(std::ostream& os, const BakeSamples& s, std::uint64_t weightVoxels,
                           double maxSampleUnityError) {
  const std::uint64_t V = s.vertexCount, rows = s.rows();
  std::vector<std::int64_t> slotBlock;
  for (std::size_t b = 0; b < s.blockSlot.size(); ++b)
    if (s.blockSlot[b] >= 0) slotBlock.push_back(std::int64_t(b));  // slots are numbered in block order
  const std::uint64_t slots = slotBlock.size();
  const Layout L(V, rows, slots);
  const std::uint64_t start = std::uint64_t(os.tellp());
  const std::uint64_t pad = alignUp(start, kAlign) - start;
  static const char zeros[kAlign] = {};
  os.write(zeros, std::streamsize(pad));

  unsigned char header[kHeaderBytes] = {};
  std::memcpy(header, kMagic, sizeof kMagic);
  put<std::uint32_t>(header + 8, std::uint32_t(kBakeTableVersion));
  put<std::uint32_t>(header + 12, std::uint32_t(kHeaderBytes));
  put<std::uint64_t>(header + 16, V);
  put<std::uint64_t>(header + 24, rows);
  put<std::uint64_t>(header + 32, slots);
  put<std::uint64_t>(header + 40, weightVoxels);
  put<double>(header + 48, maxSampleUnityError);
  put<float>(header + 56, s.outsideSdf);
  put<std::uint32_t>(header + 60, std::uint32_t(kChunkBytes));
  ChunkedWriter w(os);
  w.write(header, sizeof header);
  w.write(s.rowWeights.get(), rows * V * sizeof(float));
  w.padTo(L.rowSample);
  w.write(s.rowSample.data(), rows * sizeof(std::int64_t));
  w.write(slotBlock.data(), slots * sizeof(std::int64_t));
  w.write(s.slotSdf.data(), slots * BakeSamples::kBlockVolume * sizeof(float));
  w.padTo(L.crcs);
  std::vector<std::uint32_t> crcs = w.finish();  // chunks of [0, crcs)
  std::vector<unsigned char> tail(L.bytes - L.crcs, 0);
  std::memcpy(tail.data(), crcs.data(), crcs.size() * sizeof(std::uint32_t));
  unsigned char* footer = tail.data() + (L.footer - L.crcs);
  std::memcpy(footer, kFooterMagic, sizeof kFooterMagic);
  put<std::uint64_t>(footer + 8, start + pad);
  put<std::uint64_t>(footer + 16, L.bytes);
  put<std::uint32_t>(footer + 24, crc32Of(tail.data(), std::size_t(L.footer - L.crcs + 24)));
  os.write(reinterpret_cast<const char*>(tail.data()), std::streamsize(tail.size()));
}

namespace {

// The footer's section start and length, checked against the file (closes fd on an error).
std::pair<std::uint64_t, std::uint64_t> readFooter(const std::string& path, const BakeFileIndex& index, int fd) {
  const std::uint64_t fileBytes = index.fileBytes;
  std::uint64_t gridsEnd = 0;
  for (const BakeGridEntry& e : index.grids) gridsEnd = std::max(gridsEnd, e.endOffset);
  unsigned char footer[kFooterBytes];
  if (fileBytes < gridsEnd + kHeaderBytes + kFooterBytes || !readAt(fd, footer, sizeof footer, fileBytes - kFooterBytes) ||
      std::memcmp(footer, kFooterMagic, sizeof kFooterMagic) != 0) {
    ::close(fd);
    damaged(path, "is missing or damaged at the end of the file (cagebake.table is set)");
  }
  const std::uint64_t start = get<std::uint64_t>(footer + 8), bytes = get<std::uint64_t>(footer + 16);
  if (start % kAlign != 0 || start < gridsEnd || start - gridsEnd >= kAlign || bytes > fileBytes ||
      start + bytes != fileBytes || bytes < kHeaderBytes + kFooterBytes) {
    ::close(fd);
    damaged(path, "has a damaged footer (its offsets disagree with the file)");
  }
  return {start, bytes};
}

int openForReading(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw Error(ExitCode::NoInput, path, fmt::format("cannot open: {}", std::strerror(errno)));
  return fd;
}

}  // namespace

void checkBakeTableFooter(const std::string& path, const BakeFileIndex& index) {
  const int fd = openForReading(path);
  readFooter(path, index, fd);
  ::close(fd);
}

BakeTableSection readBakeTableSection(const std::string& path, const BakeFileIndex& index, double* checksumSeconds) {
  const std::uint64_t fileBytes = index.fileBytes;
  const int fd = openForReading(path);
  const auto [start, bytes] = readFooter(path, index, fd);
  const std::uint64_t page = std::uint64_t(::sysconf(_SC_PAGESIZE));
  const std::uint64_t mapStart = start / page * page;
  auto mapping = std::make_shared<Mapping>();
  mapping->bytes = std::size_t(fileBytes - mapStart);
  // MAP_POPULATE: the file was just written or read, so its pages are in the page cache; mapping
  // them all at once costs far less than a fault per page while the CRCs run.
  mapping->base = ::mmap(nullptr, mapping->bytes, PROT_READ, MAP_PRIVATE | MAP_POPULATE, fd, off_t(mapStart));
  const int mapErrno = errno;
  ::close(fd);
  if (mapping->base == MAP_FAILED) {
    if (mapErrno == ENOMEM) throw std::bad_alloc();
    throw Error(ExitCode::NoInput, path, fmt::format("cannot map the table section: {}", std::strerror(mapErrno)));
  }
  const unsigned char* p = static_cast<const unsigned char*>(mapping->base) + (start - mapStart);
  if (std::memcmp(p, kMagic, sizeof kMagic) != 0 || get<std::uint32_t>(p + 8) != std::uint32_t(kBakeTableVersion) ||
      get<std::uint32_t>(p + 12) != kHeaderBytes || get<std::uint32_t>(p + 60) != kChunkBytes)
    damaged(path, "has a damaged header");
  BakeTableSection t;
  t.vertexCount = get<std::uint64_t>(p + 16);
  t.rows = get<std::uint64_t>(p + 24);
  t.slots = get<std::uint64_t>(p + 32);
  t.weightVoxels = get<std::uint64_t>(p + 40);
  t.maxSampleUnityError = get<double>(p + 48);
  t.outsideSdf = get<float>(p + 56);
  if (t.vertexCount != index.metadata.cageVertices.size())
    damaged(path, fmt::format("holds {} weights per sample, the cage has {} vertices", t.vertexCount,
                              index.metadata.cageVertices.size()));
  // Bounds before the products: no size field can make the layout overflow.
  if (t.rows > bytes / (sizeof(float) * std::max<std::uint64_t>(1, t.vertexCount)) ||
      t.slots > bytes / (BakeSamples::kBlockVolume * sizeof(float)) || Layout(t.vertexCount, t.rows, t.slots).bytes != bytes)
    damaged(path, "has sizes that disagree with its length (damaged or truncated)");
  const Layout L(t.vertexCount, t.rows, t.slots);
  // The footer's own CRC (over the CRC table and the footer's first 24 bytes), then every chunk.
  if (get<std::uint32_t>(p + L.footer + 24) != crc32Of(p + L.crcs, std::size_t(L.footer - L.crcs + 24)))
    damaged(path, "fails its checksum (damaged file, in its block table)");
  std::vector<std::uint8_t> bad(std::size_t(L.chunks), 0);
  tbb::enumerable_thread_specific<double> seconds(0.0);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, std::size_t(L.chunks), 1), [&](const tbb::blocked_range<std::size_t>& r) {
    const auto t0 = std::chrono::steady_clock::now();
    for (std::size_t c = r.begin(); c != r.end(); ++c) {
      const std::uint64_t from = c * kChunkBytes, to = std::min(L.crcs, from + kChunkBytes);
      bad[c] = crc32Of(p + from, std::size_t(to - from)) != get<std::uint32_t>(p + L.crcs + 4 * c);
    }
    seconds.local() += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  });
  if (checksumSeconds)
    for (double s : seconds) *checksumSeconds += s;
  const auto first = std::find(bad.begin(), bad.end(), std::uint8_t(1));
  if (first != bad.end())
    damaged(path, fmt::format("fails its checksum (damaged file, near byte {})", start + std::uint64_t(first - bad.begin()) * kChunkBytes));
  t.weights = reinterpret_cast<const float*>(p + L.weights);
  t.rowSample = reinterpret_cast<const std::int64_t*>(p + L.rowSample);
  t.slotBlock = reinterpret_cast<const std::int64_t*>(p + L.slotBlock);
  t.slotSdf = reinterpret_cast<const float*>(p + L.slotSdf);
  t.mapping = mapping;
  return t;
}

}  // namespace cagebake::detail
