// libFuzzer harness: every mesh and point-list reader (readMesh) and cage validation. The first
// byte picks the format. Any cagebake::Error is a correct refusal; anything else (a crash, a
// sanitizer report, another exception) is a bug.
#include <cstdint>

#include "cagebake/grids/cage.h"
#include "cagebake/grids/error.h"
#include "cagebake/grids/mesh_io.h"
#include "fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const char* const kExtensions[] = {"obj", "off", "ply", "stl", "xyz", "om"};
  if (size < 1) return 0;
  const std::string path = cagebake_fuzz::writeInput(data + 1, size - 1, kExtensions[data[0] % 6]);
  try {
    const cagebake::PolygonMesh mesh = cagebake::readMesh(path);
    if (mesh.faceCount() > 0) (void)cagebake::makeCage(cagebake::triangulate(mesh), path);
  } catch (const cagebake::Error&) {
  }
  return 0;
}
