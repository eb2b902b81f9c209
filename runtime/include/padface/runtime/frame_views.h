#pragma once
// What the live loop draws (OpenCV images; the window shows them with GL):
//   - the live window: camera view with landmarks and head axes | avatar,
//     above the 18 PEPs as bars | PAD with sigmas, nearest word, mode, fps,
//     latency, drops, recording and the keys;
//   - the side-by-side frame (input | input with landmarks | avatar) of
//     `analyze --resynth` and of `live` without a display.
// In padface_runtime_render (with the analysis outputs), apart from
// padface_runtime so that a front end without OpenCV drawing links less.
// THREAD SAFETY: pure functions.

#include <opencv2/core/mat.hpp>
#include <optional>
#include <string>

#include "padface/core/landmarks.h"
#include "padface/inverse/estimator.h"
#include "padface/tracking/face_analyzer.h"

namespace padface::runtime {

// Height of each panel of the side-by-side frame, pixels.
inline constexpr int kSideBySidePx = 360;

// The input, the input with its landmarks (and head axes when `pose` is
// given) and `avatar` (kSideBySidePx high), side by side; `label` is written
// on the avatar.
cv::Mat SideBySideFrame(const cv::Mat& bgr, const std::optional<Landmarks68>& landmarks_px,
                        const cv::Mat& avatar, const std::string& label,
                        const std::optional<tracking::HeadPose>& pose = std::nullopt,
                        const tracking::HeadPoseOptions& pose_options = {});

// The overlay of `padface track --overlay`: tracking state and confidence,
// landmarks, pupils, head axes and the 18 PEPs as bars (opacity by
// confidence), drawn on `img` (the analysed frame).
void DrawTrackOverlay(cv::Mat& img, const tracking::FrameAnalysis& analysis, const tracking::AnalyzerOptions& options);

// Landmarks, pupils and head axes drawn on `image` (the analysed frame).
void DrawFaceOverlay(const tracking::FrameAnalysis& analysis, const tracking::HeadPoseOptions& pose_options,
                     cv::Mat* image);

inline constexpr int kLiveWindowWidth = 1280;
inline constexpr int kLiveWindowHeight = 720;
inline constexpr int kLivePanelWidth = 640;  // camera and avatar panels
inline constexpr int kLivePanelHeight = 480;

struct LiveView {
  cv::Mat camera_bgr;  // the frame with its overlay (already mirrored if asked)
  cv::Mat avatar_bgr;  // kLivePanelWidth x kLivePanelHeight
  const tracking::FrameAnalysis* analysis = nullptr;  // nullptr: nothing processed yet
  const inverse::PadEstimate* estimate = nullptr;
  bool mirror = false;    // the avatar mirrors the user
  std::string mode;       // "clean", "raw", "blend"
  std::string keys;       // the key help line
  std::string status;     // e.g. "camera disconnected, waiting" (drawn large)
  std::string info;       // e.g. "neutral: calibrating"
  double fps = 0;         // avatar frames drawn per second
  double latency_ms = 0;  // frame arrival -> avatar drawn, recent median
  uint64_t dropped = 0;   // frames skipped (newest wins)
  std::string recording;  // empty: not recording; else the file
};

// The whole window, kLiveWindowWidth x kLiveWindowHeight, BGR8.
cv::Mat ComposeLiveWindow(const LiveView& view);

// The camera panel's rectangle in the window (for tests).
inline cv::Rect LiveCameraPanel() { return {0, 0, kLivePanelWidth, kLivePanelHeight}; }
inline cv::Rect LiveAvatarPanel() {
  return {kLivePanelWidth, 0, kLivePanelWidth, kLivePanelHeight};
}

// `image` scaled to fit `size` (aspect kept), centred on black; the scale
// and offset used are returned.
cv::Mat Letterbox(const cv::Mat& image, cv::Size size, double* scale = nullptr,
                  cv::Point* offset = nullptr);

}  // namespace padface::runtime
