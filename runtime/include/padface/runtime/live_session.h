#pragma once
// The window's keys over the puppeteer's state (padface/runtime/puppet_state.h):
// a key becomes a typed request (LiveRequest) for the engine; LiveSession is
// the state with the keys bound, testable without a window or a camera.
// Keys (GLFW key codes, i.e. upper-case ASCII): n neutral calibration,
// m next mode, f mirror, r recording on/off, q or Esc quit.
// THREAD SAFETY: one thread (the window's).

#include <optional>
#include <string>

#include "padface/runtime/puppet_state.h"

namespace padface::runtime {


enum class LiveAction { kNone, kNeutral, kMode, kMirror, kRecord, kQuit };
// The action bound to a GLFW key code (0 or an unbound key: kNone).
LiveAction ActionForKey(int glfw_key);
// The engine's request for an action (nullopt for kNone).
std::optional<LiveRequest> RequestFor(LiveAction action);

// One line for the screen: "keys: n neutral  m mode (clean)  f mirror (off) ..."
std::string KeyHelp(const PuppetState& state);

class LiveSession : public PuppetState {
 public:
  explicit LiveSession(const LiveSessionOptions& options) : PuppetState(options) {}
  // Applies the key's request; returns its action.
  LiveAction HandleKey(int glfw_key);
  std::string KeyHelp() const { return runtime::KeyHelp(*this); }
};

}  // namespace padface::runtime
