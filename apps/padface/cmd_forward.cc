// padface forward --pad P,A,D | --emotion WORD: the forward path PAD -> PEP -> FAP.
#include <iostream>
#include <memory>
#include <string>

#include <fmt/core.h>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "model_options.h"
#include "padface/core/emotion_words.h"
#include "padface/synth/forward.h"

namespace padface::app {
using synth::PadToPeps;
using synth::PepsToFaps;
namespace {

struct ForwardOptions {
  std::string pad;
  std::string emotion;
  bool json = false;
  ModelPaths models;
};

int RunForward(const ForwardOptions& o) {
  Pad pad;
  std::string label;
  if (!o.pad.empty()) {
    auto p = ParsePad(o.pad);
    if (!p) {
      std::cerr << "padface forward: --pad: " << p.error().message << "\n";
      return kExitUsage;
    }
    pad = *p;
  } else {
    auto w = FindWord(o.emotion);
    if (!w) {
      std::cerr << "padface forward: --emotion: " << w.error().message << "\n";
      return kExitFailure;
    }
    pad = w->pad;
    label = std::string(w->name);
  }
  if (!pad.InUnitBox()) {
    std::cerr << "padface forward: PAD must lie in [-1, 1]^3, got " << FormatPad(pad) << "\n";
    return kExitUsage;
  }
  auto model = LoadPadPep(o.models);
  if (!model) {
    std::cerr << "padface forward: " << model.error().message << "\n";
    return kExitFailure;
  }
  auto templates = LoadPepFap(o.models);
  if (!templates) {
    std::cerr << "padface forward: " << templates.error().message << "\n";
    return kExitFailure;
  }
  const Peps peps = PadToPeps(*model, pad);
  const Faps faps = PepsToFaps(*templates, peps);
  const WordMatch nearest = NearestWords(pad, Vocabulary::kPaper, 1).front();

  if (o.json) {
    nlohmann::ordered_json j;
    j["pad"] = {{"P", pad.p}, {"A", pad.a}, {"D", pad.d}};
    if (!label.empty()) j["emotion"] = label;
    j["nearest_word"] = std::string(nearest.word.name);
    nlohmann::ordered_json jp = nlohmann::ordered_json::object();
    for (const PepInfo& info : PepTable()) jp[std::string(info.code)] = peps[info.id];
    j["peps"] = jp;
    nlohmann::ordered_json jf = nlohmann::ordered_json::object();
    for (int n = 1; n <= kFapCount; ++n) {
      if (faps[n] != 0.0) jf[std::to_string(n)] = faps[n];
    }
    j["faps"] = jf;
    std::cout << j.dump(2) << "\n";
    return kExitOk;
  }
  fmt::print("PAD {}{}  (nearest word: {})\n\n", FormatPad(pad),
             label.empty() ? "" : " = " + label, nearest.word.name);
  fmt::print("{:<5} {:>7}  {}\n", "PEP", "value", "meaning");
  for (const PepInfo& info : PepTable()) {
    const double v = peps[info.id];
    fmt::print("{:<5} {:7.3f}  {}\n", info.code, v,
               v > 0 ? info.plus_meaning : (v < 0 ? info.minus_meaning : std::string_view("neutral")));
  }
  fmt::print("\n{:<4} {:<22} {:>10} {:<5}\n", "FAP", "name", "value", "unit");
  for (int n = 1; n <= kFapCount; ++n) {
    if (faps[n] == 0.0) continue;
    const FapInfo& f = FapTable(n);
    fmt::print("{:<4} {:<22} {:10.1f} {:<5}\n", n, f.name, faps[n], FapuName(f.unit));
  }
  return kExitOk;
}

}  // namespace

void AddForwardCommand(CLI::App& app, int* rc) {
  auto opts = std::make_shared<ForwardOptions>();
  CLI::App* sub = app.add_subcommand(
      "forward", "the forward model: PAD -> 18 PEPs (Eq. 3) -> MPEG-4 FAPs (Eq. 1)");
  auto* pad = sub->add_option("--pad", opts->pad, "P,A,D, each in [-1, 1]");
  auto* emo = sub->add_option("--emotion", opts->emotion, "an emotion word (happy, rm:angry, ...)");
  pad->excludes(emo);
  emo->excludes(pad);
  sub->add_flag("--json", opts->json, "print JSON instead of tables");
  AddModelOptions(sub, &opts->models);
  sub->callback([opts, rc, sub] {
    if (opts->pad.empty() && opts->emotion.empty()) {
      std::cerr << "padface forward: give --pad P,A,D or --emotion WORD\n" << sub->help();
      *rc = kExitUsage;
      return;
    }
    *rc = RunForward(*opts);
  });
}

}  // namespace padface::app
