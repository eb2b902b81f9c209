// The avatar as glTF: written with tinygltf, read back with tinygltf, and
// every morph target checked against the avatar's own deformation.
#include <gtest/gtest.h>
#include <tiny_gltf.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>

#include "padface/core/model_files.h"
#include "padface/synth/avatar.h"
#include "padface/synth/gltf.h"

namespace padface {
using synth::Avatar;
using synth::AvatarFrame;
using synth::AvatarMorph;
using synth::AvatarMorphTargets;
using synth::ExportAvatarGltf;
using synth::FapAmplitudes;
using synth::MeshPart;
using synth::PartId;
using synth::kPartCount;
namespace {

namespace fs = std::filesystem;

// Reads accessor `index` as vec3 floats.
std::vector<Eigen::Vector3f> ReadVec3(const tinygltf::Model& m, int index) {
  const tinygltf::Accessor& a = m.accessors.at(index);
  const tinygltf::BufferView& v = m.bufferViews.at(a.bufferView);
  const unsigned char* p = m.buffers.at(v.buffer).data.data() + v.byteOffset + a.byteOffset;
  EXPECT_EQ(a.componentType, TINYGLTF_COMPONENT_TYPE_FLOAT);
  EXPECT_EQ(a.type, TINYGLTF_TYPE_VEC3);
  std::vector<Eigen::Vector3f> out(a.count);
  for (size_t i = 0; i < a.count; ++i) std::memcpy(out[i].data(), p + 12 * i, 12);
  return out;
}

class AvatarGltf : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    avatar_ = new Avatar(*Avatar::Build());
    morphs_ = new std::vector<AvatarMorph>(
        AvatarMorphTargets(*avatar_, FapAmplitudes(DefaultPepFapTemplates())));
    path_ = (fs::temp_directory_path() / ("padface_gltf_" + std::to_string(::getpid()) + ".glb")).string();
    ASSERT_TRUE(ExportAvatarGltf(*avatar_, *morphs_, path_).ok());
  }
  static void TearDownTestSuite() {
    fs::remove(path_);
    delete morphs_;
    delete avatar_;
  }
  static Avatar* avatar_;
  static std::vector<AvatarMorph>* morphs_;
  static std::string path_;
};
Avatar* AvatarGltf::avatar_ = nullptr;
std::vector<AvatarMorph>* AvatarGltf::morphs_ = nullptr;
std::string AvatarGltf::path_;

TEST_F(AvatarGltf, ReadsBackWithAMorphTargetPerMovingFap) {
  tinygltf::Model m;
  tinygltf::TinyGLTF loader;
  std::string err, warn;
  ASSERT_TRUE(loader.LoadBinaryFromFile(&m, &err, &warn, path_)) << err;
  EXPECT_EQ(m.asset.version, "2.0");
  ASSERT_EQ(m.meshes.size(), static_cast<size_t>(kPartCount));
  const tinygltf::Mesh& head = m.meshes[0];
  EXPECT_EQ(head.name, "head");
  ASSERT_EQ(head.primitives.size(), 1u);
  const tinygltf::Primitive& prim = head.primitives[0];
  ASSERT_EQ(prim.targets.size(), morphs_->size());
  ASSERT_TRUE(head.extras.Has("targetNames"));
  const auto& names = head.extras.Get("targetNames");
  ASSERT_EQ(names.ArrayLen(), morphs_->size());
  // The jaw, the lips' corners, the brows and the lids each move the head.
  std::set<std::string> got;
  for (size_t i = 0; i < names.ArrayLen(); ++i) got.insert(names.Get(static_cast<int>(i)).Get<std::string>());
  for (const char* want : {"open_jaw", "stretch_l_cornerlip", "raise_l_cornerlip", "raise_l_i_eyebrow",
                           "close_t_l_eyelid", "lower_t_midlip"})
    EXPECT_TRUE(got.count(want)) << want;
  EXPECT_GE(morphs_->size(), 30u);
  // The base mesh is the neutral head in metres.
  const auto base = ReadVec3(m, prim.attributes.at("POSITION"));
  const MeshPart& part = avatar_->part(PartId::kHead);
  ASSERT_EQ(base.size(), part.positions.size());
  for (size_t v = 0; v < base.size(); v += 97) EXPECT_NEAR(base[v].y(), part.positions[v].y() * 1e-3f, 1e-7f);
  // Each target is the deformation at its FAP's amplitude.
  AvatarFrame frame = avatar_->NeutralFrame();
  const AvatarFrame neutral = avatar_->NeutralFrame();
  for (size_t t = 0; t < prim.targets.size(); ++t) {
    const AvatarMorph& morph = (*morphs_)[t];
    EXPECT_EQ(head.extras.Get("fapNumbers").Get(static_cast<int>(t)).GetNumberAsInt(), morph.fap);
    const auto target = ReadVec3(m, prim.targets[t].at("POSITION"));
    Faps faps;
    faps[morph.fap] = morph.units_per_weight;
    avatar_->Deform(faps, &frame);
    float worst = 0;
    for (size_t v = 0; v < target.size(); ++v)
      worst = std::max(worst, (neutral.head_positions[v] + target[v] * 1e3f - frame.head_positions[v]).norm());
    EXPECT_LT(worst, 1e-3f) << FapTable(morph.fap).name;  // mm
  }
}

TEST_F(AvatarGltf, SkinFapsAddUpLinearly) {
  // Half a brow raise plus half a lip-corner raise: the base plus half of
  // each target (the skin field is linear; the jaw and contacts are not).
  const AvatarMorph* brow = nullptr;
  const AvatarMorph* corner = nullptr;
  for (const AvatarMorph& m : *morphs_) {
    if (FapTable(m.fap).name == "raise_l_i_eyebrow") brow = &m;
    if (FapTable(m.fap).name == "raise_l_cornerlip") corner = &m;
  }
  ASSERT_TRUE(brow && corner);
  Faps faps;
  faps[brow->fap] = 0.5 * brow->units_per_weight;
  faps[corner->fap] = 0.5 * corner->units_per_weight;
  AvatarFrame frame = avatar_->NeutralFrame();
  const AvatarFrame neutral = avatar_->NeutralFrame();
  avatar_->Deform(faps, &frame);
  float worst = 0;
  for (size_t v = 0; v < frame.head_positions.size(); ++v) {
    const Eigen::Vector3f blended =
        neutral.head_positions[v] + 0.5f * brow->displacement[v] + 0.5f * corner->displacement[v];
    worst = std::max(worst, (blended - frame.head_positions[v]).norm());
  }
  EXPECT_LT(worst, 1e-3f);
}

TEST_F(AvatarGltf, AnUnwritablePathFailsNamingIt) {
  auto st = ExportAvatarGltf(*avatar_, *morphs_, "/nonexistent-dir/head.glb");
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.error().message.find("/nonexistent-dir/head.glb"), std::string::npos) << st.error().message;
}

}  // namespace
}  // namespace padface
