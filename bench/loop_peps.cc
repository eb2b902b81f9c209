// The closed loop of the avatar, PEP by PEP (issue 14, twelfth round; prints
// figures, not a test). For each held segment of the bundled PAD track
// (recordings/avatar_pad_track.csv, the segments of scripts/closed-loop.sh)
// it prints, per PEP:
//   E3      Eq. 3 at the drawn PAD (gain 1, clamped): what the inverse expects;
//   gain    the gain the avatar's profile applies to that PEP
//           (global x group x PEP, ExpressionGain::Of, after --gain);
//   drawn   gain x (E3(PAD) - E3(0)): the PEP the templates promise the tracker
//           reads against the avatar's neutral (the PAD 0 face, as the loop's
//           neutral clip), key FAPs and alphas only;
//   prim    the tracker's PEP measurement on the exact landmarks of the
//           avatar drawn without its secondaries and signatures (AvatarFaps
//           with secondary = false: rest, gain x Eq. 1): the FAP -> mesh scale,
//           which should give prim = drawn;
//   geom    the tracker's PEP measurement (MeasurePeps) on the avatar's exact
//           projected landmarks (every FAP it draws: rest, Eq. 1, secondaries,
//           signatures) against the PAD 0 face's: what the avatar draws, in the
//           tracker's units, without dlib;
//   dlib    dlib on the rendered frame (no encoder; tracked as video frames,
//           the face fed 8 times) against the rendered PAD 0 face (its frames
//           tracked the same way, the median shape): `--dlib` only;
//   track   the mean over the segment of the PEP columns of `analyze`'s CSV of
//           the recording (`--csv`; dlib on the mp4's frames, the neutral
//           clip given): what the loop reads.
// geom - drawn is the avatar drawing a PEP bigger or smaller than the
// template says (secondaries and the mesh), dlib - geom the tracker's
// reading of the drawn face, track - dlib the encoder and the video track.
// `--rows OUT.csv` writes one PEP row per segment and column (E3, drawn,
// geom, dlib, track, and track / gain: the avatar's expressiveness known to
// the reader, as a calibration), for `padface estimate` (scripts/loop-peps.sh), with the
// tracked segment's mean confidences on every row (so each row's PAD differs
// only by its PEP values) and neutral_mode 'given'.
// `--gains` prints each PEP's gain (code,gain; after --gain) and exits
// (scripts/closed-loop.sh divides the tracked PEPs by it).
// `--pep-track TRACK.csv OUT.csv [--fps F] [--limit]` writes the PAD track
// TRACK.csv (time,P,A,D keys) as a PEP trajectory with a row per frame at F
// fps (default 15): Eq. 3 of the PAD interpolated linearly between the keys
// (what `render --trajectory` of the PAD keys itself does since session 15;
// before, it interpolated Eq. 3's PEPs of the keys, PEP mixtures that no PAD
// of the line gives); --limit caps every PEP so that gain x PEP
// stays in [-1, 1] (an experiment). Render it with `padface render
// --trajectory OUT.csv --fps F`.
//   padface_loop_peps [--gain TEXT] [--size WxH] [--csv PAD_CSV] [--rows OUT] [--dlib] [--gains]
//   padface_loop_peps --pep-track TRACK.csv OUT.csv [--fps F] [--limit] [--gain TEXT]
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "padface/core/model_files.h"
#include "padface/synth/avatar.h"
#include "padface/synth/camera.h"
#include "padface/synth/forward.h"
#include "padface/synth/renderer.h"
#include "padface/tracking/face_analyzer.h"
#include "padface/tracking/pep_measure.h"

using namespace padface;
using namespace padface::tracking;

namespace {

struct Segment {
  const char* name;
  double t0, t1;
  Pad pad;
};
// scripts/closed-loop.sh's segments (the holds of the track's key poses).
const Segment kSegments[] = {
    {"neutral", 0.0, 1.0, {0.00, 0.00, 0.00}},  {"happy", 2.0, 3.0, {0.55, 0.24, 0.28}},
    {"angry", 4.0, 5.0, {-0.40, 0.22, 0.12}},   {"surprise", 6.0, 7.0, {0.34, 0.34, 0.04}},
    {"sad", 7.9, 8.1, {-0.18, 0.03, -0.14}},
};
constexpr int kSegmentCount = sizeof(kSegments) / sizeof(kSegments[0]);

[[noreturn]] void Die(const std::string& m) {
  std::fprintf(stderr, "padface_loop_peps: %s\n", m.c_str());
  std::exit(1);
}

std::vector<std::string> SplitCsv(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  std::string item;
  while (std::getline(ss, item, ',')) out.push_back(item);
  return out;
}

// Segment means of the PEP and confidence columns of an analyze CSV.
struct Tracked {
  Peps value, confidence;
  int frames = 0;
};
std::vector<Tracked> ReadTracked(const std::string& path) {
  std::ifstream in(path);
  if (!in) Die("cannot read " + path);
  std::string line;
  if (!std::getline(in, line)) Die(path + ": empty");
  std::map<std::string, int> col;
  const auto head = SplitCsv(line);
  for (size_t i = 0; i < head.size(); ++i) col[head[i]] = static_cast<int>(i);
  if (!col.count("timestamp")) Die(path + ": no timestamp column");
  std::vector<Tracked> seg(kSegmentCount);
  while (std::getline(in, line)) {
    const auto f = SplitCsv(line);
    if (f.size() != head.size()) continue;
    const double t = std::atof(f[col["timestamp"]].c_str());
    for (int s = 0; s < kSegmentCount; ++s) {
      if (t < kSegments[s].t0 - 1e-6 || t > kSegments[s].t1 + 1e-6) continue;
      bool ok = true;
      for (int k = 0; k < kPepCount; ++k) {
        const std::string code(Info(PepAt(k)).code);
        if (!col.count(code) || f[col[code]].empty()) ok = false;
      }
      if (!ok) continue;
      for (int k = 0; k < kPepCount; ++k) {
        const std::string code(Info(PepAt(k)).code);
        seg[s].value[PepAt(k)] += std::atof(f[col[code]].c_str());
        seg[s].confidence[PepAt(k)] +=
            col.count("conf_" + code) ? std::atof(f[col["conf_" + code]].c_str()) : 1.0;
      }
      ++seg[s].frames;
    }
  }
  for (Tracked& s : seg)
    for (int k = 0; k < kPepCount && s.frames; ++k) {
      s.value[PepAt(k)] /= s.frames;
      s.confidence[PepAt(k)] /= s.frames;
    }
  return seg;
}

// dlib on a rendered face, as video frames (the image fed `repeats` times:
// the box of the previous landmarks, as every frame of a clip after its first).
FrameAnalysis TrackAsVideo(FaceAnalyzer* an, const cv::Mat& img, int repeats) {
  static int frame = 0;  // frame indices must increase across calls
  FrameAnalysis a;
  for (int i = 0; i < repeats; ++i, ++frame) a = an->Analyze(img, frame, frame / 15.0, false);
  return a;
}

}  // namespace

int main(int argc, char** argv) {
  std::string gain_text, csv, rows_path;
  int w = 480, h = 360;
  bool with_dlib = false, gains_only = false, limit = false;
  std::string pep_track_in, pep_track_out;
  double fps = 15;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--size") && i + 1 < argc) {
      if (std::sscanf(argv[++i], "%dx%d", &w, &h) != 2) Die("--size: expected WxH");
    } else if (!std::strcmp(argv[i], "--gain") && i + 1 < argc) {
      gain_text = argv[++i];
    } else if (!std::strcmp(argv[i], "--csv") && i + 1 < argc) {
      csv = argv[++i];
    } else if (!std::strcmp(argv[i], "--rows") && i + 1 < argc) {
      rows_path = argv[++i];
    } else if (!std::strcmp(argv[i], "--dlib")) {
      with_dlib = true;
    } else if (!std::strcmp(argv[i], "--gains")) {
      gains_only = true;
    } else if (!std::strcmp(argv[i], "--pep-track") && i + 2 < argc) {
      pep_track_in = argv[++i];
      pep_track_out = argv[++i];
    } else if (!std::strcmp(argv[i], "--fps") && i + 1 < argc) {
      fps = std::atof(argv[++i]);
      if (!(fps > 0)) Die("--fps: expected a positive number");
    } else if (!std::strcmp(argv[i], "--limit")) {
      limit = true;
    } else {
      std::fprintf(stderr, "usage: %s [--gain TEXT] [--size WxH] [--csv PAD_CSV] [--rows OUT] [--dlib] [--gains]\n       %s --pep-track TRACK.csv OUT.csv [--fps F] [--limit] [--gain TEXT]\n",
                   argv[0], argv[0]);
      return 2;
    }
  }
  PepFapTemplates templates = DefaultPepFapTemplates();
  if (Status s = synth::ApplyGain(gain_text, &templates); !s) Die(s.error().message);
  const synth::ExpressionGain gain = synth::GainOf(templates);
  const PadPepModel& model = DefaultPadPepModel();
  if (!pep_track_in.empty()) {
    std::ifstream in(pep_track_in);
    if (!in) Die("cannot read " + pep_track_in);
    std::string line;
    std::getline(in, line);
    if (line != "time,P,A,D") Die(pep_track_in + ": expected the header time,P,A,D");
    std::vector<double> t;
    std::vector<Pad> keys;
    while (std::getline(in, line)) {
      const auto f = SplitCsv(line);
      if (f.size() != 4) Die(pep_track_in + ": expected 4 columns in '" + line + "'");
      t.push_back(std::atof(f[0].c_str()));
      keys.push_back(Pad{std::atof(f[1].c_str()), std::atof(f[2].c_str()), std::atof(f[3].c_str())});
      if (t.size() > 1 && !(t.back() > t[t.size() - 2])) Die(pep_track_in + ": time must increase");
    }
    if (t.empty()) Die(pep_track_in + ": no keys");
    std::ofstream out(pep_track_out);
    if (!out) Die("cannot write " + pep_track_out);
    out << "time";
    for (int k = 0; k < kPepCount; ++k) out << "," << Info(PepAt(k)).code;
    out << "\n";
    size_t seg = 0;
    const int frames = static_cast<int>(std::floor((t.back() - t.front()) * fps)) + 1;
    for (int i = 0; i < frames; ++i) {
      const double now = t.front() + i / fps;
      while (seg + 1 < t.size() && t[seg + 1] < now) ++seg;
      Pad pad = keys[seg];
      if (seg + 1 < t.size()) {
        const double a = std::clamp((now - t[seg]) / (t[seg + 1] - t[seg]), 0.0, 1.0);
        for (int c = 0; c < 3; ++c) (c == 0 ? pad.p : c == 1 ? pad.a : pad.d) = (1 - a) * keys[seg][c] + a * keys[seg + 1][c];
      }
      const Peps peps = synth::PadToPeps(model, pad);
      char buf[32];
      std::snprintf(buf, sizeof buf, "%.6f", now);
      out << buf;
      for (int k = 0; k < kPepCount; ++k) {
        double v = peps[PepAt(k)];
        const double g = gain.Of(PepAt(k));
        if (limit && g > 0) v = std::clamp(g * v, -1.0, 1.0) / g;
        std::snprintf(buf, sizeof buf, ",%.6f", v);
        out << buf;
      }
      out << "\n";
    }
    std::printf("wrote %s (%d frames at %g fps%s)\n", pep_track_out.c_str(), frames, fps, limit ? ", limited" : "");
    return 0;
  }
  if (gains_only) {
    std::printf("pep,gain\n");
    for (int k = 0; k < kPepCount; ++k) std::printf("%s,%.6g\n", std::string(Info(PepAt(k)).code).c_str(), gain.Of(PepAt(k)));
    return 0;
  }

  auto avatar = synth::Avatar::Build();
  if (!avatar) Die("avatar: " + avatar.error().message);
  synth::CameraOptions co;
  co.width = w;
  co.height = h;
  const synth::Camera camera(co);
  const Peps e3_zero = synth::PadToPeps(model, Pad{0, 0, 0});
  const Faps neutral_faps = synth::AvatarFaps(templates, e3_zero);
  auto neutral = NeutralFaceFromPixels(synth::ProjectLandmarks(*avatar, neutral_faps, camera));
  if (!neutral) Die("neutral: " + neutral.error().message);

  std::optional<synth::HeadlessRenderer> renderer;
  std::optional<FaceAnalyzer> dlib_an;
  Landmarks68 dlib_neutral_hf{};
  const Landmarks68 proj_neutral_hf = ToHeadFrame(synth::ProjectLandmarks(*avatar, neutral_faps, camera));
  if (with_dlib) {
    auto hr = synth::HeadlessRenderer::Create(*avatar);
    if (!hr) Die("renderer: " + hr.error().message);
    renderer.emplace(std::move(*hr));
    auto img = renderer->Render(neutral_faps, camera);
    if (!img) Die("render: " + img.error().message);
    auto probe = FaceAnalyzer::Create({}, templates, NeutralEstimator::Given(*neutral));
    if (!probe) Die("analyzer: " + probe.error().message);
    auto face = probe->NeutralFromClip(std::vector<cv::Mat>(8, *img), "the rendered PAD 0 face");
    if (!face) Die(face.error().message);
    dlib_neutral_hf = face->landmarks_hf;
    auto an = FaceAnalyzer::Create({}, templates, NeutralEstimator::Given(*face));
    if (!an) Die("analyzer: " + an.error().message);
    dlib_an.emplace(std::move(*an));
  }
  std::vector<Tracked> tracked;
  if (!csv.empty()) tracked = ReadTracked(csv);

  std::ofstream rows;
  if (!rows_path.empty()) {
    rows.open(rows_path);
    if (!rows) Die("cannot write " + rows_path);
    rows << "frame";
    for (int k = 0; k < kPepCount; ++k) rows << "," << Info(PepAt(k)).code;
    for (int k = 0; k < kPepCount; ++k) rows << ",conf_" << Info(PepAt(k)).code;
    rows << ",neutral_mode\n";
  }
  std::printf("gain profile: %s (global %.2f)\n", gain_text.empty() ? "the template file's" : gain_text.c_str(),
              gain.global);
  for (int s = 0; s < kSegmentCount; ++s) {
    const Segment& seg = kSegments[s];
    const Peps e3 = synth::PadToPeps(model, seg.pad);
    Peps drawn;
    for (int k = 0; k < kPepCount; ++k) drawn[PepAt(k)] = gain.Of(PepAt(k)) * (e3[PepAt(k)] - e3_zero[PepAt(k)]);
    const Faps faps = synth::AvatarFaps(templates, e3);
    const PepMeasurement geom = MeasurePeps(synth::ProjectLandmarks(*avatar, faps, camera), *neutral, templates);
    const Faps prim_faps = synth::AvatarFaps(templates, e3, gain, false);
    const Faps prim_neutral = synth::AvatarFaps(templates, e3_zero, gain, false);
    auto prim_n = NeutralFaceFromPixels(synth::ProjectLandmarks(*avatar, prim_neutral, camera));
    if (!prim_n) Die("neutral: " + prim_n.error().message);
    const PepMeasurement prim = MeasurePeps(synth::ProjectLandmarks(*avatar, prim_faps, camera), *prim_n, templates);
    Peps dlib;
    bool has_dlib = false;
    std::string landmark_lines;
    if (with_dlib) {
      auto img = renderer->Render(faps, camera);
      if (!img) Die("render: " + img.error().message);
      const FrameAnalysis a = TrackAsVideo(&*dlib_an, *img, 8);
      has_dlib = a.has_peps && a.track.landmarks_px;
      if (has_dlib) {
        dlib = a.peps.value;
        // Where dlib moves the points against where the avatar moves them
        // (head frame, % of the eye distance, each against its own neutral):
        // y up, x toward the subject's left.
        const Landmarks68 d = ToHeadFrame(*a.track.landmarks_px);
        const Landmarks68 p = ToHeadFrame(synth::ProjectLandmarks(*avatar, faps, camera));
        struct Probe { const char* name; std::vector<int> idx; int axis; };
        const Probe probes[] = {{"upper lid R y", {37, 38}, 1}, {"lower lid R y", {40, 41}, 1},
                                {"upper lid L y", {43, 44}, 1}, {"lower lid L y", {46, 47}, 1},
                                {"inner brows y", {21, 22}, 1}, {"corner R x", {48}, 0},
                                {"corner L x", {54}, 0},       {"corners y", {48, 54}, 1},
                                {"inner lips gap", {62}, 1},  {"chin y", {8}, 1}};
        std::string line = "  landmarks moved (drawn / dlib, % eye distance):";
        for (const Probe& pr : probes) {
          double md = 0, mp = 0;
          for (int i : pr.idx) {
            const double sd = (pr.axis ? d[i].y - dlib_neutral_hf[i].y : d[i].x - dlib_neutral_hf[i].x);
            const double sp = (pr.axis ? p[i].y - proj_neutral_hf[i].y : p[i].x - proj_neutral_hf[i].x);
            md += sd / pr.idx.size();
            mp += sp / pr.idx.size();
          }
          if (pr.idx[0] == 62) {  // the inner lip gap: 62 minus 66
            md = (d[62].y - d[66].y) - (dlib_neutral_hf[62].y - dlib_neutral_hf[66].y);
            mp = (p[62].y - p[66].y) - (proj_neutral_hf[62].y - proj_neutral_hf[66].y);
          }
          char buf[96];
          std::snprintf(buf, sizeof buf, "%s %s %+.1f / %+.1f", &", "[line.back() == ':' ? 2 : 0], pr.name,
                        100 * mp, 100 * md);
          line += (line.back() == ':' ? " " : "") + std::string(buf);
        }
        landmark_lines = line;
      }
    }
    const bool has_track = !tracked.empty() && tracked[s].frames > 0;
    std::printf("\n%s (P %+.2f A %+.2f D %+.2f)%s\n", seg.name, seg.pad.p, seg.pad.a, seg.pad.d,
                has_track ? (" tracked over " + std::to_string(tracked[s].frames) + " frames").c_str() : "");
    std::printf("  PEP     E3   gain  drawn   prim   geom%s%s  geom-drawn%s\n", with_dlib ? "   dlib" : "",
                has_track ? "  track" : "", has_track ? "  track-geom" : "");
    for (int k = 0; k < kPepCount; ++k) {
      const PepId id = PepAt(k);
      std::printf("  %-4s %+6.2f %5.2f %+6.2f %+6.2f %+6.2f", std::string(Info(id).code).c_str(), e3[id],
                  gain.Of(id), drawn[id], prim.raw[id], geom.raw[id]);
      if (with_dlib) has_dlib ? std::printf(" %+6.2f", dlib[id]) : std::printf("     --");
      if (has_track) std::printf(" %+6.2f", tracked[s].value[id]);
      std::printf("  %+10.2f", geom.raw[id] - drawn[id]);
      if (has_track) std::printf("  %+10.2f", tracked[s].value[id] - geom.raw[id]);
      std::printf("\n");
    }
    if (!landmark_lines.empty()) std::printf("%s\n", landmark_lines.c_str());
    if (!rows) continue;
    // Rows: frame = 10 * segment + column (0 E3, 1 drawn, 2 geom, 3 dlib,
    // 4 track, 5 track / gain: the tracked PEPs with the avatar's known
    // expressiveness divided out, as a calibration of the reader would).
    auto row = [&](int column, const Peps& p) {
      rows << 10 * s + column;
      for (int k = 0; k < kPepCount; ++k) rows << "," << std::max(-1.0, std::min(1.0, p[PepAt(k)]));
      for (int k = 0; k < kPepCount; ++k) rows << "," << (has_track ? tracked[s].confidence[PepAt(k)] : 1.0);
      rows << ",given\n";
    };
    row(0, e3);
    row(1, drawn);
    row(2, geom.raw);
    if (has_dlib) row(3, dlib);
    if (has_track) {
      row(4, tracked[s].value);
      Peps calibrated;
      for (int k = 0; k < kPepCount; ++k) calibrated[PepAt(k)] = tracked[s].value[PepAt(k)] / gain.Of(PepAt(k));
      row(5, calibrated);
    }
  }
  return 0;
}
