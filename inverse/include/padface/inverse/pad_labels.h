#pragma once
// Graded PAD labels for a labelled face collection (the pseudo expression
// database), from each image's intended category and, where present, its
// mean emotion ratings (JAFFE: 60 raters, six adjectives, 1..5 scale).
// Labels never look at measurements (PEPs or landmarks): labels that did
// would make every correlation between PEPs and PAD meaningless.
//
// THE RULE. Let C_c be the category PAD of the paper's Table 6 (core
// Vocabulary::kJaffe) for category c, C_NEU the neutral one, r_ik the rating
// of image i for emotion k (k in HAP SAD SUR ANG DIS FEA, each the rating of
// category k) and rbar_ck the mean rating of emotion k over the rated images
// of category c in the same collection. With d_ik = (r_ik - rbar_ck) / 4
// (ratings span 1..5), an image i of category c gets
//
//   PAD_i = C_c + gain * [ sum_{k != c} d_ik (C_k - C_c)      (mixture)
//                          + d_ic (C_c - C_NEU) ]             (intensity)
//
// clamped to [-1, 1]^3; an image without ratings gets C_c. Properties:
//  - category means of the labels equal Table 6 (the d_ik average to zero
//    within a category), up to clamping;
//  - an image rated more than its category's average for another emotion k
//    moves from C_c toward C_k, on the segment between them while
//    gain * d_ik <= 1: an image rated strongly for two emotions lands
//    between them;
//  - an image rated less intense than its category's average for its own
//    emotion moves toward neutral (and a stronger one away from it);
//  - neutral images stay near NEU: they move only by how much their ratings
//    depart from the average neutral image's.
// THREAD SAFETY: pure functions.

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "padface/core/pad.h"
#include "padface/core/status.h"

namespace padface::inverse {

// The six rated emotions, in the order of JAFFE's rating files.
inline constexpr int kRatedEmotions = 6;
inline constexpr std::array<const char*, kRatedEmotions> kRatedEmotionNames = {
    "HAP", "SAD", "SUR", "ANG", "DIS", "FEA"};

// Normalises a category name: JAFFE codes (AN DI FE HA NE SA SU), Table 6
// names (ANG ... SUR) and words (anger, fear, happy, neutral, ...) give the
// Table 6 name ("ANG", "DIS", "FEAR", "HAP", "NEU", "SAD", "SUR").
Expected<std::string> CanonicalCategory(const std::string& name);

struct LabelItem {
  std::string category;  // any name CanonicalCategory accepts
  std::optional<std::array<double, kRatedEmotions>> ratings;  // 1..5
};

struct LabelOptions {
  // Scale of the rating-driven departure from the category PAD; 0 gives the
  // plain category PAD. 0.5 keeps neutral images within about 0.15 of NEU on
  // JAFFE while keeping the ratings' gradation.
  double gain = 0.5;
};

// One PAD per item, by the rule above. Fails on an unknown category or a
// rating outside 1..5.
Expected<std::vector<Pad>> GradedPadLabels(const std::vector<LabelItem>& items,
                                           const LabelOptions& options);

}  // namespace padface::inverse
