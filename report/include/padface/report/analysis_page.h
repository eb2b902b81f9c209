#pragma once
// HTML pages of `padface analyze --report`: one page per analysed input and
// an index for a batch. Self-contained: inline SVG and CSS, no scripts, no
// network; images are referenced by relative file names only.
//
// WHAT THIS REPRESENTS: AnalysisPage is what the page shows, as plain values
// (the analysis stages fill it; this library only formats). The summary
// (mean PAD over the frames with a face, time in each nearest emotion word
// and in each tracking state) is computed here from `frames`.
// THREAD SAFETY: value types and pure functions.

#include <string>
#include <vector>

namespace padface::report {

struct PageFrame {
  int frame = 0;
  double t = 0;                // seconds
  double p = 0, a = 0, d = 0;  // estimated PAD
  double sigma_p = 0, sigma_a = 0, sigma_d = 0;
  std::string state;      // "tracking", "reacquired", "lost"
  double confidence = 0;  // tracking confidence, [0, 1]
  std::string word;       // nearest emotion word
  bool has_face = false;  // PEPs were measured in this frame
};

struct PageKeyframe {
  int frame = 0;
  double t = 0;
  double p = 0, a = 0, d = 0;
  std::string word;
  std::string face_image;    // relative file name: the input frame (landmarks drawn)
  std::string avatar_image;  // relative file name: the avatar at the estimated PAD
};

struct AnalysisPage {
  std::string input;                    // shown as the title
  std::string csv;                      // relative file name of the per-frame CSV
  std::string fap;                      // relative file name of the .fap, or empty
  double fps = 0;                       // nominal input frame rate (0: unknown)
  std::vector<PageFrame> frames;        // in time order
  std::vector<PageKeyframe> keyframes;  // in time order
};

struct AnalysisSummary {
  int frames = 0, with_face = 0;
  double duration_s = 0;
  double mean_p = 0, mean_a = 0, mean_d = 0;                  // over frames with a face
  std::vector<std::pair<std::string, double>> word_seconds;   // frames with a face, longest first
  std::vector<std::pair<std::string, double>> state_seconds;  // all frames, longest first
};

// Frame i lasts until frame i+1; the last frame lasts 1/fps (or the median
// step when fps is 0).
AnalysisSummary Summarize(const AnalysisPage& page);

std::string AnalysisPageHtml(const AnalysisPage& page);

struct IndexEntry {
  std::string input;
  std::string html;    // relative link to the page, empty if none
  std::string status;  // "done", "skipped (already done)", or the error
  int frames = 0, with_face = 0;
  double mean_p = 0, mean_a = 0, mean_d = 0;
  bool has_summary = false;  // the numbers above are valid
};

std::string BatchIndexHtml(const std::vector<IndexEntry>& entries);

}  // namespace padface::report
