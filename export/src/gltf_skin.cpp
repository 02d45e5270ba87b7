// The glTF skin writer (gltf_skin.h): one buffer, one accessor per attribute, tinygltf for the
// JSON and the GLB container.
#include "cagebake/export/gltf_skin.h"

#include <tiny_gltf.h>

#include <algorithm>
#include <cstring>
#include <sstream>
#include <stdexcept>

namespace cagebake {
namespace {

// Appends data to buffer 0 as a new buffer view (4-byte aligned); returns its index.
class BufferBuilder {
 public:
  explicit BufferBuilder(tinygltf::Model& model) : model_(model) { model_.buffers.resize(1); }

  int view(const void* data, std::size_t bytes, int target = 0) {
    std::vector<unsigned char>& b = model_.buffers[0].data;
    b.resize((b.size() + 3) / 4 * 4, 0);
    tinygltf::BufferView v;
    v.buffer = 0;
    v.byteOffset = b.size();
    v.byteLength = bytes;
    v.target = target;
    const auto* p = static_cast<const unsigned char*>(data);
    b.insert(b.end(), p, p + bytes);
    model_.bufferViews.push_back(v);
    return int(model_.bufferViews.size() - 1);
  }

  int accessor(int view, int componentType, int type, std::size_t count, bool normalized = false,
               std::vector<double> lo = {}, std::vector<double> hi = {}) {
    tinygltf::Accessor a;
    a.bufferView = view;
    a.byteOffset = 0;
    a.componentType = componentType;
    a.type = type;
    a.count = count;
    a.normalized = normalized;
    a.minValues = std::move(lo);
    a.maxValues = std::move(hi);
    model_.accessors.push_back(a);
    return int(model_.accessors.size() - 1);
  }

 private:
  tinygltf::Model& model_;
};

std::vector<float> floats(const std::vector<Vec3>& v) {
  std::vector<float> f(3 * v.size());
  for (std::size_t i = 0; i < v.size(); ++i) {
    f[3 * i] = float(v[i].x);
    f[3 * i + 1] = float(v[i].y);
    f[3 * i + 2] = float(v[i].z);
  }
  return f;
}

// Component-wise min and max of float triples (the accessor bounds glTF requires).
void bounds(const std::vector<float>& f, std::vector<double>& lo, std::vector<double>& hi) {
  lo.assign(3, HUGE_VAL);
  hi.assign(3, -HUGE_VAL);
  for (std::size_t i = 0; i < f.size(); ++i) {
    lo[i % 3] = std::min(lo[i % 3], double(f[i]));
    hi[i % 3] = std::max(hi[i % 3], double(f[i]));
  }
}

// Area-weighted vertex normals of the triangles, unit length in float; (0, 0, 1) for a point on
// no (non-degenerate) triangle.
std::vector<float> vertexNormals(const std::vector<Vec3>& points, const std::vector<Triangle>& triangles) {
  std::vector<Vec3> n(points.size());
  for (const Triangle& t : triangles) {
    const Vec3 a = cross(points[t[1]] - points[t[0]], points[t[2]] - points[t[0]]);  // 2 x area x normal
    for (std::uint32_t v : t) n[v] += a;
  }
  for (Vec3& v : n) {
    const Vec3 u = normalized(v);
    v = u == Vec3{} ? Vec3{0, 0, 1} : u;
  }
  return floats(n);
}

void addMesh(const GltfSkinScene& s, tinygltf::Model& m, BufferBuilder& b) {
  const PolygonMesh& model = *s.model;
  const std::vector<float> positions = floats(model.points);
  std::vector<double> lo, hi;
  bounds(positions, lo, hi);
  tinygltf::Primitive prim;
  const int pv = b.view(positions.data(), positions.size() * sizeof(float), TINYGLTF_TARGET_ARRAY_BUFFER);
  prim.attributes["POSITION"] =
      b.accessor(pv, TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, model.points.size(), false, lo, hi);
  const TriangleMesh tri = triangulate(model);
  if (tri.triangles.empty()) {
    prim.mode = TINYGLTF_MODE_POINTS;
  } else {
    prim.mode = TINYGLTF_MODE_TRIANGLES;
    const std::vector<float> normals = vertexNormals(model.points, tri.triangles);
    const int nv = b.view(normals.data(), normals.size() * sizeof(float), TINYGLTF_TARGET_ARRAY_BUFFER);
    prim.attributes["NORMAL"] = b.accessor(nv, TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, model.points.size());
    const std::size_t count = 3 * tri.triangles.size();
    int iv = 0, type = 0;
    if (model.points.size() <= 65535) {
      std::vector<std::uint16_t> idx;
      idx.reserve(count);
      for (const Triangle& t : tri.triangles) idx.insert(idx.end(), {std::uint16_t(t[0]), std::uint16_t(t[1]), std::uint16_t(t[2])});
      iv = b.view(idx.data(), idx.size() * 2, TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER);
      type = TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT;
    } else {
      std::vector<std::uint32_t> idx;
      idx.reserve(count);
      for (const Triangle& t : tri.triangles) idx.insert(idx.end(), {t[0], t[1], t[2]});
      iv = b.view(idx.data(), idx.size() * 4, TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER);
      type = TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT;
    }
    prim.indices = b.accessor(iv, type, TINYGLTF_TYPE_SCALAR, count);
  }
  // JOINTS_n / WEIGHTS_n: set n holds slots 4n .. 4n+3 of every point.
  const SkinInfluences& in = *s.influences;
  const std::size_t P = in.points, slots = std::size_t(in.sets) * 4;
  const bool byteJoints = s.restCage->size() <= 256;
  for (int set = 0; set < in.sets; ++set) {
    std::vector<std::uint16_t> joints(4 * P), unorm(4 * P);
    std::vector<float> weights(4 * P);
    for (std::size_t p = 0; p < P; ++p)
      for (std::size_t k = 0; k < 4; ++k) {
        const std::size_t from = p * slots + std::size_t(set) * 4 + k;
        joints[4 * p + k] = in.joints[from];
        if (in.format == SkinWeightFormat::Float) weights[4 * p + k] = in.weightsFloat[from];
        else unorm[4 * p + k] = in.weightsUnorm[from];
      }
    int jv = 0;
    if (byteJoints) {
      std::vector<std::uint8_t> j8(joints.begin(), joints.end());
      jv = b.view(j8.data(), j8.size(), TINYGLTF_TARGET_ARRAY_BUFFER);
    } else {
      jv = b.view(joints.data(), joints.size() * 2, TINYGLTF_TARGET_ARRAY_BUFFER);
    }
    prim.attributes["JOINTS_" + std::to_string(set)] =
        b.accessor(jv, byteJoints ? TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE : TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT,
                   TINYGLTF_TYPE_VEC4, P);
    int wv = 0, wtype = TINYGLTF_COMPONENT_TYPE_FLOAT;
    if (in.format == SkinWeightFormat::Float) {
      wv = b.view(weights.data(), weights.size() * 4, TINYGLTF_TARGET_ARRAY_BUFFER);
    } else if (in.format == SkinWeightFormat::Unorm8) {
      std::vector<std::uint8_t> w8(unorm.begin(), unorm.end());
      wv = b.view(w8.data(), w8.size(), TINYGLTF_TARGET_ARRAY_BUFFER);
      wtype = TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE;
    } else {
      wv = b.view(unorm.data(), unorm.size() * 2, TINYGLTF_TARGET_ARRAY_BUFFER);
      wtype = TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT;
    }
    prim.attributes["WEIGHTS_" + std::to_string(set)] =
        b.accessor(wv, wtype, TINYGLTF_TYPE_VEC4, P, in.format != SkinWeightFormat::Float);
  }
  tinygltf::Mesh mesh;
  mesh.name = "model";
  mesh.primitives.push_back(prim);
  m.meshes.push_back(mesh);
}

void addSkin(const GltfSkinScene& s, tinygltf::Model& m, BufferBuilder& b) {
  const std::vector<float> rest = floats(*s.restCage);
  const std::size_t V = s.restCage->size();
  std::vector<float> ibm(16 * V, 0.0f);
  for (std::size_t i = 0; i < V; ++i) {
    float* M = ibm.data() + 16 * i;  // column-major: the translation is elements 12..14
    M[0] = M[5] = M[10] = M[15] = 1.0f;
    M[12] = -rest[3 * i];
    M[13] = -rest[3 * i + 1];
    M[14] = -rest[3 * i + 2];
  }
  tinygltf::Skin skin;
  skin.name = "cage";
  skin.inverseBindMatrices =
      b.accessor(b.view(ibm.data(), ibm.size() * 4), TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_MAT4, V);
  skin.skeleton = 1;
  tinygltf::Node modelNode, root;
  modelNode.name = "model";
  modelNode.mesh = 0;
  modelNode.skin = 0;
  root.name = "cage";
  m.nodes.push_back(modelNode);
  m.nodes.push_back(root);
  for (std::size_t i = 0; i < V; ++i) {
    tinygltf::Node joint;
    joint.name = "cage." + std::to_string(i);
    joint.translation = {double(rest[3 * i]), double(rest[3 * i + 1]), double(rest[3 * i + 2])};
    m.nodes[1].children.push_back(int(m.nodes.size()));
    skin.joints.push_back(int(m.nodes.size()));
    m.nodes.push_back(joint);
  }
  m.skins.push_back(skin);
}

void addAnimation(const GltfSkinScene& s, tinygltf::Model& m, BufferBuilder& b) {
  const std::size_t F = s.poses.size(), V = s.restCage->size();
  std::vector<float> times(F);
  for (std::size_t k = 0; k < F; ++k) times[k] = float(double(k) / s.fps);
  const int input = b.accessor(b.view(times.data(), F * 4), TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_SCALAR, F,
                               false, {double(times.front())}, {double(times.back())});
  // One view for every joint's keyframes, joint-major; one accessor per joint into it.
  std::vector<float> out(3 * F * V);
  for (std::size_t k = 0; k < F; ++k)
    for (std::size_t i = 0; i < V; ++i) {
      const Vec3& c = s.poses[k][i];
      float* o = out.data() + 3 * (i * F + k);
      o[0] = float(c.x);
      o[1] = float(c.y);
      o[2] = float(c.z);
    }
  const int view = b.view(out.data(), out.size() * 4);
  tinygltf::Animation anim;
  anim.name = "poses";
  for (std::size_t i = 0; i < V; ++i) {
    const int acc = b.accessor(view, TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, F);
    m.accessors[std::size_t(acc)].byteOffset = 12 * F * i;
    tinygltf::AnimationSampler sampler;
    sampler.input = input;
    sampler.output = acc;
    sampler.interpolation = "LINEAR";
    anim.samplers.push_back(sampler);
    tinygltf::AnimationChannel channel;
    channel.sampler = int(i);
    channel.target_node = int(2 + i);
    channel.target_path = "translation";
    anim.channels.push_back(channel);
  }
  m.animations.push_back(anim);
}

}  // namespace

std::string gltfSkinBytes(const GltfSkinScene& s, bool binary) {
  if (!s.model || !s.restCage || !s.influences) throw std::invalid_argument("gltfSkinBytes: missing input");
  if (s.influences->points != s.model->points.size())
    throw std::invalid_argument("gltfSkinBytes: one influence row per model point");
  if (!(s.fps > 0.0)) throw std::invalid_argument("gltfSkinBytes: fps must be positive");
  for (const auto& pose : s.poses)
    if (pose.size() != s.restCage->size()) throw std::invalid_argument("gltfSkinBytes: a pose per cage vertex");
  tinygltf::Model m;
  m.asset.version = "2.0";
  m.asset.generator = s.generator;
  BufferBuilder b(m);
  addMesh(s, m, b);
  addSkin(s, m, b);
  if (!s.poses.empty()) addAnimation(s, m, b);
  tinygltf::Scene scene;
  scene.nodes = {0, 1};
  m.scenes.push_back(scene);
  m.defaultScene = 0;
  m.buffers[0].data.resize((m.buffers[0].data.size() + 3) / 4 * 4, 0);
  std::ostringstream stream;
  tinygltf::TinyGLTF writer;
  if (!writer.WriteGltfSceneToStream(&m, stream, false, binary)) throw std::runtime_error("tinygltf could not serialise the scene");
  return stream.str();
}

}  // namespace cagebake
