// Grids serialised one at a time, as OpenVDB's Archive::write would write them, to unlinked
// spool files beside the output, then copied into a bake file (writeBakeFileFromSpool,
// bake_file_vdb.h). A writer that spools each grid as soon as it is built may free it (and the
// values it was built from) at once: the file's grids are never all in memory together. Pulls in
// <openvdb/openvdb.h>.
//
// Sections: the file holds section 0's grids in append order, then section 1's, ... so grids may
// be appended out of file order (a bake's levels are interleaved by the block loop). The bytes of
// a grid are those Archive::write gives it (same stream settings: compression, grid statistics),
// so a file assembled from the spool is cmp-identical to writeBakeFile's for the same grids in
// the same order; only the descriptors' stream offsets are shifted when they are copied.
#pragma once

#include <cstdint>
#include <iosfwd>
#include <memory>
#include <string>
#include <vector>

#include <openvdb/openvdb.h>

namespace cagebake {

class BakeGridSpool {
 public:
  // Spool files for `sections` sections beside `target` (the bake's path: same file system, and
  // unlinked as soon as they are open, so nothing is left behind). Throws
  // Error(CannotCreate, target) when one cannot be created.
  BakeGridSpool(const std::string& target, int sections);
  ~BakeGridSpool();
  BakeGridSpool(const BakeGridSpool&) = delete;
  BakeGridSpool& operator=(const BakeGridSpool&) = delete;

  // Serialises `grid` (its name must be unique in the file and not empty) at the end of
  // `section`; the caller may free it on return. Throws Error(CannotCreate, target) on a write
  // error, std::out_of_range for a section outside [0, sections).
  void append(int section, const openvdb::GridBase::ConstPtr& grid);
  std::int32_t gridCount() const;
  // Disk bytes spooled so far.
  std::uint64_t bytes() const;
  // Copies every spooled grid, sections in order, to `os` from its current position, each
  // descriptor's stream offsets shifted to where the grid now starts (os must be seekable-free:
  // only tellp is read). Throws Error(CannotCreate, target) on a read error.
  void copyTo(std::ostream& os);

 private:
  struct Section;
  std::string target_;
  std::vector<std::unique_ptr<Section>> sections_;
};

}  // namespace cagebake
