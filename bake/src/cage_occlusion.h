// Occlusion rays against a cage (Embree 3): the visibility test of positive mean value
// coordinates (positive_mean_value.h). Private to cagebake_bake.
//
// The cage is stored in single precision, translated to its bounding-box centre first (so the
// rounding is ~6e-8 of the half diagonal wherever the cage sits). A query ignores hits within
// `margin` (world units) of either end of the segment, which covers that rounding: a point on
// or beside a triangle does not see that triangle as an occluder, and a target on a triangle
// is not hidden by the triangle it lies on.
//
// Thread-safe after construction (Embree's committed scenes are); deterministic: the answer
// for one segment does not depend on the thread or the order of queries.
#pragma once

#include "cagebake/grids/cage.h"

namespace cagebake::detail {

class CageOcclusion {
 public:
  // Throws Error(Internal) when Embree cannot create its device or scene (a broken install).
  CageOcclusion(const Cage& cage, double margin);
  ~CageOcclusion();
  CageOcclusion(const CageOcclusion&) = delete;
  CageOcclusion& operator=(const CageOcclusion&) = delete;

  // True when some cage triangle other than `ignore` (the target's own face: a point within the
  // float rounding of that face's plane would graze it) crosses the open segment (from, to),
  // shortened by the margin at both ends. Segments shorter than twice the margin are never
  // occluded.
  bool occluded(const Vec3& from, const Vec3& to, std::uint32_t ignore) const;

 private:
  void* device_ = nullptr;  // RTCDevice
  void* scene_ = nullptr;   // RTCScene
  Vec3 origin_;             // the translation applied before rounding to float
  double margin_;
};

}  // namespace cagebake::detail
