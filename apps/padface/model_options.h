#pragma once
// --pad-pep / --pep-fap flags shared by the commands that use the models:
// the file given, else the default compiled into the binary.

#include <memory>
#include <string>

#include <CLI/CLI.hpp>

#include "padface/core/model_files.h"

namespace padface::app {

struct ModelPaths {
  std::string pad_pep;  // empty: the shipped default
  std::string pep_fap;  // empty: the shipped default
};

inline void AddModelOptions(CLI::App* sub, ModelPaths* paths) {
  sub->add_option("--pad-pep", paths->pad_pep,
                  "PAD-to-PEP model file (default: the shipped models/pad_pep.json)");
  sub->add_option("--pep-fap", paths->pep_fap,
                  "PEP-to-FAP template file (default: the shipped models/pep_fap.json)");
}

inline Expected<PadPepModel> LoadPadPep(const ModelPaths& p) {
  if (p.pad_pep.empty()) return DefaultPadPepModel();
  return LoadPadPepModel(p.pad_pep);
}

inline Expected<PepFapTemplates> LoadPepFap(const ModelPaths& p) {
  if (p.pep_fap.empty()) return DefaultPepFapTemplates();
  return LoadPepFapTemplates(p.pep_fap);
}

}  // namespace padface::app
