// padface's Python module (_padface, wrapped by the pure-Python package
// python/padface): the runtime's frame pipeline, the forward model and the
// headless renderer, with no command-line layer in between. The Python side
// (padface/__init__.py) turns the column dictionary of AnalyzeVideoColumns
// into a pandas DataFrame whose columns are the per-frame CSV schema
// (padface/core/frame_columns.h), so a DataFrame and `padface analyze`'s CSV
// hold the same rows.
//
// Every long call releases the GIL. Every padface error becomes
// padface.Error (a RuntimeError) with padface's own message; an unknown or
// ill-typed keyword option is a TypeError / ValueError naming it.
// THREAD SAFETY: one Analyzer per thread (as FramePipeline); forward() is
// pure; render() serialises on one shared headless GL context.

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <filesystem>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <fmt/core.h>
#include <opencv2/imgproc.hpp>

#include "padface/capture/frame_source.h"
#include "padface/core/emotion_words.h"
#include "padface/core/frame_columns.h"
#include "padface/core/io.h"
#include "padface/core/model_files.h"
#include "padface/core/peps.h"
#include "padface/runtime/frame_pipeline.h"
#include "padface/runtime/batch.h"
#include "padface/runtime/frame_sink.h"
#include "padface/synth/avatar.h"
#include "padface/synth/camera.h"
#include "padface/synth/forward.h"
#include "padface/synth/renderer.h"

namespace py = pybind11;

namespace padface::python {
using tracking::FrameAnalysis;
using tracking::NeutralModeName;
using tracking::TrackStateName;
using inverse::PadEstimate;
using inverse::PriorKind;
using synth::ApplyGain;
using synth::Avatar;
using synth::AvatarFaps;
using synth::Camera;
using synth::CameraOptions;
using synth::HeadlessRenderer;
using synth::PadToPeps;
using synth::PepsToFaps;
namespace {

using capture::Frame;

// padface.Error: a failure padface reports (its message unchanged).
struct PadfaceError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

template <typename T>
T Take(Expected<T> e) {
  if (!e) throw PadfaceError(e.error().message);
  return std::move(*e);
}

void Check(const Status& s) {
  if (!s) throw PadfaceError(s.error().message);
}

// The models an analysis or a render uses, owned with stable addresses (the
// pipeline keeps references to them).
struct Models {
  PadPepModel pad_pep;
  PepFapTemplates pep_fap;
};

std::unique_ptr<Models> LoadModels(const std::string& pad_pep, const std::string& pep_fap) {
  auto m = std::make_unique<Models>();
  m->pad_pep = Take(pad_pep.empty() ? DefaultPadPepModel() : LoadPadPepModel(pad_pep));
  m->pep_fap = Take(pep_fap.empty() ? DefaultPepFapTemplates() : LoadPepFapTemplates(pep_fap));
  return m;
}

double FiniteNumber(const py::handle& value, const char* name, double lo, double hi) {
  double v;
  try {
    v = value.cast<double>();
  } catch (const py::cast_error&) {
    throw py::type_error(fmt::format("option '{}' must be a number", name));
  }
  if (!std::isfinite(v) || v < lo || v > hi)
    throw py::value_error(fmt::format("option '{}' must be a finite number in [{}, {}], got {}",
                                      name, lo, hi, v));
  return v;
}

// The keyword options of Analyzer / analyze_video (the flags of `padface
// analyze`, by their Python names). Unknown names are refused.
struct AnalysisOptions {
  runtime::PipelineOptions pipeline;
  std::string pad_pep, pep_fap;
  // two_pass: True (the default, as `padface analyze`), False (the causal
  // one-pass read) or 'posterior' (--clip-posterior).
  runtime::TwoPass two_pass = runtime::TwoPass::kClipState;
};

AnalysisOptions ParseOptions(const py::kwargs& kwargs, bool allow_two_pass) {
  AnalysisOptions o;
  for (const auto& [key, value] : kwargs) {
    const std::string name = py::str(key);
    if (name == "neutral") {
      if (value.is_none()) continue;
      if (py::isinstance<py::str>(value)) {
        o.pipeline.neutral_images = {value.cast<std::string>()};
      } else {
        try {
          o.pipeline.neutral_images = value.cast<std::vector<std::string>>();
        } catch (const py::cast_error&) {
          throw py::type_error("option 'neutral' must be a path or a list of paths");
        }
      }
    } else if (name == "prior") {
      const std::string p = value.cast<std::string>();
      if (p == "neutral") {
        o.pipeline.prior = PriorKind::kNeutral;
      } else if (p == "categories") {
        o.pipeline.prior = PriorKind::kCategories;
      } else {
        throw py::value_error("option 'prior' must be 'neutral' or 'categories', got '" + p + "'");
      }
    } else if (name == "temporal") {
      o.pipeline.temporal = value.cast<bool>();
    } else if (name == "sequence") {
      o.pipeline.sequence = value.cast<bool>();
    } else if (name == "stranger_model") {
      o.pipeline.stranger_model = value.is_none() ? "" : value.cast<std::string>();
    } else if (name == "neutral_noise_sd") {
      o.pipeline.analyzer.measure.neutral_noise_reference_sd =
          FiniteNumber(value, "neutral_noise_sd", 0.0, 1e6);
    } else if (name == "neutral_noise_full_covariance") {
      o.pipeline.analyzer.measure.neutral_noise_full_covariance = value.cast<bool>();
    } else if (name == "mixture_evidence") {
      o.pipeline.mixture_decision = value.cast<bool>() ? inverse::MixtureDecision::kEvidence
                                                       : inverse::MixtureDecision::kJointMap;
    } else if (name == "lips_from_image") {
      o.pipeline.analyzer.measure.lips_from_image = value.cast<bool>();
    } else if (name == "drift") {
      o.pipeline.drift_sd_per_sqrt_s = FiniteNumber(value, "drift", 1e-9, 1e6);
    } else if (name == "category_hold") {
      o.pipeline.categories.category_hold_s = FiniteNumber(value, "category_hold", 0.0, 1e6);
    } else if (name == "category_tau") {
      o.pipeline.categories.pad_time_constant_s = FiniteNumber(value, "category_tau", 0.0, 1e6);
    } else if (name == "pad_pep") {
      o.pad_pep = value.is_none() ? "" : value.cast<std::string>();
    } else if (name == "pep_fap") {
      o.pep_fap = value.is_none() ? "" : value.cast<std::string>();
    } else if (name == "two_pass" && allow_two_pass) {
      if (py::isinstance<py::str>(value)) {
        if (value.cast<std::string>() != "posterior")
          throw py::value_error("option 'two_pass' must be True, False or 'posterior', got '" +
                                value.cast<std::string>() + "'");
        o.two_pass = runtime::TwoPass::kClipPosterior;
      } else {
        o.two_pass = value.cast<bool>() ? runtime::TwoPass::kClipState : runtime::TwoPass::kOff;
      }
    } else {
      throw py::type_error("unknown option '" + name + "'");
    }
  }
  // The combinations `padface analyze` refuses, by their keyword names.
  switch (runtime::ConflictOf(o.pipeline)) {
    case runtime::PipelineConflict::kNone:
      break;
    case runtime::PipelineConflict::kFullCovarianceWithoutNoise:
      throw py::value_error("option 'neutral_noise_full_covariance' needs neutral_noise_sd > 0");
    case runtime::PipelineConflict::kEvidenceWithoutCategories:
      throw py::value_error("option 'mixture_evidence' needs prior='categories'");
  }
  return o;
}

// The option field names of the runtime's errors, as the Python keywords.
std::string WithKeywordNames(std::string message) {
  static const std::pair<const char*, const char*> kFields[] = {
      {"neutral_images: ", "neutral: "}, {"stranger_model: ", "stranger_model: "}};
  for (const auto& [field, keyword] : kFields) {
    if (message.rfind(field, 0) == 0) message.replace(0, std::string(field).size(), keyword);
  }
  return message;
}

py::dict PepDict(const Peps& values) {
  py::dict d;
  for (const PepInfo& pi : PepTable()) d[py::str(std::string(pi.code))] = values[pi.id];
  return d;
}

py::object PadTuple(const Pad& p) { return py::make_tuple(p.p, p.a, p.d); }

// One processed frame as a dict (see Analyzer.process's docstring).
py::dict FrameDict(const Frame& f, const runtime::PipelineFrame& p) {
  const FrameAnalysis& a = p.analysis;
  const PadEstimate& e = p.estimate;
  py::dict d;
  d["frame"] = f.index;
  d["timestamp"] = f.timestamp_s;
  d["ok"] = p.ok;
  d["state"] = std::string(TrackStateName(a.track.state));
  d["confidence"] = a.track.confidence;
  if (a.track.landmarks_px) {
    py::array_t<double> lm({kLandmarkCount, 2});
    auto w = lm.mutable_unchecked<2>();
    for (int i = 0; i < kLandmarkCount; ++i) {
      w(i, 0) = (*a.track.landmarks_px)[i].x;
      w(i, 1) = (*a.track.landmarks_px)[i].y;
    }
    d["landmarks"] = lm;
  } else {
    d["landmarks"] = py::none();
  }
  if (a.pose) {
    constexpr double kDeg = 180.0 / M_PI;
    py::dict pose;
    pose["yaw_deg"] = a.pose->yaw_rad * kDeg;
    pose["pitch_deg"] = a.pose->pitch_rad * kDeg;
    pose["roll_deg"] = a.pose->roll_rad * kDeg;
    d["pose"] = pose;
  } else {
    d["pose"] = py::none();
  }
  d["peps"] = PepDict(a.peps.value);
  d["pep_confidence"] = PepDict(a.peps.confidence);
  d["pad"] = PadTuple(e.pad);
  d["sigma"] = PadTuple(e.sigma);
  d["residual"] = e.residual_rms;
  d["nearest_word"] = std::string(e.nearest_word);
  d["neutral_mode"] = std::string(NeutralModeName(a.neutral_mode));
  return d;
}

// A numpy image (H x W x 3 uint8, RGB unless bgr) as an owned BGR cv::Mat.
cv::Mat ToBgr(const py::array& image, bool bgr) {
  if (image.dtype().kind() != 'u' || image.itemsize() != 1)
    throw py::type_error("frame must be a uint8 array of shape (H, W, 3)");
  if (image.ndim() != 3 || image.shape(2) != 3 || image.shape(0) < 1 || image.shape(1) < 1)
    throw py::value_error(fmt::format("frame must have shape (H, W, 3), got {} dimensions",
                                      image.ndim()));
  const auto contiguous = py::array_t<uint8_t, py::array::c_style | py::array::forcecast>::ensure(image);
  const int h = static_cast<int>(contiguous.shape(0)), w = static_cast<int>(contiguous.shape(1));
  cv::Mat view(h, w, CV_8UC3, const_cast<uint8_t*>(contiguous.data()));
  cv::Mat out;
  if (bgr) {
    out = view.clone();
  } else {
    cv::cvtColor(view, out, cv::COLOR_RGB2BGR);
  }
  return out;
}

class Analyzer {
 public:
  explicit Analyzer(const py::kwargs& kwargs) {
    const AnalysisOptions o = ParseOptions(kwargs, /*allow_two_pass=*/false);
    models_ = LoadModels(o.pad_pep, o.pep_fap);
    py::gil_scoped_release release;
    auto p = runtime::FramePipeline::Create(o.pipeline, models_->pep_fap, models_->pad_pep,
                                            /*is_still=*/false);
    if (!p) throw PadfaceError(WithKeywordNames(p.error().message));
    pipeline_.emplace(std::move(*p));
  }

  py::dict Process(const py::array& image, double t, bool bgr) {
    if (!std::isfinite(t) || t < 0) throw py::value_error(fmt::format("t must be a finite time >= 0, got {}", t));
    if (t <= last_t_) throw py::value_error(fmt::format("t must increase: {} after {}", t, last_t_));
    Frame frame;
    frame.image_bgr = ToBgr(image, bgr);
    frame.index = next_index_;
    frame.timestamp_s = t;
    std::optional<runtime::PipelineFrame> result;
    {
      py::gil_scoped_release release;
      auto r = pipeline_->Process(frame);
      if (!r) throw PadfaceError(r.error().message);
      result = std::move(*r);
    }
    ++next_index_;
    last_t_ = t;
    return FrameDict(frame, *result);
  }

  void Reset() {
    pipeline_->Reset();
    last_t_ = -1.0;
  }

 private:
  std::unique_ptr<Models> models_;
  std::optional<runtime::FramePipeline> pipeline_;
  int next_index_ = 0;
  double last_t_ = -1.0;
};

// The rows of one source as columns, in the per-frame CSV's order (its
// header), holding the values at full precision. Runs without the GIL.
class ColumnSink : public runtime::FrameSink {
 public:
  ColumnSink() {
    // The writer's header is the column order.
    const std::string header = runtime::PadCsvHeader();
    size_t start = 0;
    for (size_t comma = header.find(','); ; comma = header.find(',', start)) {
      const size_t end = comma == std::string::npos ? header.find('\n', start) : comma;
      names_.push_back(header.substr(start, end - start));
      if (comma == std::string::npos) break;
      start = comma + 1;
    }
    values_.resize(names_.size());
  }

  Status Write(const Frame& f, const runtime::PipelineFrame& p) override {
    const FrameAnalysis& a = p.analysis;
    const PadEstimate& e = p.estimate;
    constexpr double kDeg = 180.0 / M_PI;
    constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
    std::vector<double> numbers = {static_cast<double>(f.index), f.timestamp_s, a.track.confidence,
                                   a.pose ? a.pose->yaw_rad * kDeg : kNan,
                                   a.pose ? a.pose->pitch_rad * kDeg : kNan,
                                   a.pose ? a.pose->roll_rad * kDeg : kNan};
    for (const PepInfo& pi : PepTable()) numbers.push_back(a.peps.value[pi.id]);
    for (const PepInfo& pi : PepTable()) numbers.push_back(a.peps.confidence[pi.id]);
    for (double v : {e.pad.p, e.pad.a, e.pad.d, e.sigma.p, e.sigma.a, e.sigma.d, e.residual_rms})
      numbers.push_back(v);
    const std::string texts[3] = {TrackStateName(a.track.state), std::string(e.nearest_word),
                                  NeutralModeName(a.neutral_mode)};
    // Interleave into the header's order: state after timestamp, the two
    // texts at the end.
    size_t n = 0, t = 0;
    for (size_t c = 0; c < names_.size(); ++c) {
      if (IsText(names_[c])) {
        values_[c].text.push_back(texts[t++]);
      } else {
        values_[c].number.push_back(numbers[n++]);
      }
    }
    if (n != numbers.size() || t != 3)
      return Error{"python: the per-frame columns and the CSV header disagree"};
    return Status::Ok();
  }

  static bool IsText(const std::string& name) {
    return name == "state" || name == "nearest_word" || name == "neutral_mode";
  }

  struct Column {
    std::vector<double> number;
    std::vector<std::string> text;
  };
  std::vector<std::string> names_;
  std::vector<Column> values_;
};

// Opens `path`, runs the pipeline as `padface analyze` does for one input
// (stills each alone unless sequence; two_pass: the clip's neutral first),
// each processed frame to `sinks`.
runtime::RunStats AnalyzeSource(const std::string& path, const AnalysisOptions& o,
                                const Models& models, const std::vector<runtime::FrameSink*>& sinks) {
  auto opened = runtime::OpenAnalysisInput(path, o.pipeline, o.two_pass, models.pep_fap, models.pad_pep);
  if (!opened) throw PadfaceError(WithKeywordNames(opened.error().message));
  runtime::RunStats stats = runtime::RunPipeline(*opened->source, opened->pipeline, sinks);
  if (stats.error) throw PadfaceError(stats.error->message);
  return stats;
}

py::dict StatsDict(const runtime::RunStats& s) {
  py::dict d;
  d["frames"] = s.frames;
  d["tracked"] = s.tracked;
  d["mean_pad"] = PadTuple(s.mean_pad);
  return d;
}

// {name: numpy array or list of str} and the column order.
py::tuple AnalyzeVideoColumns(const std::string& path, const py::kwargs& kwargs) {
  const AnalysisOptions o = ParseOptions(kwargs, /*allow_two_pass=*/true);
  const auto models = LoadModels(o.pad_pep, o.pep_fap);
  ColumnSink sink;
  runtime::RunStats stats;
  {
    py::gil_scoped_release release;
    stats = AnalyzeSource(path, o, *models, {&sink});
  }
  py::dict columns;
  py::list order;
  for (size_t c = 0; c < sink.names_.size(); ++c) {
    const auto& col = sink.values_[c];
    py::object value;
    if (ColumnSink::IsText(sink.names_[c])) {
      value = py::cast(col.text);
    } else {
      value = py::array_t<double>(static_cast<py::ssize_t>(col.number.size()), col.number.data());
    }
    columns[py::str(sink.names_[c])] = value;
    order.append(sink.names_[c]);
  }
  return py::make_tuple(columns, order, StatsDict(stats));
}

// The per-frame CSV of one input, byte for byte `padface analyze`'s, written
// to `csv_path` (the caller renames a temporary into place).
py::dict AnalyzeToCsv(const std::string& path, const std::string& csv_path,
                      const py::kwargs& kwargs) {
  const AnalysisOptions o = ParseOptions(kwargs, /*allow_two_pass=*/true);
  // The CSV is opened in place: one naming an input (the video, a neutral
  // image, a model file) would destroy it.
  std::vector<std::string> inputs = o.pipeline.neutral_images;
  for (const std::string& in : {path, o.pad_pep, o.pep_fap, o.pipeline.stranger_model})
    if (!in.empty()) inputs.push_back(in);
  Check(CheckOutputNotInput(csv_path, "csv_path", inputs));
  const auto models = LoadModels(o.pad_pep, o.pep_fap);
  runtime::RunStats stats;
  {
    py::gil_scoped_release release;
    auto csv = Take(runtime::CsvSink::Open(csv_path));
    stats = AnalyzeSource(path, o, *models, {csv.get()});
  }
  return StatsDict(stats);
}

Pad PadArgument(const py::handle& value, const char* name) {
  Pad pad;
  if (py::isinstance<py::str>(value)) {
    pad = Take(FindWord(value.cast<std::string>())).pad;
  } else {
    std::vector<double> v;
    try {
      v = value.cast<std::vector<double>>();
    } catch (const py::cast_error&) {
      throw py::type_error(fmt::format("'{}' must be (P, A, D) or an emotion word", name));
    }
    if (v.size() != 3)
      throw py::value_error(fmt::format("'{}' must have 3 values (P, A, D), got {}", name, v.size()));
    pad = Pad{v[0], v[1], v[2]};
  }
  if (!std::isfinite(pad.p) || !std::isfinite(pad.a) || !std::isfinite(pad.d) || !pad.InUnitBox())
    throw py::value_error(fmt::format("'{}' must lie in [-1, 1]^3, got ({}, {}, {})", name, pad.p,
                                      pad.a, pad.d));
  return pad;
}

Peps PepsArgument(const py::handle& value) {
  Peps peps;
  // Not value.cast<py::dict>(): that calls dict(value), which turns a list
  // of 18 numbers into Python's own unrelated TypeError.
  if (!py::isinstance<py::dict>(value))
    throw py::type_error("'peps' must be a dict {PEP code: value}, got " +
                         std::string(py::str(py::type::of(value).attr("__name__"))));
  const py::dict d = py::reinterpret_borrow<py::dict>(value);
  for (const auto& [key, v] : d) {
    const std::string code = py::str(key);
    const PepInfo* found = nullptr;
    for (const PepInfo& pi : PepTable())
      if (code == pi.code) found = &pi;
    if (!found) throw py::value_error("'peps': unknown PEP code '" + code + "'");
    peps[found->id] = FiniteNumber(v, ("peps[" + code + "]").c_str(), -4.0, 4.0);
  }
  return peps;
}

py::tuple Forward(const py::object& pad_value, const std::string& pad_pep, const std::string& pep_fap) {
  const Pad pad = PadArgument(pad_value, "pad");
  const auto models = LoadModels(pad_pep, pep_fap);
  const Peps peps = PadToPeps(models->pad_pep, pad);
  const Faps faps = PepsToFaps(models->pep_fap, peps);
  py::dict fap_dict;
  for (int n = 1; n <= kFapCount; ++n) fap_dict[py::int_(n)] = faps[n];
  return py::make_tuple(PepDict(peps), fap_dict);
}

// One headless renderer per process, built on first use.
struct RenderState {
  std::mutex mutex;
  std::unique_ptr<Avatar> avatar;
  std::optional<HeadlessRenderer> renderer;
};

RenderState& SharedRenderState() {
  static RenderState* state = new RenderState();  // never destroyed: GL teardown at exit is unsafe
  return *state;
}

py::array Render(const py::object& pad_value, const py::object& peps_value, int width, int height,
                 double yaw, double pitch, double roll, const std::string& gain,
                 const std::string& pad_pep, const std::string& pep_fap) {
  if (!pad_value.is_none() && !peps_value.is_none())
    throw py::value_error("give 'pad' or 'peps', not both");
  if (width < 16 || width > 4096 || height < 16 || height > 4096)
    throw py::value_error(fmt::format("size must be 16..4096 pixels each, got {}x{}", width, height));
  for (auto [v, name] : {std::pair{yaw, "yaw"}, {pitch, "pitch"}, {roll, "roll"}})
    if (!std::isfinite(v) || std::abs(v) > 90)
      throw py::value_error(fmt::format("'{}' must be a finite angle in [-90, 90] degrees", name));
  auto models = LoadModels(pad_pep, pep_fap);
  Check(ApplyGain(gain, &models->pep_fap));
  Peps peps;
  if (!pad_value.is_none()) peps = PadToPeps(models->pad_pep, PadArgument(pad_value, "pad"));
  if (!peps_value.is_none()) peps = PepsArgument(peps_value);
  const Faps faps = AvatarFaps(models->pep_fap, peps);
  CameraOptions cam;
  cam.width = width;
  cam.height = height;
  cam.yaw_deg = yaw;
  cam.pitch_deg = pitch;
  cam.roll_deg = roll;
  cv::Mat bgr;
  {
    py::gil_scoped_release release;
    RenderState& state = SharedRenderState();
    std::lock_guard<std::mutex> lock(state.mutex);
    if (!state.renderer) {
      state.avatar = std::make_unique<Avatar>(Take(Avatar::Build()));
      state.renderer.emplace(Take(HeadlessRenderer::Create(*state.avatar)));
    }
    bgr = Take(state.renderer->Render(faps, Camera(cam)));
  }
  cv::Mat rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  py::array_t<uint8_t> out({rgb.rows, rgb.cols, 3});
  for (int y = 0; y < rgb.rows; ++y)
    std::memcpy(out.mutable_data(y, 0, 0), rgb.ptr(y), static_cast<size_t>(rgb.cols) * 3);
  return out;
}

}  // namespace
}  // namespace padface::python

PYBIND11_MODULE(_padface, m) {
  using namespace padface::python;
  m.doc() = "padface's C++ core: the frame pipeline, the forward model and the renderer";
  py::register_exception<PadfaceError>(m, "Error", PyExc_RuntimeError);

  py::class_<Analyzer>(m, "Analyzer", R"doc(
A face-to-PAD pipeline for frames you supply (a webcam loop, a decoded video).

Analyzer(neutral=None, prior="categories", temporal=True, stranger_model=None,
         neutral_noise_sd=..., neutral_noise_full_covariance=False,
         mixture_evidence=False, lips_from_image=False, drift=...,
         category_hold=..., category_tau=..., pad_pep=None, pep_fap=None)

The keywords are `padface analyze`'s flags: neutral is a neutral image path,
a list of them, or a profile from `padface calibrate`; without it the learned
stranger neutral.)doc")
      .def(py::init<const py::kwargs&>())
      .def("process", &Analyzer::Process, py::arg("frame"), py::arg("t"), py::arg("bgr") = false,
           R"doc(
Analyses one frame: frame is a uint8 array (H, W, 3), RGB (bgr=True for
OpenCV's order); t its time in seconds, increasing. Returns a dict: frame,
timestamp, ok, state ('lost' / 'tracking' / 'reacquired'), confidence,
landmarks ((68, 2) pixels or None), pose (yaw_deg, pitch_deg, roll_deg or
None), peps and pep_confidence ({code: value}, the 18 PEPs), pad and sigma
((P, A, D)), residual, nearest_word, neutral_mode.)doc")
      .def("reset", &Analyzer::Reset, "Forgets the track and the PAD state.");

  m.def("_analyze_video_columns", &AnalyzeVideoColumns, py::arg("path"));
  m.def("_analyze_to_csv", &AnalyzeToCsv, py::arg("path"), py::arg("csv_path"));
  m.def("expand_inputs", &padface::runtime::ExpandInputs, py::arg("inputs"),
        "Folders holding videos expand to those files (sorted), as `padface analyze` does; other "
        "inputs (files, image folders) stay as they are.");
  m.def("forward", &Forward, py::arg("pad"), py::arg("pad_pep") = "", py::arg("pep_fap") = "",
        R"doc(
PAD -> PEPs (Eq. 3) -> FAPs (Eq. 1). pad is (P, A, D) in [-1, 1]^3 or an
emotion word ('happy'). Returns (peps {code: value}, faps {1..68: value}).)doc");
  m.def("render", &Render, py::arg("pad") = py::none(), py::arg("peps") = py::none(),
        py::arg("width") = 640, py::arg("height") = 480, py::arg("yaw") = 0.0,
        py::arg("pitch") = 0.0, py::arg("roll") = 0.0, py::arg("gain") = "",
        py::arg("pad_pep") = "", py::arg("pep_fap") = "",
        R"doc(
Renders the avatar (headless OpenGL) with the expression of pad ((P, A, D) or
an emotion word) or of peps ({code: value}); neither: the resting face.
Returns a uint8 RGB array (height, width, 3). gain: as `padface render --gain`.)doc");
  m.attr("pep_codes") = [] {
    py::list codes;
    for (const padface::PepInfo& pi : padface::PepTable()) codes.append(std::string(pi.code));
    return codes;
  }();
}
