#include "padface/runtime/live_session.h"

namespace padface::runtime {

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

std::optional<LiveRequest> RequestFor(LiveAction action) {
  switch (action) {
    case LiveAction::kNeutral:
      return LiveRequest::Calibrate();
    case LiveAction::kMode:
      return LiveRequest::NextMode();
    case LiveAction::kMirror:
      return LiveRequest::ToggleMirror();
    case LiveAction::kRecord:
      return LiveRequest::ToggleRecording();
    case LiveAction::kQuit:
      return LiveRequest::Stop();
    case LiveAction::kNone:
      break;
  }
  return std::nullopt;
}

LiveAction LiveSession::HandleKey(int key) {
  const LiveAction a = ActionForKey(key);
  if (auto r = RequestFor(a)) Apply(*r);
  return a;
}

std::string KeyHelp(const PuppetState& s) {
  return std::string("keys: n neutral   m mode (") + LiveModeName(s.mode()) + ")   f mirror (" +
         (s.mirror() ? "on" : "off") + ")   r record (" + (s.recording() ? "on" : "off") +
         ")   q quit";
}

}  // namespace padface::runtime
