#pragma once
// LiveSession: the puppeteer's user-facing state (mode, mirror, recording,
// quit, neutral-calibration requests) and what it means for the avatar,
// testable without a window or a camera.
//
// Modes: clean = the expression re-synthesised from the estimated PAD (the
// forward path PAD -> PEPs -> FAPs); raw = the measured PEPs directly;
// blend = blend_weight * raw + (1 - blend_weight) * clean, per PEP.
// Mirror: the avatar moves like the user's mirror image (yaw and roll
// negated, left and right PEPs swapped), matching a flipped camera view.
// Keys (GLFW key codes, i.e. upper-case ASCII): n neutral calibration,
// m next mode, f mirror, r recording on/off, q or Esc quit.
// THREAD SAFETY: one thread (the window's).

#include <optional>
#include <string>
#include <string_view>

#include "padface/core/model_files.h"
#include "padface/core/pad.h"
#include "padface/core/peps.h"

namespace padface::app {

enum class LiveMode { kClean, kRaw, kBlend };
const char* LiveModeName(LiveMode mode);
std::optional<LiveMode> ParseLiveMode(std::string_view name);

enum class LiveAction { kNone, kNeutral, kMode, kMirror, kRecord, kQuit };
// The action bound to a GLFW key code (0 or an unbound key: kNone).
LiveAction ActionForKey(int glfw_key);

struct LiveSessionOptions {
  LiveMode mode = LiveMode::kClean;
  bool mirror = false;
  bool record = false;        // recording from the start
  double blend_weight = 0.5;  // raw share in blend mode, [0, 1]
};

// The avatar's head pose, degrees, MPEG-4 signs (as CameraOptions).
struct AvatarPose {
  double yaw_deg = 0, pitch_deg = 0, roll_deg = 0;
};

class LiveSession {
 public:
  explicit LiveSession(const LiveSessionOptions& options);

  // Applies the key's action; returns it (kNeutral is left to the caller,
  // which owns the analyzer, and counted in neutral_requests()).
  LiveAction HandleKey(int glfw_key);

  LiveMode mode() const { return mode_; }
  bool mirror() const { return mirror_; }
  bool recording() const { return recording_; }
  bool quit() const { return quit_; }
  int neutral_requests() const { return neutral_requests_; }

  // The PEPs the avatar shows for this frame. `measured`: the frame's
  // measured PEPs, nullopt without a face (raw then shows neutral).
  Peps AvatarPeps(const PadPepModel& model, const Pad& estimated,
                  const std::optional<Peps>& measured) const;
  // The avatar's pose for the user's head pose (radians, MPEG-4 signs).
  AvatarPose PoseFor(double yaw_rad, double pitch_rad, double roll_rad) const;
  // One line for the screen: "keys: n neutral  m mode (clean)  f mirror (off) ..."
  std::string KeyHelp() const;

 private:
  LiveMode mode_;
  bool mirror_;
  bool recording_;
  bool quit_ = false;
  int neutral_requests_ = 0;
  double blend_weight_;
};

// Left and right PEPs swapped (the mirror image's expression).
Peps MirrorPeps(const Peps& peps);

}  // namespace padface::app
