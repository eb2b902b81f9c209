#pragma once
// --vmc HOST:PORT, --vmc-names, --vmc-shapes: the VMC sender's flags
// (runtime/vmc.h), shared by analyze, replay and live.

#include <memory>
#include <string>

#include <CLI/CLI.hpp>

#include "padface/core/model_files.h"
#include "padface/runtime/vmc.h"

namespace padface::app {

struct VmcFlags {
  std::string target;          // empty: no VMC output
  std::string names = "vrm0";  // vrm0 | vrm1 | arkit
  std::string shapes = "raw";  // raw (measured PEPs) | clean (PEPs of the PAD)
};

void AddVmcFlags(CLI::App* sub, VmcFlags* flags);

// The sender for the flags (nullptr when --vmc is not given); `paced`: send
// each frame at its time stamp (a file), else as frames come (live).
// Errors name the flag.
Expected<std::unique_ptr<runtime::VmcSink>> MakeVmcSink(const VmcFlags& flags, bool paced,
                                                        const PadPepModel& model);

}  // namespace padface::app
