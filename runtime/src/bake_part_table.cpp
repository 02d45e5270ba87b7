// The part table of a partial bake (bake_part_table.h; layout in docs/farm.md "Part table").
#include "bake_part_table.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <ostream>

#include "bake_table.h"
#include "cagebake/grids/error.h"
#include "table_bytes.h"

namespace cagebake::detail {
namespace {

constexpr char kMagic[8] = {'C', 'B', 'P', 'T', 'A', 'B', '0', '1'};
constexpr char kFooterMagic[8] = {'C', 'B', 'P', 'T', 'E', 'N', 'D', '1'};
constexpr std::uint64_t kHeaderBytes = 64, kFooterBytes = 32, kAlign = 64;

// Where each array lies, relative to the section's start.
struct Layout {
  std::uint64_t crcs = kHeaderBytes, counts = 0, blocks = 0, masks = 0, values = 0, chunkCrcs = 0, chunks = 0,
                footer = 0, bytes = 0;
  Layout(std::uint64_t gridCount, std::uint64_t weights, std::uint64_t leaves, std::uint64_t values_) {
    counts = alignUp(crcs + 4 * gridCount, 8);
    blocks = counts + 16 * weights;
    masks = blocks + 8 * leaves;
    values = masks + 64 * leaves;
    chunkCrcs = alignUp(values + 4 * values_, 8);
    chunks = (chunkCrcs + kTableChunkBytes - 1) / kTableChunkBytes;
    footer = alignUp(chunkCrcs + 4 * chunks, 8);
    bytes = footer + kFooterBytes;
  }
};

[[noreturn]] void damaged(const std::string& path, const std::string& what) {
  throw Error(ExitCode::DataError, path, "its part table " + what, "bake the part again");
}

}  // namespace

void writePartTableSection(std::ostream& os, const std::vector<std::uint32_t>& gridCrcs, std::int64_t firstVertex,
                           const std::vector<PartTableGrid>& grids) {
  std::uint64_t leaves = 0, values = 0;
  for (const PartTableGrid& g : grids) {
    leaves += g.leaves;
    values += g.values;
  }
  const Layout L(gridCrcs.size(), grids.size(), leaves, values);
  const std::uint64_t start = std::uint64_t(os.tellp());
  static const char zeros[kAlign] = {};
  os.write(zeros, std::streamsize(alignUp(start, kAlign) - start));
  unsigned char header[kHeaderBytes] = {};
  std::memcpy(header, kMagic, sizeof kMagic);
  put<std::uint32_t>(header + 8, std::uint32_t(kBakePartTableVersion));
  put<std::uint32_t>(header + 12, std::uint32_t(kTableChunkBytes));
  put<std::uint64_t>(header + 16, gridCrcs.size());
  put<std::uint64_t>(header + 24, grids.size());
  put<std::int64_t>(header + 32, firstVertex);
  put<std::uint64_t>(header + 40, leaves);
  put<std::uint64_t>(header + 48, values);
  ChunkedWriter w(os);
  w.write(header, sizeof header);
  w.write(gridCrcs.data(), 4 * gridCrcs.size());
  w.padTo(L.counts);
  for (const PartTableGrid& g : grids) {
    const std::uint64_t n[2] = {g.leaves, g.values};
    w.write(n, sizeof n);
  }
  for (const PartTableGrid& g : grids) w.write(g.block, 8 * g.leaves);
  for (const PartTableGrid& g : grids) w.write(g.masks, 64 * g.leaves);
  for (const PartTableGrid& g : grids) w.write(g.value, 4 * g.values);
  w.padTo(L.chunkCrcs);
  const std::vector<std::uint32_t> crcs = w.finish();
  std::vector<unsigned char> tail(L.bytes - L.chunkCrcs, 0);
  std::memcpy(tail.data(), crcs.data(), 4 * crcs.size());
  unsigned char* footer = tail.data() + (L.footer - L.chunkCrcs);
  std::memcpy(footer, kFooterMagic, sizeof kFooterMagic);
  put<std::uint64_t>(footer + 8, alignUp(start, kAlign));
  put<std::uint64_t>(footer + 16, L.bytes);
  put<std::uint32_t>(footer + 24, crc32Of(tail.data(), L.footer - L.chunkCrcs + 24));
  os.write(reinterpret_cast<const char*>(tail.data()), std::streamsize(tail.size()));
}

PartTableView mapPartTable(const std::string& path, const BakeFileIndex& index, std::uint64_t blocks) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw Error(ExitCode::NoInput, path, fmt::format("cannot open: {}", std::strerror(errno)));
  struct stat st {};
  const bool statted = ::fstat(fd, &st) == 0;
  auto mapping = std::make_shared<Mapping>();
  mapping->bytes = statted ? std::size_t(st.st_size) : 0;
  if (mapping->bytes > 0) mapping->base = ::mmap(nullptr, mapping->bytes, PROT_READ, MAP_PRIVATE | MAP_POPULATE, fd, 0);
  const int mapErrno = errno;
  ::close(fd);
  if (mapping->base == MAP_FAILED) {
    if (mapErrno == ENOMEM) throw std::bad_alloc();
    throw Error(ExitCode::NoInput, path, fmt::format("cannot map the part: {}", std::strerror(mapErrno)));
  }
  const auto* file = static_cast<const unsigned char*>(mapping->base);
  const std::uint64_t size = mapping->bytes;
  if (size != index.fileBytes) damaged(path, "was read from a file that changed size (rewritten while merging?)");
  std::uint64_t gridsEnd = 0;
  for (const BakeGridEntry& e : index.grids) gridsEnd = std::max(gridsEnd, e.endOffset);
  if (size < gridsEnd + kHeaderBytes + kFooterBytes || std::memcmp(file + size - kFooterBytes, kFooterMagic, 8) != 0)
    damaged(path, "is missing or damaged at the end of the file (cagebake.part_table is set)");
  const unsigned char* footer = file + size - kFooterBytes;
  const std::uint64_t start = get<std::uint64_t>(footer + 8), bytes = get<std::uint64_t>(footer + 16);
  if (start % kAlign != 0 || start < gridsEnd || start - gridsEnd >= kAlign || bytes > size || start + bytes != size)
    damaged(path, "has a damaged footer (its offsets disagree with the file)");
  const unsigned char* p = file + start;
  if (std::memcmp(p, kMagic, 8) != 0 || get<std::uint32_t>(p + 8) != std::uint32_t(kBakePartTableVersion) ||
      get<std::uint32_t>(p + 12) != kTableChunkBytes)
    damaged(path, "has a damaged header");
  const std::uint64_t G = get<std::uint64_t>(p + 16), n = get<std::uint64_t>(p + 24);
  const std::int64_t first = get<std::int64_t>(p + 32);
  const std::uint64_t leaves = get<std::uint64_t>(p + 40), values = get<std::uint64_t>(p + 48);
  const BakeMetadata& m = index.metadata;
  // Version 2's part table holds checksums only (no weight values: no table section to build).
  const std::int64_t weights = m.formatVersion == kBakeFormatVersionAdaptive ? 0 : m.partLast - m.partFirst + 1;
  if (G != index.grids.size() || first != m.partFirst || std::int64_t(n) != weights)
    damaged(path, "disagrees with the part's grids or range");
  if (leaves > bytes / 72 || values > bytes / 4 || Layout(G, n, leaves, values).bytes != bytes)
    damaged(path, "has sizes that disagree with its length (damaged or truncated)");
  const Layout L(G, n, leaves, values);
  if (get<std::uint32_t>(p + L.footer + 24) != crc32Of(p + L.chunkCrcs, L.footer - L.chunkCrcs + 24))
    damaged(path, "fails its checksum (damaged file, in its block table)");
  std::vector<std::uint8_t> bad(std::size_t(L.chunks), 0);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, bad.size(), 1), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t c = r.begin(); c != r.end(); ++c) {
      const std::uint64_t from = c * kTableChunkBytes, to = std::min(L.chunkCrcs, from + kTableChunkBytes);
      bad[c] = crc32Of(p + from, to - from) != get<std::uint32_t>(p + L.chunkCrcs + 4 * c);
    }
  });
  const auto firstBad = std::find(bad.begin(), bad.end(), std::uint8_t(1));
  if (firstBad != bad.end())
    damaged(path, fmt::format("fails its checksum (damaged file, near byte {})",
                              start + std::uint64_t(firstBad - bad.begin()) * kTableChunkBytes));
  PartTableView view;
  view.file = reinterpret_cast<const char*>(file);
  view.fileBytes = size;
  view.gridCrcs.resize(std::size_t(G));
  std::memcpy(view.gridCrcs.data(), p + L.crcs, 4 * G);
  std::uint64_t leafAt = 0, valueAt = 0;
  for (std::uint64_t g = 0; g < n; ++g) {
    PartTableGrid t;
    t.leaves = get<std::uint64_t>(p + L.counts + 16 * g);
    t.values = get<std::uint64_t>(p + L.counts + 16 * g + 8);
    if (t.leaves > leaves - leafAt || t.values > values - valueAt) damaged(path, "has grid sizes that disagree with its totals");
    t.block = reinterpret_cast<const std::int64_t*>(p + L.blocks + 8 * leafAt);
    t.masks = reinterpret_cast<const std::uint64_t*>(p + L.masks + 64 * leafAt);
    t.value = reinterpret_cast<const float*>(p + L.values + 4 * valueAt);
    std::uint64_t on = 0;
    for (std::uint64_t l = 0; l < t.leaves; ++l) {
      if (t.block[l] < 0 || std::uint64_t(t.block[l]) >= blocks) damaged(path, "has a leaf outside the bake's layout");
      for (int k = 0; k < 8; ++k) on += std::uint64_t(__builtin_popcountll(t.masks[8 * l + std::uint64_t(k)]));
    }
    if (on != t.values) damaged(path, "has a grid whose masks disagree with its value count");
    leafAt += t.leaves;
    valueAt += t.values;
    view.grids.push_back(t);
  }
  if (leafAt != leaves || valueAt != values) damaged(path, "has grid sizes that disagree with its totals");
  view.mapping = mapping;
  return view;
}

}  // namespace cagebake::detail
