#pragma once
// The pipeline's flags: the command-line side of padface/runtime's
// PipelineOptions (the runtime itself has no CLI11), and the mapping of the
// runtime's option names in errors back to the flags users typed.

#include <CLI/CLI.hpp>
#include <string>

#include "padface/runtime/frame_pipeline.h"
#include "padface/runtime/neutral_images.h"

namespace padface::app {

// The runtime's pipeline, as the commands name it.
using runtime::ClipNeutral;
using runtime::FramePipeline;
using runtime::IsStills;
using runtime::PadCsvHeader;
using runtime::PadCsvRow;
using runtime::PadJsonRow;
using runtime::PipelineFrame;
using runtime::PipelineOptions;
using runtime::UseNeutralImages;

// The help of --lips-from-image, the same on every command that measures
// PEPs (analyze, replay, track, db build, render --peps-of).
inline constexpr const char* kLipsFromImageHelp =
    "cap dlib's inner-lip gap where the image shows the mouth closed (grey profiles between the "
    "outer lips; off: the landmarks alone, as the shipped models were trained)";

// The help of --neutral-noise-full-covariance (analyze, replay, db build).
inline constexpr const char* kNeutralNoiseFullCovarianceHelp =
    "weigh the PEPs measured against a predicted (stranger) neutral by the inverse of their full "
    "noise covariance (generalised least squares: the neutral's error shared across PEPs, from "
    "its shape uncertainty), not as independent measurements; supersedes "
    "--neutral-noise-correlated-pairs; needs --neutral-noise-sd > 0";

// The help of --mixture-evidence (analyze, replay, estimate, db evaluate).
inline constexpr const char* kMixtureEvidenceHelp =
    "--prior categories: choose the category by the marginal likelihood of the PEPs (PAD "
    "integrated out under each category's Gaussian, Laplace), not the joint MAP whose "
    "1/2 log|Sigma_k| favours a narrow category however little the PEPs say; on video the "
    "category filter's per-frame estimate and sigmas follow the same evidences (its category "
    "probabilities already did)";

// --neutral, --sequence, --stranger-model, --no-temporal, --drift, --prior,
// --category-hold, --category-tau and --no-category-pep-offsets, the flags of the commands that run the
// pipeline over whole clips (analyze, replay), bound to *options.
void AddPipelineFlags(CLI::App* sub, PipelineOptions* options);

// The combinations of those flags that cannot mean what they say, as a
// message naming the options ("" when the combination is fine): analyze and
// replay refuse them with a usage error.
std::string PipelineFlagsConflict(const PipelineOptions& options);

// --category-hold and --category-tau bound to *options; `when` starts the help.
void AddCategoryFilterFlags(CLI::App* sub, inverse::CategoryFilterOptions* options,
                            const std::string& when);

// --prior NAME (neutral or categories) bound to *prior; `what` ends the help.
void AddPriorFlag(CLI::App* sub, inverse::PriorKind* prior, const std::string& what);

// A runtime error message with its leading option name ("neutral_images: ",
// "stranger_model: ") replaced by the flag ("--neutral: ", ...).
std::string WithFlagNames(const std::string& message);

}  // namespace padface::app
