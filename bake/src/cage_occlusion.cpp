// Embree occlusion rays against a cage (cage_occlusion.h).
#include "cage_occlusion.h"

#include <embree3/rtcore.h>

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
  // One thread-free device: the callers parallelise over points with TBB themselves.
  RTCDevice device = rtcNewDevice("threads=1,verbose=0");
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
  rtcCommitScene(scene);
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

namespace {
template <class Packet>
void castPacket(RTCScene scene, OcclusionContext& query, Packet& packet, const int* valid);
template <>
void castPacket<RTCRay4>(RTCScene scene, OcclusionContext& query, RTCRay4& packet, const int* valid) {
  rtcOccluded4(valid, scene, &query.context, &packet);
}
template <>
void castPacket<RTCRay8>(RTCScene scene, OcclusionContext& query, RTCRay8& packet, const int* valid) {
  rtcOccluded8(valid, scene, &query.context, &packet);
}
}  // namespace

template <class Packet, int N>
void CageOcclusion::occludedPacket(const Vec3& from, const Vec3* to, int n, std::uint32_t ignore, bool* occluded) const {
  // Lane by lane as the single-ray query does (same origin, direction, tnear and tfar).
  Packet packet;
  int valid[N];
  bool any = false;
  const Vec3 o = from - origin_;
  for (int i = 0; i < N; ++i) {
    valid[i] = 0;
    packet.org_x[i] = float(o.x);
    packet.org_y[i] = float(o.y);
    packet.org_z[i] = float(o.z);
    packet.time[i] = 0.0f;
    packet.mask[i] = 0xFFFFFFFFu;
    packet.id[i] = unsigned(i);
    packet.flags[i] = 0;
    packet.dir_x[i] = packet.dir_y[i] = packet.dir_z[i] = 0.0f;
    packet.tnear[i] = 0.0f;
    packet.tfar[i] = 0.0f;
    if (i >= n) continue;
    const Vec3 d = to[i] - from;
    const double length = norm(d);
    if (length <= 2.0 * margin_) continue;
    valid[i] = -1;
    any = true;
    packet.dir_x[i] = float(d.x);
    packet.dir_y[i] = float(d.y);
    packet.dir_z[i] = float(d.z);
    packet.tnear[i] = float(margin_ / length);
    packet.tfar[i] = float(1.0 - margin_ / length);
  }
  if (any) {
    OcclusionContext query;
    rtcInitIntersectContext(&query.context);
    query.context.filter = skipIgnoredFace;
    query.ignore = ignore;
    castPacket(static_cast<RTCScene>(scene_), query, packet, valid);
  }
  for (int i = 0; i < n; ++i) occluded[i] = valid[i] != 0 && packet.tfar[i] < 0.0f;
}

void CageOcclusion::occluded(const Vec3& from, const Vec3* to, int n, std::uint32_t ignore, bool* occluded) const {
  for (int begin = 0; begin < n;) {
    const int left = n - begin;
    if (left == 1) occluded[begin] = this->occluded(from, to[begin], ignore);
    else if (left <= 4) occludedPacket<RTCRay4, 4>(from, to + begin, left, ignore, occluded + begin);
    else occludedPacket<RTCRay8, 8>(from, to + begin, left < 8 ? left : 8, ignore, occluded + begin);
    begin += left == 1 ? 1 : left <= 4 ? left : (left < 8 ? left : 8);
  }
}

}  // namespace cagebake::detail
