// Embree occlusion rays against a cage (cage_occlusion.h).
#include "cage_occlusion.h"

#include <embree3/rtcore.h>
#include <tbb/task_arena.h>

#include "cagebake/grids/error.h"

namespace cagebake::detail {
namespace {

// The query's context: Embree's, then the face whose hits do not count.
struct OcclusionContext {
  RTCIntersectContext context;
  unsigned ignore;
};

void skipIgnoredFace(const RTCFilterFunctionNArguments* args) {
  const auto* query = reinterpret_cast<const OcclusionContext*>(args->context);
  for (unsigned i = 0; i < args->N; ++i)
    if (args->valid[i] == -1 && RTCHitN_primID(args->hit, args->N, i) == query->ignore) args->valid[i] = 0;
}

}  // namespace

CageOcclusion::CageOcclusion(const Cage& cage, double margin)
    : origin_(0.5 * (cage.boundsMin + cage.boundsMax)), margin_(margin) {
  // No "threads=N" in the config: with TBB tasking Embree turns it into a process-wide
  // tbb::global_control, and "threads=1" serialised every caller's parallel_for over points
  // while the device lived (PMVC ran on one core whatever --threads said).
  RTCDevice device = rtcNewDevice("verbose=0");
  if (!device) throw Error(ExitCode::Internal, "embree", "cannot create an Embree device");
  device_ = device;
  RTCScene scene = rtcNewScene(device);
  scene_ = scene;
  // Robust: watertight edge tests, so a ray through a shared edge hits one of its triangles.
  // Context filter: each query names a face to skip.
  rtcSetSceneFlags(scene, RTCSceneFlags(RTC_SCENE_FLAG_ROBUST | RTC_SCENE_FLAG_CONTEXT_FILTER_FUNCTION));
  rtcSetSceneBuildQuality(scene, RTC_BUILD_QUALITY_HIGH);
  RTCGeometry geometry = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                        3 * sizeof(float), cage.vertexCount()));
  auto* t = static_cast<unsigned*>(rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                           3 * sizeof(unsigned), cage.triangleCount()));
  if (!v || !t) {
    rtcReleaseGeometry(geometry);
    throw Error(ExitCode::Internal, "embree", "cannot allocate the cage's Embree buffers");
  }
  for (std::size_t j = 0; j < cage.vertexCount(); ++j) {
    const Vec3 p = cage.vertices[j] - origin_;
    v[3 * j] = float(p.x);
    v[3 * j + 1] = float(p.y);
    v[3 * j + 2] = float(p.z);
  }
  for (std::size_t k = 0; k < cage.triangleCount(); ++k)
    for (int c = 0; c < 3; ++c) t[3 * k + c] = cage.triangles[k][c];
  rtcCommitGeometry(geometry);
  rtcAttachGeometry(scene, geometry);
  rtcReleaseGeometry(geometry);
  // Build the BVH on this thread only, so its shape never depends on the thread count.
  tbb::task_arena(1).execute([scene] { rtcCommitScene(scene); });
  if (rtcGetDeviceError(device) != RTC_ERROR_NONE)
    throw Error(ExitCode::Internal, "embree", "Embree could not build the cage's scene");
}

CageOcclusion::~CageOcclusion() {
  if (scene_) rtcReleaseScene(static_cast<RTCScene>(scene_));
  if (device_) rtcReleaseDevice(static_cast<RTCDevice>(device_));
}

bool CageOcclusion::occluded(const Vec3& from, const Vec3& to, std::uint32_t ignore) const {
  const Vec3 d = to - from;
  const double length = norm(d);
  if (length <= 2.0 * margin_) return false;
  const Vec3 o = from - origin_;
  OcclusionContext query;
  rtcInitIntersectContext(&query.context);
  query.context.filter = skipIgnoredFace;
  query.ignore = ignore;
  RTCRay ray;
  ray.org_x = float(o.x);
  ray.org_y = float(o.y);
  ray.org_z = float(o.z);
  ray.dir_x = float(d.x);
  ray.dir_y = float(d.y);
  ray.dir_z = float(d.z);
  // Parameters along the unnormalised direction: the segment is t in [0, 1].
  ray.tnear = float(margin_ / length);
  ray.tfar = float(1.0 - margin_ / length);
  ray.time = 0.0f;
  ray.mask = 0xFFFFFFFFu;
  ray.id = 0;
  ray.flags = 0;
  rtcOccluded1(static_cast<RTCScene>(scene_), &query.context, &ray);
  return ray.tfar < 0.0f;  // Embree sets tfar to -inf on a hit
}

}  // namespace cagebake::detail
