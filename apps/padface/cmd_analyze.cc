// padface analyze INPUT... [-o DIR]: video files or images -> tracking ->
// PEPs -> PAD (the Ceres inverse with its temporal prior), one CSV per input
// (and JSON Lines with --jsonl). Several inputs run in parallel.
#include <unistd.h>

#include <atomic>
#include <csignal>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <fmt/core.h>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "model_options.h"
#include "neutral_images.h"
#include "padface/capture/frame_source.h"
#include "padface/inverse/estimator.h"
#include "padface/tracking/face_analyzer.h"

namespace padface::app {
namespace {

std::atomic<bool> g_interrupted{false};
void OnSignal(int) { g_interrupted = true; }

struct AnalyzeOptions {
  std::vector<std::string> inputs;
  std::string output_dir = ".";
  std::vector<std::string> neutral;
  bool jsonl = false;
  bool no_temporal = false;
  double drift = PadFilterOptions().drift_sd_per_sqrt_s;
  int jobs = 0;
  ModelPaths models;
};

std::string Header() {
  std::string h = "frame,timestamp,state,confidence,yaw_deg,pitch_deg,roll_deg";
  for (const PepInfo& p : PepTable()) h += "," + std::string(p.code);
  for (const PepInfo& p : PepTable()) h += ",conf_" + std::string(p.code);
  return h + ",P,A,D,sigma_P,sigma_A,sigma_D,residual,nearest_word,neutral_mode\n";
}

struct FileSummary {
  std::string input, csv;
  int frames = 0, tracked = 0;
  Pad mean{};
  std::string error;
  bool interrupted = false;
};

FileSummary AnalyzeOne(const AnalyzeOptions& o, const std::string& input,
                       const PepFapTemplates& templates, const PadPepModel& model,
                       std::mutex* log) {
  FileSummary s;
  s.input = input;
  const std::string stem = std::filesystem::path(input).stem().string();
  s.csv = (std::filesystem::path(o.output_dir) / (stem + ".pad.csv")).string();
  auto source = OpenFrameSource(input);
  if (!source) {
    s.error = source.error().message;
    return s;
  }
  const SourceInfo info = (*source)->info();
  AnalyzerOptions ao;
  auto analyzer = FaceAnalyzer::Create(ao, templates, NeutralEstimator::Stranger(DefaultNeutralFacePrior(), ao.stranger));
  if (!analyzer) {
    s.error = analyzer.error().message;
    return s;
  }
  if (!o.neutral.empty()) {
    if (Status st = UseNeutralImages(*analyzer, o.neutral); !st) {
      s.error = st.error().message;
      return s;
    }
  }
  auto estimator = PadEstimator::Create(model, {});
  if (!estimator) {
    s.error = estimator.error().message;
    return s;
  }
  PadFilterOptions fo;
  fo.temporal = !o.no_temporal && !info.is_still;
  fo.drift_sd_per_sqrt_s = o.drift;
  auto filter = PadFilter::Create(*estimator, fo);
  if (!filter) {
    s.error = filter.error().message;
    return s;
  }
  // Rows are flushed as they go, so an interruption keeps what was computed.
  std::ofstream csv(s.csv, std::ios::out | std::ios::trunc);
  std::ofstream jsonl;
  if (!csv) {
    s.error = s.csv + ": cannot open for writing";
    return s;
  }
  if (o.jsonl) jsonl.open((std::filesystem::path(o.output_dir) / (stem + ".pad.jsonl")).string());
  csv << Header();
  const double deg = 180.0 / M_PI;
  double last_t = -1e300;
  int next_report = 10;
  while (!g_interrupted) {
    auto next = (*source)->Next();
    if (!next) {
      s.error = next.error().message;
      break;
    }
    if (!next->has_value()) break;
    const Frame& f = **next;
    const FrameAnalysis a = analyzer->Analyze(f.image_bgr, f.index, f.timestamp_s, info.is_still);
    // Stills of a folder carry increasing nominal timestamps; guard anyway.
    const double t = std::max(f.timestamp_s, last_t + 1e-6);
    last_t = t;
    const bool ok = a.has_peps && a.track.landmarks_px.has_value();
    auto est = filter->Update(t, a.peps, ok);
    if (!est) {
      s.error = est.error().message;
      break;
    }
    ++s.frames;
    std::string row = fmt::format("{},{:.6f},{},{:.4f}", f.index, f.timestamp_s,
                                  TrackStateName(a.track.state), a.track.confidence);
    if (a.pose) {
      row += fmt::format(",{:.2f},{:.2f},{:.2f}", a.pose->yaw_rad * deg, a.pose->pitch_rad * deg,
                         a.pose->roll_rad * deg);
    } else {
      row += ",,,";
    }
    for (const PepInfo& p : PepTable()) row += fmt::format(",{:.5f}", a.peps.value[p.id]);
    for (const PepInfo& p : PepTable()) row += fmt::format(",{:.4f}", a.peps.confidence[p.id]);
    const PadEstimate& e = *est;
    row += fmt::format(",{:.5f},{:.5f},{:.5f},{:.5f},{:.5f},{:.5f},{},{},{}\n", e.pad.p, e.pad.a,
                       e.pad.d, e.sigma.p, e.sigma.a, e.sigma.d,
                       std::isnan(e.residual_rms) ? std::string() : fmt::format("{:.4f}", e.residual_rms),
                       e.nearest_word, NeutralModeName(a.neutral_mode));
    csv << row;
    if (jsonl.is_open()) {
      nlohmann::ordered_json j;
      j["frame"] = f.index;
      j["timestamp"] = f.timestamp_s;
      j["state"] = TrackStateName(a.track.state);
      j["confidence"] = a.track.confidence;
      nlohmann::ordered_json peps = nlohmann::ordered_json::object();
      for (const PepInfo& p : PepTable()) peps[std::string(p.code)] = a.peps.value[p.id];
      j["peps"] = peps;
      j["pad"] = {e.pad.p, e.pad.a, e.pad.d};
      j["sigma"] = {e.sigma.p, e.sigma.a, e.sigma.d};
      j["nearest_word"] = std::string(e.nearest_word);
      jsonl << j.dump() << "\n";
    }
    if (s.frames % 25 == 0) {
      csv.flush();
      if (jsonl.is_open()) jsonl.flush();
    }
    if (ok) {
      ++s.tracked;
      for (int d = 0; d < 3; ++d) s.mean[d] += e.pad[d];
    }
    if (info.frame_count > 0 && s.frames * 100 >= next_report * info.frame_count) {
      std::lock_guard<std::mutex> lock(*log);
      std::cerr << fmt::format("padface analyze: {}: {}%\n", input, next_report);
      next_report += 10 * ((s.frames * 100 / info.frame_count - next_report) / 10 + 1);
    }
  }
  s.interrupted = g_interrupted;
  csv.close();
  if (jsonl.is_open()) jsonl.close();
  if (s.tracked > 0) {
    for (int d = 0; d < 3; ++d) s.mean[d] /= s.tracked;
  }
  return s;
}

int RunAnalyze(const AnalyzeOptions& o) {
  auto templates = LoadPepFap(o.models);
  auto model = LoadPadPep(o.models);
  if (!templates || !model) {
    std::cerr << "padface analyze: " << (templates ? model.error() : templates.error()).message << "\n";
    return kExitFailure;
  }
  std::error_code ec;
  std::filesystem::create_directories(o.output_dir, ec);
  if (ec) {
    std::cerr << "padface analyze: " << o.output_dir << ": " << ec.message() << "\n";
    return kExitFailure;
  }
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  const int jobs = o.jobs > 0 ? o.jobs
                              : std::max(1, std::min<int>(static_cast<int>(o.inputs.size()),
                                                          static_cast<int>(std::thread::hardware_concurrency())));
  std::vector<FileSummary> results(o.inputs.size());
  std::atomic<size_t> next{0};
  std::mutex log;
  std::vector<std::thread> pool;
  for (int j = 0; j < jobs; ++j) {
    pool.emplace_back([&] {
      for (size_t i = next++; i < o.inputs.size(); i = next++) {
        results[i] = AnalyzeOne(o, o.inputs[i], *templates, *model, &log);
        std::lock_guard<std::mutex> lock(log);
        const FileSummary& r = results[i];
        if (!r.error.empty()) {
          std::cerr << "padface analyze: " << r.input << ": " << r.error << "\n";
        } else {
          std::cerr << fmt::format("padface analyze: {}: done, {} frames, face in {}\n", r.input,
                                   r.frames, r.tracked);
        }
      }
    });
  }
  for (std::thread& t : pool) t.join();
  int failed = 0;
  fmt::print("{:<40} {:>7} {:>7} {:>7} {:>7} {:>7}  {}\n", "input", "frames", "tracked", "P", "A",
             "D", "csv");
  for (const FileSummary& r : results) {
    if (!r.error.empty()) ++failed;
    fmt::print("{:<40} {:>7} {:>7} {:7.3f} {:7.3f} {:7.3f}  {}{}\n",
               std::filesystem::path(r.input).filename().string(), r.frames, r.tracked, r.mean.p,
               r.mean.a, r.mean.d, r.frames > 0 ? r.csv : "-",
               r.error.empty() ? "" : "  (error: " + r.error + ")");
  }
  if (g_interrupted) {
    std::cerr << "padface analyze: interrupted; the rows computed so far are in the CSVs\n";
    return kExitFailure;
  }
  return failed ? kExitFailure : kExitOk;
}

}  // namespace

void AddAnalyzeCommand(CLI::App& app, int* rc) {
  auto o = std::make_shared<AnalyzeOptions>();
  CLI::App* sub = app.add_subcommand(
      "analyze", "PAD with sigmas per frame from video files or images: one CSV per input");
  sub->add_option("inputs", o->inputs, "video files, images or image folders")->required();
  sub->add_option("-o,--output-dir", o->output_dir, "folder for <input>.pad.csv")->capture_default_str();
  sub->add_option("--neutral", o->neutral, "neutral image(s) of the person (else the stranger default)");
  sub->add_flag("--jsonl", o->jsonl, "also write <input>.pad.jsonl (JSON Lines)");
  sub->add_flag("--no-temporal", o->no_temporal, "per-frame PAD, no temporal prior");
  sub->add_option("--drift", o->drift, "temporal prior: PAD drift per sqrt(second)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  sub->add_option("-j,--jobs", o->jobs, "inputs analysed in parallel (default: cores)");
  AddModelOptions(sub, &o->models);
  sub->callback([o, rc] { *rc = RunAnalyze(*o); });
}

}  // namespace padface::app
