#include "padface/synth/gltf.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <sstream>

#include <tiny_gltf.h>

#include "padface/core/io.h"
#include "padface/core/peps.h"
#include "padface/synth/forward.h"

namespace padface::synth {
namespace {

constexpr float kMetres = 1e-3f;          // the avatar is in mm, glTF in m
constexpr double kDefaultUnits = 512.0;   // a FAP no PEP moves
constexpr float kMovedMm = 1e-4f;         // a target that moves nothing is left out

const char* PartName(PartId id) {
  switch (id) {
    case PartId::kHead: return "head";
    case PartId::kEyeL: return "eye_left";
    case PartId::kEyeR: return "eye_right";
    case PartId::kUpperTeeth: return "upper_teeth";
    case PartId::kLowerTeeth: return "lower_teeth";
    case PartId::kTongue: return "tongue";
    case PartId::kMouth: return "mouth";
  }
  return "part";
}

// Appends `bytes` to the one buffer (4-byte aligned) and returns its view.
int AddView(tinygltf::Model& m, const void* data, size_t bytes, int target) {
  auto& buffer = m.buffers[0].data;
  while (buffer.size() % 4) buffer.push_back(0);
  tinygltf::BufferView view;
  view.buffer = 0;
  view.byteOffset = buffer.size();
  view.byteLength = bytes;
  view.target = target;
  const auto* p = static_cast<const unsigned char*>(data);
  buffer.insert(buffer.end(), p, p + bytes);
  m.bufferViews.push_back(view);
  return static_cast<int>(m.bufferViews.size()) - 1;
}

int AddVec3(tinygltf::Model& m, const std::vector<Eigen::Vector3f>& v, float scale, bool bounds) {
  std::vector<float> flat;
  flat.reserve(v.size() * 3);
  std::vector<double> lo(3, 1e30), hi(3, -1e30);
  for (const auto& p : v) {
    for (int i = 0; i < 3; ++i) {
      flat.push_back(p[i] * scale);
      lo[i] = std::min(lo[i], double(p[i] * scale));
      hi[i] = std::max(hi[i], double(p[i] * scale));
    }
  }
  tinygltf::Accessor a;
  a.bufferView = AddView(m, flat.data(), flat.size() * sizeof(float), TINYGLTF_TARGET_ARRAY_BUFFER);
  a.componentType = TINYGLTF_COMPONENT_TYPE_FLOAT;
  a.type = TINYGLTF_TYPE_VEC3;
  a.count = v.size();
  if (bounds) {
    a.minValues = lo;
    a.maxValues = hi;
  }
  m.accessors.push_back(a);
  return static_cast<int>(m.accessors.size()) - 1;
}

int AddColours(tinygltf::Model& m, const std::vector<Eigen::Vector4f>& c) {
  std::vector<float> flat;
  for (const auto& v : c)
    for (int i = 0; i < 4; ++i) flat.push_back(i < 3 ? std::clamp(v[i], 0.f, 1.f) : 1.f);
  tinygltf::Accessor a;
  a.bufferView = AddView(m, flat.data(), flat.size() * sizeof(float), TINYGLTF_TARGET_ARRAY_BUFFER);
  a.componentType = TINYGLTF_COMPONENT_TYPE_FLOAT;
  a.type = TINYGLTF_TYPE_VEC4;
  a.count = c.size();
  m.accessors.push_back(a);
  return static_cast<int>(m.accessors.size()) - 1;
}

int AddIndices(tinygltf::Model& m, const std::vector<std::uint32_t>& idx) {
  tinygltf::Accessor a;
  a.bufferView = AddView(m, idx.data(), idx.size() * sizeof(std::uint32_t),
                         TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER);
  a.componentType = TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT;
  a.type = TINYGLTF_TYPE_SCALAR;
  a.count = idx.size();
  m.accessors.push_back(a);
  return static_cast<int>(m.accessors.size()) - 1;
}

}  // namespace

Faps FapAmplitudes(const PepFapTemplates& templates) {
  const Faps rest = AvatarFaps(templates, Peps{});
  Faps amp;
  for (const PepInfo& pi : PepTable()) {
    for (double sign : {-1.0, 1.0}) {
      Peps one;
      one[pi.id] = sign;
      const Faps f = AvatarFaps(templates, one);
      for (int n = 1; n <= kFapCount; ++n) amp[n] = std::max(amp[n], std::abs(f[n] - rest[n]));
    }
  }
  for (int n = 1; n <= kFapCount; ++n)
    if (!(amp[n] > 0) || !std::isfinite(amp[n])) amp[n] = kDefaultUnits;
  return amp;
}

std::vector<AvatarMorph> AvatarMorphTargets(const Avatar& avatar, const Faps& amplitudes) {
  const AvatarFrame neutral = avatar.NeutralFrame();
  AvatarFrame frame = avatar.NeutralFrame();
  std::vector<AvatarMorph> out;
  for (int n = 1; n <= kFapCount; ++n) {
    Faps faps;
    faps[n] = amplitudes[n];
    avatar.Deform(faps, &frame);
    AvatarMorph morph;
    morph.fap = n;
    morph.units_per_weight = amplitudes[n];
    morph.displacement.resize(neutral.head_positions.size());
    float largest = 0.f;
    for (size_t v = 0; v < morph.displacement.size(); ++v) {
      morph.displacement[v] = frame.head_positions[v] - neutral.head_positions[v];
      largest = std::max(largest, morph.displacement[v].norm());
    }
    if (largest > kMovedMm) out.push_back(std::move(morph));
  }
  return out;
}

Status ExportAvatarGltf(const Avatar& avatar, const std::vector<AvatarMorph>& morphs,
                        const std::string& path) {
  tinygltf::Model m;
  m.asset.version = "2.0";
  m.asset.generator = std::string("padface ") + PADFACE_VERSION;
  m.buffers.emplace_back();
  tinygltf::Material skin;
  skin.name = "skin";
  skin.pbrMetallicRoughness.baseColorFactor = {1, 1, 1, 1};  // times COLOR_0
  skin.pbrMetallicRoughness.metallicFactor = 0;
  skin.pbrMetallicRoughness.roughnessFactor = 0.6;
  m.materials.push_back(skin);

  tinygltf::Scene scene;
  scene.name = "padface avatar";
  tinygltf::Node root;
  root.name = "avatar";
  m.nodes.push_back(root);
  scene.nodes.push_back(0);
  const AvatarFrame neutral = avatar.NeutralFrame();
  for (int id = 0; id < kPartCount; ++id) {
    const MeshPart& part = avatar.part(static_cast<PartId>(id));
    if (part.positions.empty() || part.indices.empty()) continue;
    tinygltf::Primitive prim;
    prim.mode = TINYGLTF_MODE_TRIANGLES;
    prim.material = 0;
    prim.attributes["POSITION"] = AddVec3(m, part.positions, kMetres, true);
    prim.attributes["NORMAL"] = AddVec3(m, part.normals, 1.f, false);
    if (part.colors.size() == part.positions.size()) prim.attributes["COLOR_0"] = AddColours(m, part.colors);
    prim.indices = AddIndices(m, part.indices);
    tinygltf::Mesh mesh;
    mesh.name = PartName(static_cast<PartId>(id));
    if (id == static_cast<int>(PartId::kHead)) {
      tinygltf::Value::Array names, numbers, units;
      for (const AvatarMorph& morph : morphs) {
        if (morph.displacement.size() != part.positions.size())
          return Error{"export: a morph target's vertex count does not match the head's"};
        prim.targets.push_back({{"POSITION", AddVec3(m, morph.displacement, kMetres, true)}});
        mesh.weights.push_back(0.0);
        names.emplace_back(std::string(FapTable(morph.fap).name));
        numbers.emplace_back(morph.fap);
        units.emplace_back(morph.units_per_weight);
      }
      tinygltf::Value::Object extras;
      extras["targetNames"] = tinygltf::Value(names);
      extras["fapNumbers"] = tinygltf::Value(numbers);
      extras["fapUnitsPerWeight"] = tinygltf::Value(units);
      mesh.extras = tinygltf::Value(extras);
    }
    mesh.primitives.push_back(prim);
    m.meshes.push_back(mesh);
    tinygltf::Node node;
    node.name = mesh.name;
    node.mesh = static_cast<int>(m.meshes.size()) - 1;
    const Eigen::Affine3f& t = neutral.part_transforms[id];
    if (!t.matrix().isIdentity(1e-6f)) {
      Eigen::Matrix4f mat = t.matrix();
      mat.block<3, 1>(0, 3) *= kMetres;
      node.matrix.assign(mat.data(), mat.data() + 16);  // column-major, as glTF
    }
    m.nodes.push_back(node);
    m.nodes[0].children.push_back(static_cast<int>(m.nodes.size()) - 1);
  }
  m.scenes.push_back(scene);
  m.defaultScene = 0;

  tinygltf::TinyGLTF writer;
  std::ostringstream out;
  if (!writer.WriteGltfSceneToStream(&m, out, /*prettyPrint=*/false, /*writeBinary=*/true))
    return Error{path + ": tinygltf could not write the glTF"};
  return WriteFileAtomic(path, out.str());
}

}  // namespace padface::synth
