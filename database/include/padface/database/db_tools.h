#pragma once
// What `padface db` does beyond BuildDatabase, without a command line:
//   - Table 4 of the paper: k-means (k = 7) on the PEP vectors of a database
//     and the clusters against the expression categories, with the purity;
//   - the neutral estimator per subject of `db build --stranger`;
//   - the list of images kept out of a build, as CSV;
//   - a database CSV's samples and observed PEPs, and the same images'
//     PEPs from a second database (`db evaluate --observed`).
// THREAD SAFETY: pure functions; a factory's cache belongs to one thread.

#include <array>
#include <functional>
#include <string>
#include <vector>

#include "padface/core/status.h"
#include "padface/inverse/evaluation.h"
#include "padface/inverse/kmeans.h"
#include "padface/inverse/fit.h"
#include "padface/inverse/pad_labels.h"
#include "padface/tracking/neutral.h"
#include "padface/tracking/pep_measure.h"
#include "padface/tracking/stranger_model.h"

namespace padface::database {

// The paper's Table 4 column order and its purity (131/213).
inline constexpr const char* kTable4Columns[] = {"HAP", "SUR", "ANG", "NEU", "SAD", "FEAR", "DIS"};
inline constexpr double kPaperTable4Purity = 131.0 / 213.0;

struct ClusterTable {
  int k = 0;
  size_t peps = 0;    // PEPs per vector
  size_t images = 0;
  // counts[r][j]: images of column kTable4Columns[j] in the r-th cluster,
  // the clusters ordered by their majority column, then as k-means left them.
  std::vector<std::array<int, 7>> counts;
  double purity = 0;
};
// `all_peps`: the 18 PEPs; else the paper's 12. Fails naming `db_name` and
// the image whose label is not one of the seven categories.
Expected<ClusterTable> ClusterByCategory(const std::vector<inverse::PadPepSample>& samples, bool all_peps,
                                         const inverse::KMeansOptions& kmeans, const std::string& db_name);
// As `padface db cluster` prints it (docs/table4.md); `peps_name` "paper"/"all".
std::string ClusterTableMarkdown(const ClusterTable& table, const std::string& peps_name,
                                 const inverse::KMeansOptions& kmeans);

// The neutral estimator per subject for DbBuildOptions::stranger, from the
// spec of `db build --stranger`: "default" (the shipped learned model),
// "old" (the per-coordinate prior of neutral_face.json), "loso:SHAPES.csv"
// (a model trained per subject on the shapes without that subject, with
// the category mixture of strength `mixture_strength` when `mixture`, the
// mirror average (StrangerTrainOptions::mirror_average) when `mirror`;
// cached), or a model JSON. Errors
// start "--stranger".
using NeutralFactory = std::function<Expected<tracking::NeutralEstimator>(const std::string& subject)>;
Expected<NeutralFactory> StrangerNeutralFactory(const std::string& spec, bool mixture,
                                                double mixture_strength = tracking::StrangerTrainOptions{}.mixture_strength,
                                                bool mirror = tracking::StrangerTrainOptions{}.mirror_average);

// DbBuildResult::rejected ("name: reason") as CSV: image,reason.
std::string RejectedCsv(const std::vector<std::string>& rejected);

// A database CSV's labelled samples and, row for row, their observed PEPs.
struct LoadedDatabase {
  std::vector<inverse::PadPepSample> samples;
  std::vector<PepObservation> observations;
};
Expected<LoadedDatabase> LoadDatabaseCsv(const std::string& path);

// `db`'s samples kept, in order, where `observed` has the same image (by
// name), with `observed`'s PEPs; *left_out counts the others.
LoadedDatabase WithObservedPeps(const LoadedDatabase& db, const LoadedDatabase& observed,
                                size_t* left_out);

// The category hypotheses of `db build --stranger-hypotheses PREFIX` for
// `samples`, in order: PREFIX.weights.csv (image, category, log_posterior)
// and one PREFIX.CATEGORY.csv database per category listed there. Fails
// naming the file and line of a bad weight, or an image of `samples` that
// a category has no hypothesis for.
Expected<std::vector<inverse::JointHypotheses>> LoadJointHypotheses(
    const std::string& prefix, const std::vector<inverse::PadPepSample>& samples);

// The files LoadJointHypotheses reads, written from a build with
// hypotheses (`db build --stranger-hypotheses PREFIX`): PREFIX.<CATEGORY>.csv
// per category and PREFIX.weights.csv. Returns the number of categories;
// fails naming a file that cannot be written.
struct DbBuildResult;
Expected<size_t> WriteJointHypotheses(const DbBuildResult& db, const std::string& prefix);

// `db evaluate --ridge`: "" (none), "auto" (kRidgeGrid: 0, 0.003, 0.01,
// 0.03, 0.1, 0.3, chosen per held-out subject by nested leave-one-subject-
// out) or comma-separated values >= 0; fails naming a bad value.
Expected<std::vector<double>> ParseRidgeCandidates(const std::string& text);

// What `db evaluate` prints: the correlations against the paper's
// perceptual ones (section 6.2), the sigma coverage, the nearest-category
// accuracy, the ridge per subject (when candidates were given) and the
// confusion table, in Markdown. `observed` (may be empty) names the
// database the held-out PEPs came from, with `left_out` images not in it.
struct EvaluationReportInputs {
  std::string db;
  size_t images = 0;
  std::string observed;
  size_t left_out = 0;
  size_t ridge_candidates = 0;
};
std::string EvaluationReportMarkdown(const inverse::SubjectDisjointResult& result,
                                     const EvaluationReportInputs& in);

// What `db evaluate --estimates` writes, as CSV: one row per sample, its
// name, subject, label and labelled PAD, the held-out estimate, its sigmas,
// the nearest category (JAFFE vocabulary) and the residual RMS (the whitened
// innovations' under the generalised least squares); under the category
// prior also the winning component and, per component K (the first such
// row's order), score_K (the joint MAP's E_k - log w_k + 1/2 log|Sigma_k|)
// and evidence_K (-log of its Laplace marginal likelihood, up to a constant
// shared by the components), empty where that row's model has no such
// component.
std::string EstimatesCsv(const std::vector<inverse::PadPepSample>& samples,
                         const inverse::SubjectDisjointResult& result);

}  // namespace padface::database
