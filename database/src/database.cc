#include "padface/database/database.h"

#include "padface/tracking/stranger_model.h"

#include <fmt/core.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <opencv2/imgproc.hpp>
#include <set>
#include <sstream>

#include "padface/capture/frame_source.h"
#include "padface/core/csv.h"
#include "padface/core/questionnaire.h"
#include "padface/core/text.h"

namespace padface::database {
using tracking::NeutralHypothesis;
using tracking::StrangerNeutralModel;
using tracking::FaceObservation;
using tracking::FaceTracker;
using tracking::HeadPose;
using tracking::LipsApart;
using tracking::MakeNeutralFace;
using tracking::MeasurePeps;
using tracking::NeutralFace;
using tracking::ObserveStill;
using tracking::PepMeasureExtras;
using tracking::PupilPair;
using tracking::ViewPitch;
using tracking::ViewYaw;
using inverse::CanonicalCategory;
using inverse::GradedPadLabels;
using inverse::LabelItem;
using inverse::kRatedEmotionNames;
using inverse::kRatedEmotions;
using capture::ReadImageBgr;

namespace fs = std::filesystem;

bool IsNeutralExpression(const std::string& expression) {
  auto c = CanonicalCategory(expression);
  return c.ok() && *c == "NEU";
}

namespace {

// Reads the optional rating columns of row r; nullopt when absent or empty.
Expected<std::optional<std::array<double, kRatedEmotions>>> Ratings(const CsvTable& t, size_t r) {
  std::array<double, kRatedEmotions> out{};
  int present = 0;
  for (int k = 0; k < kRatedEmotions; ++k) {
    auto c = t.Column(kRatedEmotionNames[k]);
    if (!c || t.At(r, *c).empty()) continue;
    auto v = ParseDouble(t.At(r, *c));
    if (!v)
      return Error{t.origin() + ":" + std::to_string(t.LineOf(r)) + ": " + kRatedEmotionNames[k] +
                   ": " + v.error().message};
    out[k] = *v;
    ++present;
  }
  if (present == 0) return std::optional<std::array<double, kRatedEmotions>>();
  if (present != kRatedEmotions) {
    return Error{t.origin() + ":" + std::to_string(t.LineOf(r)) +
                 ": give all six ratings (HAP SAD SUR ANG DIS FEA) or none"};
  }
  return std::optional<std::array<double, kRatedEmotions>>(out);
}

Expected<std::optional<Pad>> PadColumns(const CsvTable& t, size_t r) {
  auto cp = t.Column("P"), ca = t.Column("A"), cd = t.Column("D");
  if (!cp || !ca || !cd || t.At(r, *cp).empty()) return std::optional<Pad>();
  Pad pad;
  const size_t cols[3] = {*cp, *ca, *cd};
  for (int k = 0; k < 3; ++k) {
    auto v = ParseDouble(t.At(r, cols[k]));
    if (!v) return Error{t.origin() + ":" + std::to_string(t.LineOf(r)) + ": " + v.error().message};
    pad[k] = *v;
  }
  if (!pad.InUnitBox()) {
    return Error{t.origin() + ":" + std::to_string(t.LineOf(r)) + ": PAD must lie in [-1, 1]^3"};
  }
  return std::optional<Pad>(pad);
}

}  // namespace

Expected<std::vector<DbEntry>> ReadJaffeEntries(const std::string& dir) {
  fs::path root(dir);
  if (fs::exists(root / "images") && fs::is_directory(root / "images")) {
    // the JAFFE folder itself
  } else if (fs::exists(root.parent_path() / "jaffe_labels_with_ratings60.csv")) {
    root = root.parent_path();
  }
  const fs::path csv = root / "jaffe_labels_with_ratings60.csv";
  if (!fs::exists(csv)) {
    return Error{dir +
                 ": not a JAFFE folder (no jaffe_labels_with_ratings60.csv in it or beside it)"};
  }
  auto t = CsvTable::Load(csv.string());
  if (!t) return t.error();
  for (const char* col : {"file", "subject", "expression"}) {
    if (!t->Column(col)) return Error{csv.string() + ": missing column " + col};
  }
  std::vector<DbEntry> out;
  for (size_t r = 0; r < t->rows(); ++r) {
    DbEntry e;
    e.name = t->At(r, *t->Column("file"));
    e.path = (root / "images" / e.name).string();
    e.subject = t->At(r, *t->Column("subject"));
    e.expression = t->At(r, *t->Column("expression"));
    auto ratings = Ratings(*t, r);
    if (!ratings) return ratings.error();
    e.ratings = *ratings;
    out.push_back(std::move(e));
  }
  return out;
}

Expected<std::vector<DbEntry>> ReadListEntries(const std::string& list_csv) {
  auto t = CsvTable::Load(list_csv);
  if (!t) return t.error();
  for (const char* col : {"image", "subject", "expression"}) {
    if (!t->Column(col)) return Error{list_csv + ": missing column " + col};
  }
  const fs::path base = fs::path(list_csv).parent_path();
  std::vector<DbEntry> out;
  for (size_t r = 0; r < t->rows(); ++r) {
    DbEntry e;
    const fs::path p(t->At(r, *t->Column("image")));
    e.path = p.is_absolute() ? p.string() : (base / p).string();
    e.name = p.filename().string();
    e.subject = t->At(r, *t->Column("subject"));
    e.expression = t->At(r, *t->Column("expression"));
    const std::string where = list_csv + ":" + std::to_string(t->LineOf(r));
    e.origin = where;
    if (e.subject.empty()) return Error{where + ": empty subject"};
    if (auto c = CanonicalCategory(e.expression); !c)
      return Error{where + ": " + c.error().message};
    auto ratings = Ratings(*t, r);
    if (!ratings) return ratings.error();
    e.ratings = *ratings;
    auto pad = PadColumns(*t, r);
    if (!pad) return pad.error();
    e.pad = *pad;
    out.push_back(std::move(e));
  }
  if (out.empty()) return Error{list_csv + ": no images listed"};
  return out;
}

Status ApplyPadLabels(const std::string& labels_csv, std::vector<DbEntry>* entries) {
  auto t = CsvTable::Load(labels_csv);
  if (!t) return t.error();
  auto ci = t->Column("image");
  if (!ci) return Error{labels_csv + ": missing column image"};
  std::map<std::string, DbEntry*> by_name;
  for (DbEntry& e : *entries) by_name[e.name] = &e;
  const bool questionnaire = t->Column("q1").has_value();
  for (size_t r = 0; r < t->rows(); ++r) {
    const std::string where = labels_csv + ":" + std::to_string(t->LineOf(r));
    const std::string name = fs::path(t->At(r, *ci)).filename().string();
    auto it = by_name.find(name);
    if (it == by_name.end()) return Error{where + ": image " + name + " is not in the collection"};
    if (questionnaire) {
      std::string answers;
      for (int q = 1; q <= kQuestionnaireItems; ++q) {
        auto c = t->Column("q" + std::to_string(q));
        if (!c) return Error{labels_csv + ": missing column q" + std::to_string(q)};
        answers += (q > 1 ? "," : "") + t->At(r, *c);
      }
      auto pad = ScoreQuestionnaireText(answers);
      if (!pad) return Error{where + ": " + pad.error().message};
      it->second->pad = *pad;
    } else {
      auto pad = PadColumns(*t, r);
      if (!pad) return pad.error();
      if (!*pad) return Error{where + ": needs P, A, D or q1..q12"};
      it->second->pad = **pad;
    }
  }
  return Status::Ok();
}

namespace {

struct Observed {
  Landmarks68 landmarks_px;
  std::optional<PupilPair> pupils_px;
  std::optional<HeadPose> pose;
  double confidence = 0;
  Landmarks68 landmarks_hf;
  std::optional<PupilPair> pupils_hf;
  std::optional<LipsApart> lips_apart;
};

}  // namespace

Expected<DbBuildResult> BuildDatabase(const std::vector<DbEntry>& entries,
                                      const PepFapTemplates& templates,
                                      const DbBuildOptions& options,
                                      const std::function<void(size_t, size_t)>& progress) {
  // 1. Labels, from the ratings and categories alone.
  std::vector<LabelItem> items;
  for (const DbEntry& e : entries) items.push_back({e.expression, e.ratings});
  auto labels = GradedPadLabels(items, options.labels);
  if (!labels) return labels.error();

  auto tracker = FaceTracker::Create(options.tracker);
  if (!tracker) return tracker.error();

  // 2. Landmarks of every image, as a still.
  DbBuildResult result;
  std::vector<std::optional<Observed>> seen(entries.size());
  // The lips' opening measured only where the PEPs use it.
  tracking::FaceObservationOptions observation = options.observation;
  observation.measure_lips = options.measure.lips_from_image;
  for (size_t i = 0; i < entries.size(); ++i) {
    const DbEntry& e = entries[i];
    auto image = ReadImageBgr(e.path);
    if (!image) {
      result.rejected.push_back(e.name + ": " + image.error().message +
                                (e.origin.empty() ? "" : " (listed at " + e.origin + ")"));
    } else {
      const FaceObservation face = ObserveStill(*tracker, *image, observation);
      if (!face.has_face()) {
        result.rejected.push_back(e.name + ": no face found" +
                                  (e.origin.empty() ? "" : " (listed at " + e.origin + ")"));
      } else {
        Observed o;
        o.landmarks_px = *face.track.landmarks_px;
        o.confidence = face.track.confidence;
        o.pose = face.pose;
        o.landmarks_hf = face.landmarks_hf;
        o.pupils_px = face.pupils_px;
        o.pupils_hf = face.pupils_hf;
        o.lips_apart = face.lips_apart;
        seen[i] = o;
      }
    }
    if (progress) progress(i + 1, entries.size());
  }

  // 3. Per subject, the neutral images with a face.
  std::map<std::string, std::vector<size_t>> neutrals;
  for (size_t i = 0; i < entries.size(); ++i) {
    if (seen[i] && IsNeutralExpression(entries[i].expression))
      neutrals[entries[i].subject].push_back(i);
  }
  auto neutral_for = [&](size_t i) -> Expected<NeutralFace> {
    std::vector<Landmarks68> shapes;
    std::vector<PupilPair> pupils;
    std::vector<HeadPose> poses;
    for (size_t j : neutrals[entries[i].subject]) {
      if (options.leave_one_out_neutral && j == i && neutrals[entries[i].subject].size() > 1)
        continue;
      shapes.push_back(seen[j]->landmarks_hf);
      if (seen[j]->pupils_hf) pupils.push_back(*seen[j]->pupils_hf);
      if (seen[j]->pose) poses.push_back(*seen[j]->pose);
    }
    if (shapes.empty()) {
      return Error{"subject " + entries[i].subject + " has no neutral (NE) image with a face"};
    }
    if (pupils.size() != shapes.size()) pupils.clear();
    auto face = MakeNeutralFace(shapes, pupils, 1.0);
    // The pose the neutral was seen in (median over its images), as the
    // analyzer does: MeasurePeps corrects for the pose relative to it, and a
    // subject photographed with her head a little down (JAFFE: up to ~8
    // degrees of pitch) is not an expression.
    if (face && poses.size() == shapes.size()) {
      std::vector<double> yaws, pitches;
      for (const HeadPose& p : poses) {
        yaws.push_back(ViewYaw(p));
        pitches.push_back(ViewPitch(p));
      }
      std::sort(yaws.begin(), yaws.end());
      std::sort(pitches.begin(), pitches.end());
      const size_t m = yaws.size();
      face->yaw_rad = m % 2 ? yaws[m / 2] : 0.5 * (yaws[m / 2 - 1] + yaws[m / 2]);
      face->pitch_rad = m % 2 ? pitches[m / 2] : 0.5 * (pitches[m / 2 - 1] + pitches[m / 2]);
    }
    return face;
  };
  std::map<std::string, NeutralFace> cache;

  // 4. PEPs against the subject's neutral.
  for (size_t i = 0; i < entries.size(); ++i) {
    if (!seen[i]) continue;
    const bool own = options.leave_one_out_neutral && IsNeutralExpression(entries[i].expression);
    Expected<NeutralFace> neutral = Error{""};
    const std::string key =
        own ? entries[i].subject + "\x1f" + entries[i].name : entries[i].subject;
    if (options.stranger) {
      auto estimator = options.stranger(entries[i].subject);
      if (!estimator) return estimator.error();
      estimator->Observe(0.0, seen[i]->landmarks_hf, seen[i]->pupils_hf, seen[i]->pose,
                         seen[i]->confidence, /*still=*/true);
      if (estimator->Current()) {
        neutral = *estimator->Current();
      } else {
        neutral = Error{"no stranger neutral from this image (head turned or low confidence)"};
      }
    } else if (auto it = cache.find(key); it != cache.end()) {
      neutral = it->second;
    } else {
      neutral = neutral_for(i);
      if (neutral) cache.emplace(key, *neutral);
    }
    if (!neutral) {
      result.rejected.push_back(entries[i].name + ": " + neutral.error().message);
      continue;
    }
    PepMeasureExtras extras;
    extras.pupils_px = seen[i]->pupils_px;
    extras.pose = seen[i]->pose;
    extras.landmark_confidence = seen[i]->confidence;
    extras.lips_apart = seen[i]->lips_apart;
    DbRecord rec;
    rec.entry = entries[i];
    rec.pad = entries[i].pad ? *entries[i].pad : (*labels)[i];
    rec.measurement =
        MeasurePeps(seen[i]->landmarks_px, *neutral, templates, extras, options.measure);
    if (options.stranger && options.stranger_hypotheses) {
      auto estimator = options.stranger(entries[i].subject);
      const StrangerNeutralModel* model = estimator ? estimator->learned_model() : nullptr;
      if (model == nullptr || model->categories.empty()) {
        return Error{"stranger hypotheses need a learned stranger model with categories"};
      }
      for (const NeutralHypothesis& h : model->NeutralHypotheses(seen[i]->landmarks_hf)) {
        std::vector<PupilPair> pupils;
        if (neutral->pupils_hf) pupils.push_back(*neutral->pupils_hf);
        auto face = MakeNeutralFace({h.neutral_hf}, pupils, neutral->confidence);
        if (!face) return Error{entries[i].name + ": hypothesis " + h.category + ": " + face.error().message};
        face->yaw_rad = neutral->yaw_rad;
        face->pitch_rad = neutral->pitch_rad;
        face->uncertainty_hf = neutral->uncertainty_hf;
        face->pep_sd = neutral->pep_sd;
        face->pep_pair_correlation = neutral->pep_pair_correlation;
        face->pep_correlation = neutral->pep_correlation;
        rec.hypotheses.push_back(
            {h.category, h.log_posterior,
             MeasurePeps(seen[i]->landmarks_px, *face, templates, extras, options.measure)});
      }
    }
    rec.track_confidence = seen[i]->confidence;
    rec.pose = seen[i]->pose;
    rec.neutral_mode = options.stranger ? "stranger" : "given";
    result.records.push_back(std::move(rec));
  }
  return result;
}

std::string FormatDatabaseCsv(const DbBuildResult& db) {
  std::set<int> faps;
  for (const DbRecord& r : db.records) {
    for (int n = 3; n <= kFapCount; ++n) {
      if (r.measurement.observed_faps[n] != 0.0) faps.insert(n);
    }
  }
  std::ostringstream out;
  out << "image,subject,expression";
  for (const char* k : kRatedEmotionNames) out << "," << k;
  out << ",P,A,D";
  for (const PepInfo& p : PepTable()) out << "," << p.code;
  for (const PepInfo& p : PepTable()) out << ",conf_" << p.code;
  for (const PepInfo& p : PepTable()) out << ",raw_" << p.code;
  for (int n : faps) out << ",F" << n;
  out << ",track_confidence,yaw_deg,pitch_deg,roll_deg,neutral_mode";
  // The stranger neutral's correlated error (PepMeasureOptions::
  // neutral_noise_full_covariance), when any record carries it: each PEP's
  // share (nshare_CODE) and each pair's correlation (ncorr_CODE_CODE, the
  // upper triangle), read back by ParsePepRows (pep_rows.h).
  const bool correlated =
      std::any_of(db.records.begin(), db.records.end(), [](const DbRecord& r) {
        return r.measurement.observation.correlated_noise != nullptr;
      });
  if (correlated) {
    for (const PepInfo& p : PepTable()) out << ",nshare_" << p.code;
    for (int i = 0; i < kPepCount; ++i)
      for (int j = i + 1; j < kPepCount; ++j)
        out << ",ncorr_" << Info(PepAt(i)).code << "_" << Info(PepAt(j)).code;
  }
  out << "\n";
  const double deg = 180.0 / M_PI;
  for (const DbRecord& r : db.records) {
    out << CsvField(r.entry.name) << "," << CsvField(r.entry.subject) << ","
        << CsvField(r.entry.expression);
    for (int k = 0; k < kRatedEmotions; ++k) {
      out << "," << (r.entry.ratings ? fmt::format("{:.2f}", (*r.entry.ratings)[k]) : "");
    }
    out << fmt::format(",{:.4f},{:.4f},{:.4f}", r.pad.p, r.pad.a, r.pad.d);
    const PepObservation& o = r.measurement.observation;
    for (const PepInfo& p : PepTable()) out << fmt::format(",{:.5f}", o.value[p.id]);
    for (const PepInfo& p : PepTable()) out << fmt::format(",{:.4f}", o.confidence[p.id]);
    for (const PepInfo& p : PepTable()) out << fmt::format(",{:.5f}", r.measurement.raw[p.id]);
    for (int n : faps) out << fmt::format(",{:.3f}", r.measurement.observed_faps[n]);
    out << fmt::format(",{:.4f}", r.track_confidence);
    if (r.pose) {
      out << fmt::format(",{:.2f},{:.2f},{:.2f}", r.pose->yaw_rad * deg, r.pose->pitch_rad * deg,
                         r.pose->roll_rad * deg);
    } else {
      out << ",,,";
    }
    out << "," << r.neutral_mode;
    if (correlated) {
      const auto& n = r.measurement.observation.correlated_noise;
      for (const PepInfo& p : PepTable()) out << (n ? fmt::format(",{:.5f}", n->share[p.id]) : ",");
      for (int i = 0; i < kPepCount; ++i) {
        for (int j = i + 1; j < kPepCount; ++j) {
          out << (n ? fmt::format(",{:.4f}", n->correlation[i * kPepCount + j]) : ",");
        }
      }
    }
    out << "\n";
  }
  return out.str();
}

}  // namespace padface::database
