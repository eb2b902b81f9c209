// The avatar builder's stages on their own (synth/src/avatar_builder.h, no
// GL): the grid layout and its slits, the head mesh's topology and mirror
// map, the FDPs on a coarse grid. (The rig, stages 8-11, is exercised
// through Avatar::Deform by synth_avatar_test.cc, also without GL.)
#include <cmath>
#include <map>
#include <set>
#include <utility>

#include <gtest/gtest.h>

#include "avatar_builder.h"
#include "padface/synth/avatar.h"

namespace padface {
using synth::Avatar;
using synth::AvatarBuilder;
using synth::AvatarOptions;
using synth::PartId;
namespace {

TEST(AvatarBuilderStages, GridSlitsLieOnTheDesignLinesAndMirror) {
  AvatarBuilder b(AvatarOptions{});
  b.LayoutGrid();
  const AvatarBuilder::Grid& g = b.grid();
  ASSERT_EQ(static_cast<int>(g.theta.size()), g.columns);
  ASSERT_EQ(static_cast<int>(g.phi.size()), g.rows);
  EXPECT_DOUBLE_EQ(g.theta[g.half], 0.0);  // the midline column
  for (int j = 1; j < g.columns; ++j) EXPECT_LT(g.theta[j - 1], g.theta[j]) << j;
  for (int i = 1; i < g.rows; ++i) EXPECT_LT(g.phi[i - 1], g.phi[i]) << i;
  for (int j = 1; j < g.columns; ++j) {
    EXPECT_EQ(g.MirrorColumn(g.MirrorColumn(j)), j);
    EXPECT_DOUBLE_EQ(g.theta[g.MirrorColumn(j)], -g.theta[j]) << j;
  }
  // The mouth's corners are mirror columns either side of the midline, the
  // left eye's inner corner between the midline and its centre, its outer
  // corner beyond; the mouth row below the eye row.
  EXPECT_EQ(g.mouth_right, g.MirrorColumn(g.mouth_left));
  EXPECT_LT(g.mouth_right, g.half);
  EXPECT_GT(g.mouth_left, g.half);
  EXPECT_LT(g.half, g.eye_inner);
  EXPECT_LT(g.eye_inner, g.eye_centre);
  EXPECT_LT(g.eye_centre, g.eye_outer);
  EXPECT_LT(g.mouth_row, g.eye_row);
  // Latitude spacing is finer at the lips than at the crown (the density).
  EXPECT_LT(g.phi[g.mouth_row + 1] - g.phi[g.mouth_row], 0.5 * (g.phi[g.rows - 1] - g.phi[g.rows - 2]));
}

TEST(AvatarBuilderStages, HeadMeshIsClosedButForTheSlitsAndItsMirrorMapIsAnInvolution) {
  AvatarBuilder b(AvatarOptions{});
  b.LayoutGrid();
  b.BuildHeadMesh();
  const auto& head = b.avatar().part(PartId::kHead);
  const auto& gv = b.grid_vertices();
  const int nv = static_cast<int>(head.positions.size());
  ASSERT_EQ(static_cast<int>(gv.size()), nv);
  ASSERT_EQ(head.normals.size(), head.positions.size());
  // Every edge is shared by two triangles, except the slits' edges (the
  // mouth and the two eyes are open, each a boundary loop of an upper and a
  // lower side) and the neck's cut (row 0; the crown is closed by the pole).
  std::map<std::pair<int, int>, int> edge_use;
  for (size_t t = 0; t + 2 < head.indices.size(); t += 3) {
    for (int k = 0; k < 3; ++k) {
      const int a = static_cast<int>(head.indices[t + k]), c = static_cast<int>(head.indices[t + (k + 1) % 3]);
      ASSERT_LT(a, nv);
      ++edge_use[{std::min(a, c), std::max(a, c)}];
    }
  }
  const AvatarBuilder::Grid& g = b.grid();
  std::set<int> slits_with_a_boundary;
  int boundary = 0;
  for (const auto& [e, n] : edge_use) {
    ASSERT_LE(n, 2) << e.first << "-" << e.second;
    if (n == 2) continue;
    ++boundary;
    // Both ends on a slit row (each a slit vertex or a slit corner), or
    // both on the neck's cut.
    ASSERT_NE(e.first, b.pole());
    ASSERT_NE(e.second, b.pole());
    EXPECT_EQ(gv[e.first].row, gv[e.second].row) << e.first << "-" << e.second;
    const int row = gv[e.first].row;
    EXPECT_TRUE(row == g.mouth_row || row == g.eye_row || row == 0) << e.first;
    for (int v : {e.first, e.second})
      if (gv[v].slit >= 0) slits_with_a_boundary.insert(gv[v].slit);
  }
  EXPECT_EQ(slits_with_a_boundary, (std::set<int>{0, 1, 2}));
  // Mouth: (corner to corner) columns on each side; each eye likewise.
  const int mouth_edges = 2 * (g.mouth_left - g.mouth_right);
  const int eye_edges = 2 * (g.eye_outer - g.eye_inner);
  EXPECT_EQ(boundary, g.columns + mouth_edges + 2 * eye_edges);
  // Mirror map: an involution that negates x and keeps y and z.
  const Avatar& av = b.avatar();
  for (int v = 0; v < nv; ++v) {
    const int m = av.MirrorVertex(v);
    ASSERT_EQ(av.MirrorVertex(m), v) << v;
    EXPECT_NEAR(head.positions[m].x(), -head.positions[v].x(), 1e-3) << v;
    EXPECT_NEAR(head.positions[m].y(), head.positions[v].y(), 1e-3) << v;
    EXPECT_NEAR(head.positions[m].z(), head.positions[v].z(), 1e-3) << v;
  }
}

TEST(AvatarBuilderStages, FdpsOnACoarseGridAreWhereTheFaceIs) {
  AvatarOptions o;
  o.columns = 128;
  o.rows = 96;
  ASSERT_TRUE(AvatarBuilder::Validate(o).ok());
  AvatarBuilder b(o);
  b.LayoutGrid();
  b.BuildHeadMesh();
  b.PlaceFdps();
  const Avatar& av = b.avatar();
  const auto& p = av.part(PartId::kHead).positions;
  auto at = [&](const char* name) {
    const auto v = av.FdpVertex(name);
    EXPECT_TRUE(v.has_value()) << name;
    return p[v.value_or(0)];
  };
  // Top to bottom along the face: brows, eyes, nose tip, nose base, upper
  // lip border, the lips' seam, lower lip border, chin.
  const double ys[] = {at("4.1").y(), at("3.1").y(), at("9.3").y(), at("9.15").y(),
                       at("8.1").y(), at("2.2").y(), at("8.2").y(), at("2.1").y()};
  for (int k = 1; k < 8; ++k) EXPECT_LT(ys[k], ys[k - 1]) << k;
  // The closed mouth: the inner lips meet; the left corner at +x.
  EXPECT_NEAR((at("2.2") - at("2.3")).norm(), 0.0, 1e-3);
  EXPECT_GT(at("2.4").x(), 15.0);
  EXPECT_NEAR(at("2.4").x(), -at("2.5").x(), 1e-3);
  EXPECT_GT(at("9.3").z(), at("2.2").z());  // the nose tip in front of the lips
  // A rejected option never reaches the stages.
  o.columns = 97;
  EXPECT_FALSE(AvatarBuilder::Validate(o).ok());
}

}  // namespace
}  // namespace padface
