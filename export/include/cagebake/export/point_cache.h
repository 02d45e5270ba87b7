// Point caches: the deformed model for a sequence of poses, as Blender's Mesh Cache modifier,
// Maya and 3ds Max read them (byte layouts in docs/formats.md).
//
//   PC2 (little-endian): char[12] "POINTCACHE2\0", int32 version 1, int32 #points,
//       float32 start frame (0), float32 sample rate (1: one sample per frame), int32 #samples,
//       then #samples x #points x 3 float32 (x y z per point, frame-major);
//   MDD (big-endian): int32 #frames, int32 #points, #frames float32 times (k / fps, seconds),
//       then #frames x #points x 3 float32.
// Coordinates are the model's own (no axis conversion), float32 (the formats').
#pragma once

#include <string>
#include <vector>

#include "cagebake/grids/vec3.h"

namespace cagebake {

enum class PointCacheFormat { Pc2, Mdd };

// The format a path's extension names (.pc2 / .mdd, case-insensitive); false for any other.
bool pointCacheFormatOf(const std::string& path, PointCacheFormat& format);

// The file's bytes for frames (each the same number of points; at least one). fps > 0 (MDD's
// times). Throws std::invalid_argument for no frames, unequal frames or a non-positive fps.
std::string pointCacheBytes(PointCacheFormat format, const std::vector<std::vector<Vec3>>& frames, double fps);

// Reads a point cache back (tests, tools): the frames as float32 values widened to double.
// Throws Error(DataError, path) for a file whose header or size does not match its format,
// Error(NoInput, path) when it cannot be read.
std::vector<std::vector<Vec3>> readPointCache(const std::string& path, PointCacheFormat format);

}  // namespace cagebake
