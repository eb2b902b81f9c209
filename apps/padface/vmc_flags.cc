#include "vmc_flags.h"

namespace padface::app {

void AddVmcFlags(CLI::App* sub, VmcFlags* flags) {
  sub->add_option("--vmc", flags->target,
                  "send each frame to a VTuber app over the VMC protocol (OSC / UDP): HOST:PORT or "
                  "PORT (127.0.0.1); 39539 is the usual receiving port (README, \"VMC\")");
  sub->add_option("--vmc-names", flags->names,
                  "the VMC blendshape names: vrm0 (VRM 0.x presets), vrm1 (VRM 1.0 expressions) or "
                  "arkit (the 52 ARKit / perfect-sync names)")
      ->capture_default_str()
      ->check(CLI::IsMember({"vrm0", "vrm1", "arkit"}));
  sub->add_option("--vmc-shapes", flags->shapes,
                  "the mouth / eye / brow blendshapes from the measured PEPs (raw) or from those of "
                  "the estimated PAD (clean); the emotion presets always follow the PAD (live: "
                  "the shapes follow --mode and the m key instead)")
      ->capture_default_str()
      ->check(CLI::IsMember({"raw", "clean"}));
}

Expected<std::unique_ptr<runtime::VmcSink>> MakeVmcSink(const VmcFlags& flags, bool paced,
                                                        const PadPepModel& model) {
  if (flags.target.empty()) return std::unique_ptr<runtime::VmcSink>();
  runtime::VmcOptions o;
  if (Status st = runtime::ParseVmcTarget(flags.target, &o); !st)
    return Error{"--vmc: " + st.error().message};
  auto names = runtime::ParseVmcNameSet(flags.names);
  if (!names) return Error{"--vmc-names: " + names.error().message};
  o.names = *names;
  o.shapes = flags.shapes == "clean" ? runtime::VmcShapes::kClean : runtime::VmcShapes::kRaw;
  o.paced = paced;
  auto sink = runtime::VmcSink::Open(o, runtime::DefaultVmcMapping(), &model);
  if (!sink) return Error{"--vmc: " + sink.error().message};
  return std::move(*sink);
}

}  // namespace padface::app
