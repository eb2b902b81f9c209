#pragma once
// SIGINT / SIGTERM for commands that write a file as they go (track
// --overlay, render --trajectory): the signal only sets a flag; the loop
// finishes the current frame, closes the container (a playable file) and the
// command exits 1 saying it was interrupted.

#include <atomic>
#include <csignal>

namespace padface::app {

inline std::atomic<bool>& StopFlag() {
  static std::atomic<bool> flag{false};
  return flag;
}
inline void OnStopSignal(int) { StopFlag() = true; }
inline void InstallStopSignals() {
  std::signal(SIGINT, OnStopSignal);
  std::signal(SIGTERM, OnStopSignal);
}
inline bool StopRequested() { return StopFlag().load(); }

}  // namespace padface::app
