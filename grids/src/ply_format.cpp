#include "ply_format.h"

#include <algorithm>
#include <cstdint>
#include <string>

#include "text_scan.h"

namespace cagebake::detail {

void writePly(std::ostream& out, const PolygonMesh& mesh) {
  std::size_t largestFace = 0;
  for (std::size_t f = 0; f < mesh.faceCount(); ++f) largestFace = std::max(largestFace, mesh.faceSize(f));
  std::string chunk = "ply\nformat ascii 1.0\ncomment written by cagebake\nelement vertex ";
  appendUnsigned(chunk, mesh.points.size());
  chunk += "\nproperty double x\nproperty double y\nproperty double z\nelement face ";
  appendUnsigned(chunk, mesh.faceCount());
  chunk += largestFace > 255 ? "\nproperty list uint int vertex_indices\n" : "\nproperty list uchar int vertex_indices\n";
  chunk += "end_header\n";
  writePointAndCountedFaceLines(out, chunk, mesh);
}

}  // namespace cagebake::detail
