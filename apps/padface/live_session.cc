#include "live_session.h"

#include <algorithm>
#include <cmath>

#include "padface/synth/forward.h"

namespace padface::app {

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

LiveAction ActionForKey(int key) {
  switch (key) {
    case 'N':
      return LiveAction::kNeutral;
    case 'M':
      return LiveAction::kMode;
    case 'F':
      return LiveAction::kMirror;
    case 'R':
      return LiveAction::kRecord;
    case 'Q':
    case 256:  // GLFW_KEY_ESCAPE
      return LiveAction::kQuit;
    default:
      return LiveAction::kNone;
  }
}

LiveSession::LiveSession(const LiveSessionOptions& o)
    : mode_(o.mode),
      mirror_(o.mirror),
      recording_(o.record),
      blend_weight_(std::clamp(o.blend_weight, 0.0, 1.0)) {}

LiveAction LiveSession::HandleKey(int key) {
  const LiveAction a = ActionForKey(key);
  switch (a) {
    case LiveAction::kNeutral:
      ++neutral_requests_;
      break;
    case LiveAction::kMode:
      mode_ = mode_ == LiveMode::kClean ? LiveMode::kRaw
              : mode_ == LiveMode::kRaw ? LiveMode::kBlend
                                        : LiveMode::kClean;
      break;
    case LiveAction::kMirror:
      mirror_ = !mirror_;
      break;
    case LiveAction::kRecord:
      recording_ = !recording_;
      break;
    case LiveAction::kQuit:
      quit_ = true;
      break;
    case LiveAction::kNone:
      break;
  }
  return a;
}

Peps MirrorPeps(const Peps& peps) {
  Peps out;
  for (const PepInfo& info : PepTable()) out[info.mirror] = peps[info.id];
  return out;
}

Peps LiveSession::AvatarPeps(const PadPepModel& model, const Pad& estimated,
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

AvatarPose LiveSession::PoseFor(double yaw_rad, double pitch_rad, double roll_rad) const {
  constexpr double kDeg = 180.0 / M_PI;
  const double s = mirror_ ? -1.0 : 1.0;
  return {s * yaw_rad * kDeg, pitch_rad * kDeg, s * roll_rad * kDeg};
}

std::string LiveSession::KeyHelp() const {
  return std::string("keys: n neutral   m mode (") + LiveModeName(mode_) + ")   f mirror (" +
         (mirror_ ? "on" : "off") + ")   r record (" + (recording_ ? "on" : "off") + ")   q quit";
}

}  // namespace padface::app
