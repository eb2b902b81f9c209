#pragma once
// The puppeteer's user-facing state (mode, mirror, recording, stop, neutral
// calibration requests) changed by typed requests, and what it means for the
// avatar; no window, no key codes (the window maps its keys to requests,
// runtime/live_session.h).
//
// Modes: clean = the expression re-synthesised from the estimated PAD (the
// forward path PAD -> PEPs -> FAPs); raw = the measured PEPs directly;
// blend = blend_weight * raw + (1 - blend_weight) * clean, per PEP.
// Mirror: the avatar moves like the user's mirror image (yaw and roll
// negated, left and right PEPs swapped), matching a flipped camera view.
// THREAD SAFETY: one thread (the engine's render thread, or a test's).

#include <optional>
#include <string_view>

#include "padface/core/faps.h"
#include "padface/core/model_files.h"
#include "padface/core/pad.h"
#include "padface/core/peps.h"

namespace padface::runtime {

enum class LiveMode { kClean, kRaw, kBlend };
const char* LiveModeName(LiveMode mode);
std::optional<LiveMode> ParseLiveMode(std::string_view name);

struct LiveSessionOptions {
  LiveMode mode = LiveMode::kClean;
  bool mirror = false;
  bool record = false;        // recording from the start
  double blend_weight = 0.5;  // raw share in blend mode, [0, 1]
};

// A change the user (a key, a test, a remote control) asks of the engine.
struct LiveRequest {
  enum class Kind {
    kCalibrate,        // neutral calibration over the next calibration_s of frames
    kNextMode,         // clean -> raw -> blend -> clean
    kSetMode,          // to `mode`
    kToggleMirror,
    kSetMirror,        // to `on`
    kToggleRecording,
    kSetRecording,     // to `on`
    kStop,
  };
  Kind kind;
  LiveMode mode = LiveMode::kClean;
  bool on = false;
  static LiveRequest Calibrate() { return {Kind::kCalibrate}; }
  static LiveRequest NextMode() { return {Kind::kNextMode}; }
  static LiveRequest SetMode(LiveMode m) { return {Kind::kSetMode, m}; }
  static LiveRequest ToggleMirror() { return {Kind::kToggleMirror}; }
  static LiveRequest SetMirror(bool on) { return {Kind::kSetMirror, LiveMode::kClean, on}; }
  static LiveRequest ToggleRecording() { return {Kind::kToggleRecording}; }
  static LiveRequest SetRecording(bool on) { return {Kind::kSetRecording, LiveMode::kClean, on}; }
  static LiveRequest Stop() { return {Kind::kStop}; }
};

// The avatar's head pose, degrees, MPEG-4 signs (as synth::CameraOptions).
struct AvatarPose {
  double yaw_deg = 0, pitch_deg = 0, roll_deg = 0;
};

class PuppetState {
 public:
  explicit PuppetState(const LiveSessionOptions& options);

  // Applies the request (kCalibrate is left to the engine, which owns the
  // analyzer, and counted in neutral_requests()).
  void Apply(const LiveRequest& request);

  LiveMode mode() const { return mode_; }
  bool mirror() const { return mirror_; }
  bool recording() const { return recording_; }
  bool quit() const { return quit_; }
  int neutral_requests() const { return neutral_requests_; }

  // The PEPs the avatar shows for this frame. `measured`: the frame's
  // measured PEPs, nullopt without a face (raw then shows neutral).
  Peps AvatarPeps(const PadPepModel& model, const Pad& estimated,
                  const std::optional<Peps>& measured) const;
  // The avatar's FAPs for this frame: clean draws the PEPs of the estimated
  // PAD with the template file's gain (AvatarFaps), raw the measured PEPs
  // with the measured profile (AvatarFapsOfMeasured, as `render --peps-of`
  // does), blend mixes the two FAP sets by the blend weight; PEPs clamped
  // to [-1, 1] and mirrored as AvatarPeps does. Clean mode's FAPs are
  // AvatarFaps(templates, AvatarPeps(...)) exactly.
  Faps AvatarFapsFor(const PepFapTemplates& templates, const PadPepModel& model,
                     const Pad& estimated, const std::optional<Peps>& measured) const;
  // The avatar's pose for the user's head pose (radians, MPEG-4 signs).
  AvatarPose PoseFor(double yaw_rad, double pitch_rad, double roll_rad) const;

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

}  // namespace padface::runtime
