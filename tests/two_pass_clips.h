// Test helpers for the two-pass read of analyze (issue 13's fourteenth
// round), shared by the runtime tests and the runtime render tests: a clip
// joined from two files (JoinedSource, Joined) and every CSV row of a file as
// OpenAnalysisInput reads it (AnalysisRows).
#pragma once

#include <gtest/gtest.h>

#include <memory>
#include <string>
#include <vector>

#include "padface/capture/frame_source.h"
#include "padface/core/model_files.h"
#include "padface/runtime/frame_pipeline.h"

namespace padface::test {

// Every row (PadCsvRow) of `path` as OpenAnalysisInput opens it with
// `two_pass`.
inline std::vector<std::string> AnalysisRows(const std::string& path, runtime::TwoPass two_pass) {
  std::vector<std::string> rows;
  auto opened = runtime::OpenAnalysisInput(path, runtime::PipelineOptions{}, two_pass, DefaultPepFapTemplates(),
                                  DefaultPadPepModel());
  EXPECT_TRUE(opened.ok()) << (opened.ok() ? "" : opened.error().message);
  if (!opened.ok()) return rows;
  while (true) {
    auto next = opened->source->Next();
    EXPECT_TRUE(next.ok());
    if (!next.ok() || !next->has_value()) break;
    auto p = opened->pipeline.Process(**next);
    EXPECT_TRUE(p.ok());
    if (!p.ok()) break;
    rows.push_back(runtime::PadCsvRow(**next, *p));
  }
  return rows;
}

// A source that plays `a` then `b` as one clip (b's indices and timestamps
// continue a's), for a clip joined from two.
class JoinedSource : public capture::FrameSource {
 public:
  JoinedSource(std::unique_ptr<capture::FrameSource> a, std::unique_ptr<capture::FrameSource> b)
      : a_(std::move(a)), b_(std::move(b)), info_(a_->info()) {
    info_.frame_count = -1;
  }
  Expected<std::optional<capture::Frame>> Next() override {
    if (a_) {
      auto f = a_->Next();
      if (!f.ok() || f->has_value()) {
        if (f.ok()) {
          last_index_ = (*f)->index;
          last_t_ = (*f)->timestamp_s;
          ++first_frames_;
        }
        return f;
      }
      a_.reset();
      step_ = info_.fps > 0 ? 1.0 / info_.fps : 1.0 / 30;
    }
    auto f = b_->Next();
    if (f.ok() && f->has_value()) {
      (*f)->index += last_index_ + 1;
      (*f)->timestamp_s += last_t_ + step_;
    }
    return f;
  }
  const capture::SourceInfo& info() const override { return info_; }
  int first_frames() const { return first_frames_; }

 private:
  std::unique_ptr<capture::FrameSource> a_, b_;
  capture::SourceInfo info_;
  int last_index_ = -1, first_frames_ = 0;
  double last_t_ = 0, step_ = 0;
};

inline std::unique_ptr<JoinedSource> Joined(const std::string& a, const std::string& b) {
  auto sa = capture::OpenFrameSource(a);
  auto sb = capture::OpenFrameSource(b);
  EXPECT_TRUE(sa.ok() && sb.ok());
  if (!sa.ok() || !sb.ok()) return nullptr;
  return std::make_unique<JoinedSource>(std::move(*sa), std::move(*sb));
}

}  // namespace padface::test
