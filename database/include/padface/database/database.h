#pragma once
// The pseudo expression database (paper section 4): a labelled collection of
// face images -> per image the PAD label, the 18 PEPs with confidences and
// the observed FAPs, each measured against that subject's neutral images and
// normalised by that subject's FAPU.
//
// Pipeline per collection:
//   entries (image, subject, expression, ratings or PAD)
//   -> PAD labels (inverse/pad_labels.h; never from measurements)
//   -> every image: dlib landmarks as a still, pupils, head pose
//   -> per subject: the neutral face from its NE images (for an NE image
//      itself, from the subject's other NE images: leave-one-out, so that
//      neutral images are not measured against themselves)
//   -> MeasurePeps against the subject's neutral (tracking/pep_measure.h).
// An image without a face, or whose subject has no neutral image with a
// face, is reported in `rejected` and kept out; nothing is dropped silently.
// THREAD SAFETY: BuildDatabase is reentrant (its tracker is its own).

#include <array>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "padface/core/model_files.h"
#include "padface/core/pad.h"
#include "padface/core/status.h"
#include "padface/inverse/pad_labels.h"
#include "padface/tracking/eye_centre.h"
#include "padface/tracking/face_observation.h"
#include "padface/tracking/face_tracker.h"
#include "padface/tracking/head_pose.h"
#include "padface/tracking/neutral.h"
#include "padface/tracking/pep_measure.h"

namespace padface::database {

struct DbEntry {
  std::string path;        // image file to read
  std::string name;        // as reported and written (the file name)
  std::string subject;
  std::string expression;  // category as given; NE (or "neutral") = neutral
  std::optional<std::array<double, inverse::kRatedEmotions>> ratings;  // HAP SAD SUR ANG DIS FEA, 1..5
  std::optional<Pad> pad;  // a given PAD label (questionnaire path); overrides ratings
  std::string origin;      // "list.csv:LINE" where it was listed, for messages
};

// JAFFE: `dir` is the JAFFE folder (holding images/ and
// jaffe_labels_with_ratings60.csv) or its images/ folder. Fails naming the
// file that is missing or malformed.
Expected<std::vector<DbEntry>> ReadJaffeEntries(const std::string& dir);

// Any collection: a CSV with columns image (path, relative to the CSV's
// folder), subject, expression, and optionally HAP SAD SUR ANG DIS FEA
// (ratings) or P A D (labels).
Expected<std::vector<DbEntry>> ReadListEntries(const std::string& list_csv);

// Per-image PAD labels from a CSV with column image (matched by file name)
// and either P, A, D or q1 ... q12 (questionnaire answers, -4..4, scored by
// core/questionnaire.h). Every image named must be in `entries`.
Status ApplyPadLabels(const std::string& labels_csv, std::vector<DbEntry>* entries);

bool IsNeutralExpression(const std::string& expression);

// One category hypothesis of a no-neutral image: the PEPs against the
// neutral that category implies, and the shape's log posterior of it.
struct DbHypothesis {
  std::string category;
  double log_posterior = 0;
  tracking::PepMeasurement measurement;
};

struct DbRecord {
  DbEntry entry;
  std::vector<DbHypothesis> hypotheses;  // DbBuildOptions::stranger_hypotheses
  Pad pad;                       // the label
  tracking::PepMeasurement measurement;    // PEPs (clamped + raw), confidences, observed FAPs
  double track_confidence = 0;
  std::optional<tracking::HeadPose> pose;
  // Which neutral the PEPs are measured against, as the per-frame
  // neutral_mode column says it: "given" (the subject's own NE images),
  // "stranger" (DbBuildOptions::stranger). `padface estimate` reads it to
  // use the category PEP offsets only against the person's own neutral.
  std::string neutral_mode = "given";
};

struct DbBuildResult {
  std::vector<DbRecord> records;
  std::vector<std::string> rejected;  // "name: reason"
};

struct DbBuildOptions {
  inverse::LabelOptions labels;
  tracking::TrackerOptions tracker;
  // Pose, pupils: each image as every still is seen (ObserveStill).
  tracking::FaceObservationOptions observation;
  tracking::PepMeasureOptions measure;
  // Measure a subject's NE images against its other NE images.
  bool leave_one_out_neutral = true;
  // The no-neutral database: when set, every image (NE ones too) is measured
  // against the neutral that a fresh estimator returned by stranger(subject)
  // makes from that image alone (as `padface analyze` does with a still),
  // never from the subject's NE images. E.g. a learned stranger model
  // trained without that subject (leave one subject out). An image the
  // estimator does not use (turned head, low confidence) is kept out.
  std::function<Expected<tracking::NeutralEstimator>(const std::string& subject)> stranger;
  // With `stranger` a learned model with categories: also measure every
  // image against each category's neutral hypothesis
  // (StrangerNeutralModel::NeutralHypotheses; DbRecord::hypotheses), for
  // the joint read of `db evaluate --joint`.
  bool stranger_hypotheses = false;
};

// `progress(done, total)` is called after each image (may be empty).
Expected<DbBuildResult> BuildDatabase(const std::vector<DbEntry>& entries,
                                      const PepFapTemplates& templates,
                                      const DbBuildOptions& options,
                                      const std::function<void(size_t, size_t)>& progress = {});

// The database as CSV: image, subject, expression, the six ratings (empty
// when unknown), P, A, D, the 18 PEPs (clamped), conf_<PEP>, raw_<PEP>, the
// observed FAPs F<n> (those non-zero in some record) in the subject's FAPU,
// track_confidence, yaw_deg, pitch_deg, roll_deg, neutral_mode.
std::string FormatDatabaseCsv(const DbBuildResult& db);

}  // namespace padface::database
