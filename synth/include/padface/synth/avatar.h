#pragma once
// The padface avatar: a procedurally built 3D head driven by MPEG-4 FAPs.
//
// WHAT THIS REPRESENTS: an Avatar is the neutral head (a watertight-but-for-
// three-slits grid surface for skin, lips, lids and brows, plus rigid parts:
// two eyeballs, upper and lower teeth, tongue and a dark mouth cavity), the
// MPEG-4 feature points (FDPs) that FAPs drive, each a known vertex, the 68
// iBUG/dlib landmark anchors, the avatar's own FAPU measured from its neutral
// FDPs (reference section 1.1), and the deformation weights of every FAP,
// precomputed once by Build(). Deform() is the per-frame step: FAP values in,
// deformed vertex positions and normals and rigid-part transforms out.
//
// Coordinate frame ("head frame"): the MPEG-4 neutral-face frame in
// millimetres: +x toward the face's own left, +y up, +z forward out of the
// face; the origin is between the pupils, on the eye line, at the depth of
// the skull's centre.
//
// FAP semantics (exact at the FDP, each FAP alone): a translation FAP moves
// its FDP by value x FAPU along its MPEG-4 direction. Exceptions, by design:
//  - eyelid FAPs 19-22 move the lid margin FDP exactly in x and y; its z
//    follows the eyeball surface so the lid slides over the eye;
//  - when lips (or lids) would pass through each other, the one that is not
//    being pushed yields: the FDP of the FAP that pushes stays exact, the
//    other lip is pushed along (so F4 > 0 alone or F5 > 0 alone is exact);
//  - F3 (open_jaw) rotates the jaw region about the condyle axis with the
//    forward glide that makes chin 2.1 move straight down by F3 x MNS; the
//    lip FDPs do not ride with the jaw (MPEG-4: open_jaw does not set the
//    lip opening); F14/F15 translate the jaw region.
// FAPs 23-26 rotate the eyeballs (the pupil FDPs 3.5/3.6), 27/28 thrust
// them, 29/30 dilate the pupils, 48-50 rotate the head about 7.1 (the neck
// blends). FAPs without a feature on this avatar (1, 2, 43-47 tongue, 65-68
// ears) are ignored.
//
// THREAD SAFETY: an Avatar is immutable after Build(); Deform() is const and
// reentrant (each caller owns its AvatarFrame).

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "padface/core/faps.h"
#include "padface/core/fapu.h"
#include "padface/core/landmarks.h"
#include "padface/core/status.h"

namespace padface::synth {

// A triangle mesh in its own part frame (the head frame for the head).
struct MeshPart {
  std::vector<Eigen::Vector3f> positions;  // #V
  std::vector<Eigen::Vector3f> normals;    // #V, unit
  std::vector<Eigen::Vector4f> colors;     // #V, linear RGB albedo + specular weight in w
  std::vector<Eigen::Vector3f> aux;        // #V, part-specific shading input (see PartId)
  std::vector<std::uint32_t> indices;      // 3 per triangle, counter-clockwise from outside
};

// The parts of the avatar. aux holds: head: the expression-wrinkle region
// of the vertex (region, mask in [0, 1], line coordinate; region 0 none,
// see Wrinkle); eyeballs: unit position
// on the eyeball in its own frame (+z is the gaze); teeth: (arch parameter
// in [-1, 1], height in [0, 1], 0); others: (0,0,0).
enum class PartId : int { kHead, kEyeL, kEyeR, kUpperTeeth, kLowerTeeth, kTongue, kMouth };
inline constexpr int kPartCount = 7;

struct AvatarOptions {
  int columns = 248;        // head grid columns around the head (even, >= 96)
  int rows = 176;           // head grid rows from the neck to the crown (>= 80)
  double eyeball_radius_mm = 13.0;  // cartoon-sized eyes (a human eye is ~12)
  double iris_radius_mm = 6.0;      // neutral lids are tangent to the iris
  double eye_separation_mm = 64.0;  // ES0: pupil to pupil
  double mouth_width_mm = 52.0;     // MW0: outer lip corners
  // Validated by Build(): ranges above.
};

// The expression wrinkles the renderer shades (a head vertex's aux.x is its
// region + 1 for these, in this order; region 0: none).
enum class Wrinkle : int {
  kForehead,      // horizontal lines: brow raise (F31-F36 up)
  kGlabella,      // vertical frown lines between the brows: squeeze (F37/F38), inner brows down
  kNose,          // nose wrinkle: nose sides (F61/F62), upper lip raise, strong squeeze
  kCrowsFeetL,    // fan beyond the left outer eye corner: left cheek raise (F41), lower lid up
  kCrowsFeetR,
  kNasolabialL,   // fold from the left ala past the mouth corner: corner up (F12/F59), cheek (F41)
  kNasolabialR,
  kBrowShadow,    // the eye sockets darken under lowered, squeezed brows (F31-F38)
  kLipPress,      // pressed lips (F4/F5, F51/F52 toward the seam): the vermilion rolls in
                  // and thins, what shows of it is darker, the seam a tight dark line
};
inline constexpr int kWrinkleCount = 9;

// One landmark as a convex combination of up to two head vertices.
struct LandmarkAnchor {
  std::array<int, 2> vertex = {0, 0};
  std::array<float, 2> weight = {1.f, 0.f};
};

// The per-frame state produced by Avatar::Deform. Preallocate one with
// Avatar::NeutralFrame() and reuse it (Deform() allocates only small scratch).
struct AvatarFrame {
  std::vector<Eigen::Vector3f> head_positions;  // #V_head, head frame (mm)
  std::vector<Eigen::Vector3f> head_normals;    // #V_head, unit
  // Rigid transform of every part (part frame -> head frame); the head's is
  // the identity (its vertices are already in the head frame).
  std::array<Eigen::Affine3f, kPartCount> part_transforms;
  float pupil_scale_l = 1.f;  // FAP 29 (dilation), 1 = neutral pupil
  float pupil_scale_r = 1.f;  // FAP 30
  // Depth of each expression wrinkle (Wrinkle order) in [0, 1], from the FAPs.
  std::array<float, kWrinkleCount> wrinkles{};
};

// The wrinkle depths Deform() stores in AvatarFrame::wrinkles for `faps`
// (FAPU: the avatar's), each in [0, 1].
std::array<float, kWrinkleCount> WrinkleDepths(const Faps& faps, const Fapu& fapu);

class Avatar {
 public:
  // Builds the head and precomputes every FAP weight. Fails on invalid options.
  static Expected<Avatar> Build(const AvatarOptions& options = {});

  const MeshPart& part(PartId id) const { return parts_[static_cast<int>(id)]; }
  // The avatar's own FAPU, measured from its neutral FDPs.
  const Fapu& fapu() const { return fapu_; }

  // Head vertex of FDP `name` ("2.3"), nullopt when the avatar has no such
  // vertex (3.5/3.6 are pupils on the eyeballs: see NeutralFdp/FdpPosition).
  std::optional<int> FdpVertex(std::string_view name) const;
  // Names of all FDPs the avatar knows, e.g. "2.1" ... "9.15", "3.5", "7.1".
  std::vector<std::string> FdpNames() const;
  // Position of FDP `name` in `frame` (head frame, mm); nullopt when unknown.
  std::optional<Eigen::Vector3f> FdpPosition(const AvatarFrame& frame,
                                             std::string_view name) const;

  // The 68 iBUG landmark anchors (jaw contour: the frontal silhouette).
  const std::array<LandmarkAnchor, kLandmarkCount>& landmark_anchors() const {
    return landmarks_;
  }
  // Landmark positions in `frame`, head frame (mm).
  std::array<Eigen::Vector3f, kLandmarkCount> Landmarks3d(const AvatarFrame& frame) const;

  // For head vertex v, its mirror image across x = 0 (itself on the midline).
  int MirrorVertex(int v) const { return mirror_[v]; }
  // For the mouth and eye slits: pairs (upper copy, lower copy) of the inner
  // lip contour and of the lid margins, from the right corner to the left.
  const std::vector<std::array<int, 2>>& lip_pairs() const { return lip_pairs_; }
  const std::vector<std::array<int, 2>>& lid_pairs_l() const { return lid_pairs_[0]; }
  const std::vector<std::array<int, 2>>& lid_pairs_r() const { return lid_pairs_[1]; }
  // Rotation centre of F48-F50 (FDP 7.1) and the eyeball centres, head frame.
  Eigen::Vector3f head_pivot() const { return head_pivot_; }
  Eigen::Vector3f eye_centre(int side) const { return eye_centre_[side]; }  // 0 left, 1 right
  float eyeball_radius() const { return eyeball_radius_; }  // mm
  // Half the neutral lid opening (the lids are tangent to this iris), mm.
  float iris_radius() const { return iris_radius_; }
  // The mouth cavity (PartId::kMouth) as built: an ellipsoid's centre and
  // half-axes, head frame (mm). Deform widens it in x and y (and makes it
  // shallower, so that it stays behind the teeth and lips) when the lips
  // part outside its front silhouette, as in a wide smile (its part
  // transform; avatar_deform.cc CavityFit).
  Eigen::Vector3f mouth_cavity_centre() const { return cavity_centre_; }
  Eigen::Vector3f mouth_cavity_axes() const { return cavity_axes_; }

  // A frame holding the neutral face (also: storage for Deform).
  AvatarFrame NeutralFrame() const;
  // Per-frame deformation: `faps` in each FAP's unit (this avatar's FAPU).
  // Non-finite FAP values are treated as 0. `frame` must come from
  // NeutralFrame() of this avatar (sizes are checked).
  void Deform(const Faps& faps, AvatarFrame* frame) const;

  // Number of non-zero precomputed skin weights (a size figure for reports).
  size_t weight_count() const { return skin_weights_.size(); }

 private:
  friend class AvatarBuilder;
  Avatar() = default;

  struct SkinWeight {   // CSR-like: vertex v takes weight w of node n
    std::uint32_t node;
    float weight;
  };
  struct Node {         // an FDP (or an anchor pinned to zero) of the skin field
    std::string name;
    int vertex;
  };
  struct LidWeight {    // eyelid field (F19-F22) and lid collision falloff
    std::uint32_t vertex;
    float weight;       // of the lid's FAP (1 at its margin FDP)
    float falloff;      // of a contact correction (1 on the margin)
    std::uint16_t column;  // index into the slit's pair list
    std::uint8_t eye;      // 0 left, 1 right
    std::uint8_t upper;    // 1 upper lid, 0 lower lid
  };
  struct LipFalloff {   // lip collision falloff
    std::uint32_t vertex;
    float weight;
    std::uint16_t column;
    std::uint8_t upper;
  };

  std::array<MeshPart, kPartCount> parts_;
  Fapu fapu_;
  std::vector<Node> nodes_;
  std::vector<std::uint32_t> skin_offsets_;  // #V_head + 1
  std::vector<SkinWeight> skin_weights_;
  std::vector<float> jaw_weight_;            // #V_head
  std::vector<float> head_weight_;           // #V_head (F48-F50 blend)
  std::vector<LidWeight> lid_weights_;
  std::array<int, kFapCount + 1> fap_node_{};  // skin node of each FAP's FDP, -1 none
  std::vector<std::uint32_t> eye_region_[2]; // vertices kept outside the eyeball
  std::vector<LipFalloff> lip_falloff_;
  std::vector<std::array<int, 2>> lip_pairs_;
  std::vector<std::array<int, 2>> lid_pairs_[2];
  std::vector<int> mirror_;
  std::vector<std::pair<std::string, int>> fdp_vertices_;
  std::array<LandmarkAnchor, kLandmarkCount> landmarks_{};
  Eigen::Vector3f head_pivot_ = Eigen::Vector3f::Zero();
  Eigen::Vector3f jaw_pivot_ = Eigen::Vector3f::Zero();
  Eigen::Vector3f eye_centre_[2];
  float eyeball_radius_ = 13.f;
  float iris_radius_ = 6.f;
  float lid_clearance_ = 0.6f;
  Eigen::Vector3f cavity_centre_ = Eigen::Vector3f::Zero();
  Eigen::Vector3f cavity_axes_ = Eigen::Vector3f::Ones();
};

}  // namespace padface::synth
