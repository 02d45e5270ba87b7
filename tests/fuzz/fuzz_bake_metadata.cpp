// libFuzzer harness: the bake metadata reader (readBakeMetadata: cagebake's own parser of the
// OpenVDB header and file-level metadata, then the cage, layout and fingerprint checks).
#include <cstdint>

#include "cagebake/grids/bake_file_vdb.h"
#include "cagebake/grids/error.h"
#include "fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = cagebake_fuzz::writeInput(data, size, "vdb");
  try {
    (void)cagebake::readBakeMetadata(path);
  } catch (const cagebake::Error&) {
  }
  return 0;
}
