// The stages of Avatar::Build (internal to padface_synth; the tests reach
// them through this header). Each stage reads what the earlier ones left in
// the builder and fills its own part of the avatar:
//
//   1 LayoutGrid          the skin grid's columns and rows, the mouth and eye slits
//   2 BuildHeadMesh       skin vertices (the radial surface), triangles, normals, mirror map
//   3 PlaceFdps           the MPEG-4 FDPs on the skin
//   4 PlaceLandmarks      the iBUG-68 landmarks (jaw outline, brows, nose, eyes, lips)
//   5 PaintHead           skin, lip, brow, hair and lash colours; the wrinkle regions
//   6 BuildRigidParts     eyeballs, teeth, tongue, mouth cavity
//   7 MeasureFapu         the FAPU from the neutral FDPs
//   8-11 the rig          skin field, lid fields, lip falloff, jaw and head blends
//
// No GL: the rig is exercised by Avatar::Deform alone.
#ifndef PADFACE_SYNTH_SRC_AVATAR_BUILDER_H_
#define PADFACE_SYNTH_SRC_AVATAR_BUILDER_H_

#include <map>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "avatar_surface.h"
#include "padface/synth/avatar.h"

namespace padface::synth {

class AvatarBuilder {
 public:
  // All stages in order; the options are checked first.
  static Expected<Avatar> Build(const AvatarOptions& options);
  static Status Validate(const AvatarOptions& options);

  // `options` must have passed Validate.
  explicit AvatarBuilder(const AvatarOptions& options);
  AvatarBuilder(const AvatarBuilder&) = delete;  // surface_ refers to design_
  AvatarBuilder& operator=(const AvatarBuilder&) = delete;

  void LayoutGrid();
  void BuildHeadMesh();
  void PlaceFdps();
  void PlaceLandmarks();
  void PaintHead();
  void BuildRigidParts();
  Status MeasureFapu();
  void BuildSkinField();
  void BuildLidFields();
  void BuildLipFalloff();
  void BuildJawAndHeadBlends();

  // Stage 1's result: theta (longitude, column j; column `half` is the
  // midline) and phi (latitude, row i) of the grid, and the slits.
  struct Grid {
    int columns = 0, half = 0, rows = 0;
    std::vector<double> theta, phi;
    int mouth_row = 0;
    int mouth_right = 0, mouth_left = 0;  // inner corner columns (2.5, 2.4)
    int eye_row = 0;
    int eye_centre = 0, eye_inner = 0, eye_outer = 0;  // the left eye's columns (theta > 0)
    int MirrorColumn(int j) const { return (2 * half - j) % columns; }
  };
  // A skin vertex: its grid cell, and for a slit vertex which side it is.
  struct GridVertex {
    int row = 0, col = 0;
    int side = 1;   // +1 original (upper side on slits), -1 lower copy
    int slit = -1;  // -1 none, 0 mouth, 1 left eye, 2 right eye
  };
  const Grid& grid() const { return grid_; }
  const std::vector<GridVertex>& grid_vertices() const { return gv_; }
  int pole() const { return pole_; }
  const Avatar& avatar() const { return av_; }

 private:
  // Slit (0 mouth, 1 left eye, 2 right eye) or -1 of an original grid cell.
  int SlitOf(int i, int j) const;
  // The lower copy of slit cell (i, j).
  int LowerCopy(int i, int j) const { return lower_copy_.at({i, j}); }
  // Skull point (no features) at layout (th, ph).
  Eigen::Vector3d BaseAt(double th, double ph) const;
  // Nearest front vertex (normal toward +z) to (x, y) among the originals.
  int NearestFront(double x, double y) const;
  // Column of row `row` (theta >= 0) whose vertex x is nearest `x`.
  int ColumnOfX(int row, double x) const;
  // Row of the vermilion border (lip amount 0.5) in column `col`.
  int BorderRow(int col, bool upper) const;
  // Vertex of FDP `name` (placed by stage 3).
  int Fdp(const std::string& name) const;
  void AddFdp(const std::string& name, int v) { av_.fdp_vertices_.push_back({name, v}); }
  void AddFdpPair(const std::string& left, int v);
  // Upper-ness of vertex v with respect to a slit (1 above, 0 below, a fan
  // beyond the corners).
  double Upperness(int v, int slit) const;

  const AvatarOptions options_;
  internal::Design design_;
  internal::HeadSurface surface_;
  Grid grid_;
  std::vector<GridVertex> gv_;
  int pole_ = 0;
  std::map<std::pair<int, int>, int> lower_copy_;  // (row, col) -> copy index
  // Per skin vertex, from the surface: vermilion amount, lip coordinates, skull point.
  std::vector<double> lip_amount_, lip_t_, lip_u_;
  std::vector<char> lip_upper_;
  std::vector<Eigen::Vector3d> base_;
  Avatar av_;
};

}  // namespace padface::synth

#endif  // PADFACE_SYNTH_SRC_AVATAR_BUILDER_H_
