#pragma once
// The avatar as glTF 2.0 (binary .glb, written with tinygltf): the head mesh
// with one morph target per FAP that moves its vertices, and the other parts
// (eyeballs, teeth, tongue, mouth cavity) as meshes on their own nodes at
// their neutral place, so that Blender, three.js or a game engine can play
// padface's FAP animations (`padface analyze --fap`) on the same head.
//
// Conventions: metres; glTF's axes are the avatar's head frame (+y up, +z out
// of the face, +x the avatar's own left). Morph target k is the displacement
// of Avatar::Deform at FAP k = units_per_weight[k] (every other FAP 0), so
// weight w stands for FAP value w * units_per_weight[k] in that FAP's unit;
// the names are in mesh.extras.targetNames ("open_jaw", ... as MPEG-4 names
// them) with the FAP numbers and units per weight beside them
// (mesh.extras.fapNumbers, mesh.extras.fapUnitsPerWeight). The skin field
// and the lids are linear in the FAPs, so weights add up exactly there; the
// jaw rotation and the lip / lid contacts are not (a morph target is their
// displacement at weight 1), and the eyeball and head rotations (F23-F26,
// F48-F50) are node rotations, not morphs.
// THREAD SAFETY: pure functions.

#include <string>
#include <vector>

#include "padface/core/model_files.h"
#include "padface/core/status.h"
#include "padface/synth/avatar.h"

namespace padface::synth {

struct AvatarMorph {
  int fap = 0;                  // 1..68
  double units_per_weight = 0;  // FAP units that weight 1 stands for
  std::vector<Eigen::Vector3f> displacement;  // head vertices, mm
};

// The FAP amplitudes for the morph targets: for each FAP the largest |value|
// the avatar's expression synthesis (AvatarFaps: Eq. 1, secondaries, gain)
// gives it over the 18 PEPs at -1 and +1, beyond the resting face; 512
// units for a FAP no PEP moves.
Faps FapAmplitudes(const PepFapTemplates& templates);
// One morph target per FAP whose `amplitudes` value moves a head vertex.
std::vector<AvatarMorph> AvatarMorphTargets(const Avatar& avatar, const Faps& amplitudes);

// Writes `avatar` with `morphs` as a binary glTF (.glb) atomically.
Status ExportAvatarGltf(const Avatar& avatar, const std::vector<AvatarMorph>& morphs,
                        const std::string& path);

}  // namespace padface::synth
