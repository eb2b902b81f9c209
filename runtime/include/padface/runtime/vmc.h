#pragma once
// VMC protocol output: padface as a VMC "performer" that drives a VTuber
// application's own model (VSeeFace, VMagicMirror, Warudo, VNyan, ...) over
// OSC / UDP, after sh-akira's VirtualMotionCaptureProtocol (marionette spec,
// V2.x / 3.x: /VMC/Ext/OK, /VMC/Ext/T, /VMC/Ext/Root/Pos, /VMC/Ext/Bone/Pos,
// /VMC/Ext/Blend/Val, /VMC/Ext/Blend/Apply; names case-sensitive).
//
// Three layers, each testable alone:
//  - VmcMapping: the versioned blendshape table (models/vmc_blendshapes.json,
//    compiled in as the default): per name set (vrm0, vrm1, arkit), each
//    blendshape from the PAD (an expression preset) or from PEPs (a shape).
//  - VmcFrameOf: one processed frame -> the values to send (pure).
//  - VmcBundles: those values as OSC bundles of at most max_bundle_bytes
//    each (one bundle for vrm0 / vrm1; ARKit's 52 names need more; the last
//    bundle ends with /VMC/Ext/Blend/Apply), and VmcSink, the FrameSink that
//    sends them with liblo, paced at the clip's time stamps when asked.
// Head pose goes to the Head and Neck bones (Unity's frame, as VMC uses:
// left-handed, y up, the model facing +z), split 60 / 40 between them.
// THREAD SAFETY: VmcMapping is immutable; a VmcSink belongs to one thread.

#include <array>
#include <chrono>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "padface/core/model_files.h"
#include "padface/core/pad.h"
#include "padface/core/peps.h"
#include "padface/core/status.h"
#include "padface/runtime/frame_sink.h"
#include "padface/runtime/puppeteer.h"

namespace padface::runtime {

enum class VmcNameSet { kVrm0, kVrm1, kArkit };
Expected<VmcNameSet> ParseVmcNameSet(const std::string& name);  // "vrm0", "vrm1", "arkit"
const char* VmcNameSetName(VmcNameSet set);

struct VmcBlendshape {
  std::string name;
  // Either an expression preset driven by PAD (emotion: the word's PAD)...
  std::optional<Pad> emotion;
  // ...or a shape: clamp(sum weight * PEP, 0, 1).
  std::vector<std::pair<PepId, double>> pep_weights;
};

struct VmcMapping {
  int version = 0;
  double emotion_radius = 0.6;  // PAD distance at which a preset reaches 0
  double sigma_full = 0.15;     // mean PAD sigma at or below which the gate is 1
  double sigma_zero = 0.45;     // ... at or above which it is 0
  std::array<std::vector<VmcBlendshape>, 3> sets;  // by VmcNameSet

  const std::vector<VmcBlendshape>& Set(VmcNameSet s) const { return sets[static_cast<int>(s)]; }
};

// Parses and checks a mapping file's text (`origin` names it in errors:
// "FILE: sets.vrm0.Joy: unknown emotion word 'hapy'").
Expected<VmcMapping> ParseVmcMapping(const std::string& text, const std::string& origin);
Expected<VmcMapping> LoadVmcMapping(const std::string& path);
// The shipped table (models/vmc_blendshapes.json, compiled in).
const VmcMapping& DefaultVmcMapping();

// Where the shapes' PEPs come from: measured on the face (raw) or those of
// the estimated PAD by Eq. 3 (clean), as `live`'s modes.
enum class VmcShapes { kRaw, kClean };

struct VmcFrame {
  double time_s = 0;
  bool tracking = false;                  // a face was measured and used
  std::array<float, 4> head_quat{0, 0, 0, 1};  // x y z w, Unity frame, Head bone (local)
  std::array<float, 4> neck_quat{0, 0, 0, 1};  // Neck bone (local)
  std::vector<std::pair<std::string, float>> blend;  // every name of the set, in its order
};

// The gate of the PAD presets for the estimate's sigmas (0 ... 1).
double VmcEmotionGate(const VmcMapping& m, const Pad& sigma);
// One blendshape's value for a PAD (with its gate) and PEPs.
double VmcBlendValue(const VmcMapping& m, const VmcBlendshape& b, const Pad& pad, double gate,
                     const Peps& peps);
// The head rotation (MPEG-4 signs, radians: yaw > 0 to the performer's left,
// pitch > 0 down, roll > 0 toward the right shoulder) as a Unity quaternion
// (x, y, z, w), scaled by `fraction` of each angle.
std::array<float, 4> VmcHeadQuaternion(double yaw_rad, double pitch_rad, double roll_rad,
                                       double fraction);
// `model` is needed for VmcShapes::kClean only (nullptr otherwise).
VmcFrame VmcFrameOf(const VmcMapping& m, VmcNameSet set, VmcShapes shapes, const PadPepModel* model,
                    const capture::Frame& frame, const PipelineFrame& p);
// The same with the shapes' PEPs given (e.g. what `live`'s mode shows).
VmcFrame VmcFrameWithPeps(const VmcMapping& m, VmcNameSet set, const capture::Frame& frame,
                          const PipelineFrame& p, const Peps& shape_peps);

// The frame as OSC bundles (serialised, ready to send), each at most
// max_bundle_bytes (a message is never split; the first bundle starts with
// OK, T, Root and the bones; the last ends with Apply).
Expected<std::vector<std::string>> VmcBundles(const VmcFrame& f, size_t max_bundle_bytes = 1472);

struct VmcOptions {
  std::string host = "127.0.0.1";
  int port = 39539;  // the marionette side (39540: a performer's receiving port)
  VmcNameSet names = VmcNameSet::kVrm0;
  VmcShapes shapes = VmcShapes::kRaw;
  // Send each frame at its time stamp after the first (a recording plays at
  // its own speed); false: as fast as frames come (live: they come in real time).
  bool paced = true;
  size_t max_bundle_bytes = 1472;  // a 1500-byte MTU minus the IP and UDP headers
};

// Parses "HOST:PORT" or "PORT" (host 127.0.0.1) into options->host / port.
Status ParseVmcTarget(const std::string& text, VmcOptions* options);

struct VmcStats {
  long frames = 0, bundles = 0, bytes = 0;
  size_t max_bundle_bytes = 0;
};

class VmcSink : public FrameSink {
 public:
  // Fails naming the host / port when liblo cannot make the address.
  static Expected<std::unique_ptr<VmcSink>> Open(const VmcOptions& options, const VmcMapping& mapping,
                                                 const PadPepModel* model);
  ~VmcSink() override;
  Status Write(const capture::Frame& frame, const PipelineFrame& p) override;
  // Sends one frame's values (paced as the options say).
  Status Send(const VmcFrame& f);
  const VmcOptions& options() const { return options_; }
  const VmcMapping& mapping() const { return *mapping_; }
  const VmcStats& stats() const { return stats_; }

 private:
  VmcSink() = default;
  VmcOptions options_;
  const VmcMapping* mapping_ = nullptr;
  const PadPepModel* model_ = nullptr;
  void* address_ = nullptr;  // lo_address
  std::optional<std::chrono::steady_clock::time_point> start_;
  double first_t_ = 0;
  VmcStats stats_;
};

// The sender as a live sink: the mouth / eye / brow shapes follow `live`'s
// mode (clean, raw, blend; the m key) as the window's avatar does, the
// presets the PAD. (The f key's mirror is the window's: VTuber apps mirror
// on their side.)
class VmcLiveSink : public LiveSink {
 public:
  VmcLiveSink(std::unique_ptr<VmcSink> sink, const PadPepModel& model)
      : sink_(std::move(sink)), model_(&model) {}
  Status Show(const LiveState& state, const LiveFrame* frame) override;
  const VmcSink& sender() const { return *sink_; }

 private:
  std::unique_ptr<VmcSink> sink_;
  const PadPepModel* model_;
};

}  // namespace padface::runtime
