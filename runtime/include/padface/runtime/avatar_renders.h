#pragma once
// The avatar drawn for `padface render` and any other front end, without a
// command line: a PAD/PEP trajectory (CSV) as a video, the contact sheets
// (the paper's Figure 8 words; the seven JAFFE categories at their PAD) and
// a measured photo beside the avatar driven by its PEPs (raw) and by its
// estimated PAD (clean). Every face goes through AvatarFaps (the template
// file's resting face, secondary FAPs and gain). In padface_runtime_render.
// THREAD SAFETY: one thread (one EGL context) per call.

#include <functional>
#include <optional>
#include <opencv2/core/mat.hpp>
#include <string>
#include <vector>

#include "padface/core/landmarks.h"
#include "padface/core/model_files.h"
#include "padface/core/pad.h"
#include "padface/core/peps.h"
#include "padface/synth/avatar.h"
#include "padface/synth/camera.h"

namespace padface::runtime {

// A trajectory: times (strictly increasing) and per-key-frame PEPs, from a
// CSV with a header row and one row per key frame:
//   time,P,A,D               seconds; PAD each in [-1, 1] (-> PEPs by Eq. 3)
//   time,3.1,1.1L,1.1R,...   seconds; any subset of the 18 PEP codes, each in
//                            [-1, 1], the others 0
// Any file of the per-frame schema (padface/core/frame_columns.h) is read:
// `timestamp` stands for `time`, a file with both P,A,D and PEP columns
// (`padface analyze` output) is drawn from its P,A,D, and a column outside
// the schema is refused unless `ignore_extra_columns`. Errors name the file
// and line.
struct Trajectory {
  std::string path;
  std::vector<double> t;
  std::vector<Peps> peps;           // at each key frame (Eq. 3 of its PAD for PAD rows)
  std::vector<Pad> pads;            // PAD rows: each key frame's PAD; PEP rows: empty
  PadPepModel pad_pep;              // PAD rows: the model that maps a PAD to PEPs
  std::vector<std::string> labels;  // "PAD p,a,d" for PAD rows, else empty
};
Expected<Trajectory> LoadTrajectory(const std::string& path, const PadPepModel& pad_pep,
                                    bool ignore_extra_columns);

// The PEPs at `t`: for a PAD trajectory, Eq. 3 of the PAD linearly
// interpolated between the key frames (the face drawn on a ramp is the face
// of a PAD on the line between the keys; Eq. 3 is quadratic, so the mean of
// the keys' PEPs would be no PAD's face); for a PEP trajectory, the PEPs
// linearly interpolated. `segment` carries the key frame reached over calls
// with increasing t (start at 0).
Peps TrajectoryPepsAt(const Trajectory& trajectory, double t, size_t* segment);

// The longest video a trajectory renders (about 67 minutes at 25 fps).
inline constexpr double kMaxTrajectoryFrames = 100000;

struct TrajectoryVideo {
  int frames = 0;   // frames written
  int planned = 0;  // from the first to the last time at the frame rate
  bool stopped = false;
};
// The trajectory rendered at `fps` from its first to its last time into
// `output` (.mp4/.avi), the time written on each frame; `stop` (may be
// empty) is asked before every frame and ends the video early (closed; asked
// before the first, nothing is written: frames 0 and no file).
Expected<TrajectoryVideo> RenderTrajectoryVideo(const Trajectory& trajectory,
                                                const PepFapTemplates& templates,
                                                const synth::Avatar& avatar, const synth::CameraOptions& camera,
                                                double fps, const std::string& output,
                                                const std::function<bool()>& stop = {});

// The seven JAFFE expression categories at their PAD (DESIGN.md, paper
// Table 6 category means), in the order of the contact sheet.
struct CategoryPad {
  const char* code;
  const char* name;
  Pad pad;
};
const std::vector<CategoryPad>& JaffeCategoryPads();

// The camera of a sheet's cell: `camera` framed on the face, and the
// compact 300x330 cell when `compact` (the command's default size).
synth::CameraOptions SheetCellCamera(const synth::CameraOptions& camera, bool compact);

enum class SheetKind { kWords, kCategories };
struct ExpressionSheet {
  cv::Mat image;  // BGR8
  int cells = 0;
};
// kWords: the neutral face, the paper's six basic emotions (Figure 8 order),
// then its other words; kCategories: JaffeCategoryPads. The PAD is written
// under each face.
Expected<ExpressionSheet> RenderExpressionSheet(SheetKind kind, const PadPepModel& pad_pep,
                                                const PepFapTemplates& templates,
                                                const synth::Avatar& avatar, const synth::CameraOptions& camera,
                                                bool compact);

// The image, or the frame of a video at `at` seconds (< 0: its middle).
Expected<cv::Mat> ReadStillOrFrame(const std::string& path, double at);

// A photo scaled and padded (grey) into a w x h cell, centred on its face
// when landmarks are given.
cv::Mat PhotoCell(const cv::Mat& photo, const std::optional<Landmarks68>& landmarks_px, int w,
                  int h);

struct PepsOfOptions {
  std::string photo;                 // image, or video with `at`
  double at = -1.0;                  // seconds (< 0: the middle of a video)
  std::vector<std::string> neutral;  // the person's neutral image(s); empty: the stranger
  bool parts = false;                // also the full-size renders
  // The raw avatar: true (default) the measured PEPs (AvatarFapsOfMeasured,
  // the fourth round's raw path); false the faithful path
  // (faithful_retarget.h: the landmarks' FAPs redrawn directly, the PEPs
  // only for what landmarks cannot see). The classifier agrees less with
  // the faithful one (README, Expressive avatar, fifth round).
  bool raw_from_peps = true;
  double raw_gain = 1.0;             // FaithfulRetargetOptions::gain
  bool lips_from_image = false;      // PepMeasureOptions::lips_from_image
};
struct PepsOf {
  cv::Mat sheet;  // photo | raw | clean
  Peps raw;       // the measured PEPs
  Faps observed;  // the FAPs measured from the landmarks (the face's FAPU)
  Faps raw_faps;  // the raw avatar's FAPs
  // Faithful path only: RMS landmark misfit of the raw avatar against the
  // face's displacements, and their size (head-frame units, FaithfulFaps).
  double raw_residual_hf = 0.0, raw_target_hf = 0.0;
  Pad pad;        // the estimated PAD
  std::string word;  // nearest word of the paper's vocabulary ("" if none)
  cv::Mat photo, raw_full, clean_full;  // with `parts`: the photo, `camera` renders
  Landmarks68 landmarks_px;  // the tracker's (dlib's) 68 landmarks on the photo, pixels
};
// The photo measured (tracking, PEPs, PAD; a still), the avatar driven by
// its PEPs and by its PAD. Errors from the neutral images start
// "neutral_images: "; others name the photo ("--peps-of: " for reading it).
Expected<PepsOf> RenderPepsOf(const PepsOfOptions& options, const PadPepModel& pad_pep,
                              const PepFapTemplates& templates, const synth::Avatar& avatar,
                              const synth::CameraOptions& camera, bool compact);

// Writes a RenderPepsOf result: `output` (the sheet) and, with `parts`,
// STEM.photo.png, STEM.raw.png and STEM.clean.png beside it (STEM: `output`
// without its extension; with `landmarks`, the tracker's landmarks drawn on
// the photo part). Returns the report a front end prints: the files, the
// measured PEPs, the PAD and its nearest word, and for the faithful path
// (`raw_from_peps` false) the raw avatar's misfit.
Expected<std::string> WritePepsOf(PepsOf* result, const std::string& output, bool parts,
                                  bool landmarks, bool raw_from_peps);
// The files `parts` adds beside `output`: STEM.photo.png, STEM.raw.png,
// STEM.clean.png.
std::vector<std::string> PepsOfPartPaths(const std::string& output);

// One expression: the avatar deformed by `faps` (in its FAPU, drawn as
// given), rendered headless; with `landmarks`, its 68 projected landmarks
// drawn on the image.
Expected<cv::Mat> RenderFaps(const synth::Avatar& avatar, const Faps& faps,
                             const synth::CameraOptions& camera, bool landmarks);

// The same in a GLFW window titled `title` (needs a display) until it is
// closed, Escape or Q is pressed, or `seconds` (> 0) have passed.
struct WindowShow {
  int frames = 0;           // drawn
  std::string description;  // the window's (GlfwWindow::Describe)
  cv::Mat last;             // with `keep_last`: the last frame drawn, BGR8
};
Expected<WindowShow> ShowFapsInWindow(const synth::Avatar& avatar, const Faps& faps,
                                      const synth::CameraOptions& camera, const std::string& title,
                                      double seconds, bool keep_last);

// One expression as `padface render` takes it: a PAD ("P,A,D", each in
// [-1, 1]), an emotion word, PEP assignments ("3.1=0.6,1.1L=0.5", each in
// [-1, 1], the others 0) or FAP assignments in the avatar's FAPU (drawn as
// given); at most one, none: the resting neutral face. Errors name the
// option (--pad, --emotion, --pep, --fap); *usage_error is set when the
// value's form or range is wrong (an unknown emotion word is not).
struct ExpressionInput {
  std::string pad, emotion, pep, fap;
};
struct Expression {
  Faps faps;
  std::string label;  // "neutral", "PAD p,a,d", "PEP ...", "FAP ..."
};
Expected<Expression> ExpressionOf(const ExpressionInput& input, const PadPepModel& pad_pep,
                                  const PepFapTemplates& templates, bool* usage_error);

// The view of `padface render`: --size WxH (each 64..4096), --yaw / --pitch
// (-90..90 degrees), --roll (-180..180), --zoom (0.5..8; above 1 centred on
// the face). Fails naming the option.
struct ViewInput {
  std::string size = "640x480";
  double yaw = 0, pitch = 0, roll = 0, zoom = 1.0;
};
Expected<synth::CameraOptions> RenderCamera(const ViewInput& view);

// The 68 landmarks drawn on `image` as green dots of `radius` pixels.
void DrawLandmarkDots(const Landmarks68& landmarks_px, int radius, cv::Mat* image);

}  // namespace padface::runtime
