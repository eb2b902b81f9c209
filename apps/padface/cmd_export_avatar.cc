// padface export-avatar: the avatar as glTF 2.0 (.glb) with one morph target
// per FAP (synth/gltf.h), for Blender, three.js or a game engine.
#include <iostream>
#include <memory>
#include <string>

#include <fmt/core.h>

#include "commands.h"
#include "output_options.h"
#include "model_options.h"
#include "padface/core/io.h"
#include "padface/synth/avatar.h"
#include "padface/synth/gltf.h"

namespace padface::app {
using synth::Avatar;
using synth::AvatarMorphTargets;
using synth::ExportAvatarGltf;
using synth::FapAmplitudes;
using synth::PartId;
namespace {

struct ExportOptions {
  std::string output;
  ModelPaths models;
};

int RunExport(const ExportOptions& o) {
  if (o.output.size() < 4 || o.output.compare(o.output.size() - 4, 4, ".glb") != 0) {
    std::cerr << "padface export-avatar: -o: '" << o.output << "' must end in .glb (binary glTF)\n";
    return kExitUsage;
  }
  auto templates = LoadPepFap(o.models);
  if (!templates) {
    std::cerr << "padface export-avatar: " << templates.error().message << "\n";
    return kExitFailure;
  }
  auto avatar = Avatar::Build();
  if (!avatar) {
    std::cerr << "padface export-avatar: " << avatar.error().message << "\n";
    return kExitFailure;
  }
  const auto morphs = AvatarMorphTargets(*avatar, FapAmplitudes(*templates));
  if (Status st = ExportAvatarGltf(*avatar, morphs, o.output); !st) {
    std::cerr << "padface export-avatar: " << st.error().message << "\n";
    return kExitFailure;
  }
  std::cout << fmt::format("{}: the avatar with {} FAP morph targets ({} head vertices)\n", o.output,
                           morphs.size(), avatar->part(PartId::kHead).positions.size());
  return kExitOk;
}

}  // namespace

void AddExportAvatarCommand(CLI::App& app, int* rc) {
  auto o = std::make_shared<ExportOptions>();
  CLI::App* sub = app.add_subcommand(
      "export-avatar", "the avatar as glTF 2.0 (.glb) with one morph target per FAP");
  RefuseInputs(sub->add_option("-o,--output", o->output, "the .glb file to write"), sub)->required();
  AddModelOptions(sub, &o->models);
  sub->callback([o, rc] { *rc = RunExport(*o); });
}

}  // namespace padface::app
