#include "padface/runtime/puppet_state.h"

#include <algorithm>
#include <cmath>

#include "padface/synth/forward.h"

namespace padface::runtime {
using synth::AvatarFaps;
using synth::AvatarFapsOfMeasured;
using synth::PadToPeps;

const char* LiveModeName(LiveMode mode) {
  switch (mode) {
    case LiveMode::kClean:
      return "clean";
    case LiveMode::kRaw:
      return "raw";
    case LiveMode::kBlend:
      return "blend";
  }
  return "?";
}

std::optional<LiveMode> ParseLiveMode(std::string_view name) {
  for (LiveMode m : {LiveMode::kClean, LiveMode::kRaw, LiveMode::kBlend})
    if (name == LiveModeName(m)) return m;
  return std::nullopt;
}

PuppetState::PuppetState(const LiveSessionOptions& o)
    : mode_(o.mode),
      mirror_(o.mirror),
      recording_(o.record),
      blend_weight_(std::clamp(o.blend_weight, 0.0, 1.0)) {}

void PuppetState::Apply(const LiveRequest& r) {
  using Kind = LiveRequest::Kind;
  switch (r.kind) {
    case Kind::kCalibrate:
      ++neutral_requests_;
      break;
    case Kind::kNextMode:
      mode_ = mode_ == LiveMode::kClean ? LiveMode::kRaw
              : mode_ == LiveMode::kRaw ? LiveMode::kBlend
                                        : LiveMode::kClean;
      break;
    case Kind::kSetMode:
      mode_ = r.mode;
      break;
    case Kind::kToggleMirror:
      mirror_ = !mirror_;
      break;
    case Kind::kSetMirror:
      mirror_ = r.on;
      break;
    case Kind::kToggleRecording:
      recording_ = !recording_;
      break;
    case Kind::kSetRecording:
      recording_ = r.on;
      break;
    case Kind::kStop:
      quit_ = true;
      break;
  }
}

Peps MirrorPeps(const Peps& peps) {
  Peps out;
  for (const PepInfo& info : PepTable()) out[info.mirror] = peps[info.id];
  return out;
}

Peps PuppetState::AvatarPeps(const PadPepModel& model, const Pad& estimated,
                             const std::optional<Peps>& measured) const {
  const Peps clean = PadToPeps(model, estimated);
  const Peps raw = measured ? *measured : Peps();
  Peps out;
  const double w = mode_ == LiveMode::kClean ? 0.0 : mode_ == LiveMode::kRaw ? 1.0 : blend_weight_;
  for (int i = 0; i < kPepCount; ++i) {
    const PepId id = PepAt(i);
    out[id] = std::clamp(w * raw[id] + (1.0 - w) * clean[id], -1.0, 1.0);
  }
  return mirror_ ? MirrorPeps(out) : out;
}

Faps PuppetState::AvatarFapsFor(const PepFapTemplates& templates, const PadPepModel& model,
                                const Pad& estimated, const std::optional<Peps>& measured) const {
  const double w = mode_ == LiveMode::kClean ? 0.0 : mode_ == LiveMode::kRaw ? 1.0 : blend_weight_;
  const auto prepared = [this](Peps p) {
    for (int i = 0; i < kPepCount; ++i) p[PepAt(i)] = std::clamp(p[PepAt(i)], -1.0, 1.0);
    return mirror_ ? MirrorPeps(p) : p;
  };
  const Faps clean = AvatarFaps(templates, prepared(PadToPeps(model, estimated)));
  if (w <= 0.0) return clean;
  const Faps raw = AvatarFapsOfMeasured(templates, prepared(measured ? *measured : Peps()));
  if (w >= 1.0) return raw;
  Faps out;
  for (int n = 1; n <= kFapCount; ++n) out[n] = (1.0 - w) * clean[n] + w * raw[n];
  return out;
}

AvatarPose PuppetState::PoseFor(double yaw_rad, double pitch_rad, double roll_rad) const {
  constexpr double kDeg = 180.0 / M_PI;
  const double s = mirror_ ? -1.0 : 1.0;
  return {s * yaw_rad * kDeg, pitch_rad * kDeg, s * roll_rad * kDeg};
}

}  // namespace padface::runtime
