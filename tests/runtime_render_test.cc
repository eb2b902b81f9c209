// padface_runtime_render in-process (no padface binary): the report's
// keyframe sampler and thumbnails, the report and re-synthesised video
// sinks run over a recorded clip through RunPipeline, one input of `analyze`
// with all its sinks (AnalyzeInput), and the avatar renders of `render`
// (trajectory, sheets, --peps-of) (EGL, headless).
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>
#include <regex>
#include <sstream>

#include "padface/core/csv.h"
#include "padface/core/emotion_words.h"
#include "padface/core/io.h"
#include "padface/core/model_files.h"
#include "padface/synth/forward.h"
#include "padface/runtime/analysis_outputs.h"
#include "padface/runtime/analyze_input.h"
#include "padface/runtime/avatar_renders.h"
#include "padface/runtime/frame_views.h"
#include "padface/runtime/render_job.h"
#include "padface/runtime/track_csv.h"
#include "padface/runtime/track_input.h"
#include "test_support.h"
#include "two_pass_clips.h"
#include "padface/capture/video_codec.h"

namespace padface::runtime {
using synth::Avatar;
using synth::CameraOptions;
using synth::PadToPeps;
using tracking::AnalyzerOptions;
using tracking::FrameAnalysis;
using tracking::HeadPose;
using tracking::TrackState;
namespace {

using capture::SourceInfo;

namespace fs = std::filesystem;

const std::string kClip = test::SourceRoot() + "/recordings/avatar_pad_track.mp4";

TEST(KeyframeSampler, StaysBoundedAndPicksFacesEvenlyInTime) {
  KeyframeSampler s;
  const int frames = 1000;
  for (int i = 0; i < frames; ++i) {
    s.Offer(i, [i] {
      KeyframeCandidate k;
      k.frame = i;
      k.has_face = i % 3 != 0;
      return k;
    });
    ASSERT_LT(s.kept(), KeyframeSampler::kCapacity);
  }
  EXPECT_GE(s.kept(), KeyframeSampler::kCapacity / 2);
  const std::vector<KeyframeCandidate> picked = s.Pick(5);
  ASSERT_EQ(picked.size(), 5u);
  for (size_t i = 0; i < picked.size(); ++i) {
    EXPECT_TRUE(picked[i].has_face) << picked[i].frame;
    if (i > 0) EXPECT_GT(picked[i].frame, picked[i - 1].frame);
  }
  // Spread over the clip: the first pick early, the last late.
  EXPECT_LT(picked.front().frame, frames / 10);
  EXPECT_GT(picked.back().frame, frames * 8 / 10);
  // Without faces the frames are used; never more than were kept.
  KeyframeSampler none;
  for (int i = 0; i < 3; ++i) none.Offer(i, [i] { KeyframeCandidate k; k.frame = i; return k; });
  EXPECT_EQ(none.Pick(12).size(), 3u);
}

// `padface render`'s one expression and view, without a command line: the
// FAPs of a PAD (Eq. 3 through the templates), a word, PEPs or FAPs; errors
// naming the option, a usage error unless only a lookup failed; the view's
// ranges named.
bool SameFaps(const Faps& a, const Faps& b) {
  for (int n = 1; n <= kFapCount; ++n)
    if (a[n] != b[n]) return false;
  return true;
}

TEST(RenderRequest, ExpressionOfAndRenderCamera) {
  const PadPepModel& model = DefaultPadPepModel();
  const PepFapTemplates& templates = DefaultPepFapTemplates();
  bool usage = true;
  auto rest = ExpressionOf({}, model, templates, &usage);
  ASSERT_TRUE(rest.ok());
  EXPECT_FALSE(usage);
  EXPECT_EQ(rest->label, "neutral");
  EXPECT_TRUE(SameFaps(rest->faps, synth::AvatarFaps(templates, Peps{})));
  auto happy = ExpressionOf({"0.55,0.24,0.28", "", "", ""}, model, templates, &usage);
  ASSERT_TRUE(happy.ok()) << happy.error().message;
  EXPECT_TRUE(SameFaps(happy->faps,
                       synth::AvatarFaps(templates, PadToPeps(model, Pad{0.55, 0.24, 0.28}))));
  EXPECT_FALSE(SameFaps(happy->faps, rest->faps));
  EXPECT_EQ(happy->label.rfind("PAD ", 0), 0u) << happy->label;
  auto word = ExpressionOf({"", "happy", "", ""}, model, templates, &usage);
  ASSERT_TRUE(word.ok()) << word.error().message;
  EXPECT_TRUE(SameFaps(word->faps,
                       synth::AvatarFaps(templates, PadToPeps(model, FindWord("happy")->pad))));
  auto fap = ExpressionOf({"", "", "", "3=400"}, model, templates, &usage);
  ASSERT_TRUE(fap.ok()) << fap.error().message;
  EXPECT_EQ(fap->label, "FAP 3=400");
  const struct {
    ExpressionInput in;
    const char* says;
    bool usage;
  } bad[] = {{{"2,0,0", "", "", ""}, "--pad: PAD must lie in [-1, 1]^3, got 2.00", true},
             {{"x", "", "", ""}, "--pad: ", true},
             {{"", "", "3.1=1.5", ""}, "--pep: values must lie in [-1, 1]", true},
             {{"", "", "", "3=nan"}, "--fap: ", true},
             {{"", "klingon-rage", "", ""}, "--emotion: ", false}};
  for (const auto& b : bad) {
    auto r = ExpressionOf(b.in, model, templates, &usage);
    ASSERT_FALSE(r.ok()) << b.says;
    EXPECT_NE(r.error().message.find(b.says), std::string::npos) << r.error().message;
    EXPECT_EQ(usage, b.usage) << b.says;
  }
  auto cam = RenderCamera({"320x240", 10, -5, 3, 2.0});
  ASSERT_TRUE(cam.ok()) << cam.error().message;
  EXPECT_EQ(cam->width, 320);
  EXPECT_EQ(cam->height, 240);
  EXPECT_DOUBLE_EQ(cam->yaw_deg, 10);
  EXPECT_DOUBLE_EQ(cam->view_height_mm, CameraOptions().view_height_mm / 2);
  for (const auto& [view, says] :
       {std::pair<ViewInput, const char*>{{"320", 0, 0, 0, 1}, "--size must be WxH"},
        {{"32x4000", 0, 0, 0, 1}, "each in 64..4096"},
        {{"640x480", 91, 0, 0, 1}, "--yaw"},
        {{"640x480", 0, 0, 200, 1}, "--roll"},
        {{"640x480", 0, 0, 0, 9}, "--zoom must be in [0.5, 8]"}}) {
    auto r = RenderCamera(view);
    ASSERT_FALSE(r.ok()) << says;
    EXPECT_NE(r.error().message.find(says), std::string::npos) << r.error().message;
  }
}

TEST(FaceThumbnail, CropsToTheLandmarksOrKeepsTheFrame) {
  cv::Mat frame(480, 640, CV_8UC3, cv::Scalar(40, 40, 40));
  const cv::Mat whole = FaceThumbnail(frame, std::nullopt);
  EXPECT_EQ(whole.rows, kThumbPx);
  EXPECT_EQ(whole.cols, kThumbPx * 640 / 480);
  Landmarks68 lm;
  for (int k = 0; k < kLandmarkCount; ++k) lm[k] = {300.0 + k % 10 * 6, 200.0 + k / 10 * 10};
  const cv::Mat face = FaceThumbnail(frame, lm);
  EXPECT_EQ(face.rows, kThumbPx);
  EXPECT_EQ(face.cols, kThumbPx);  // a square around the landmarks
  // The landmarks are drawn (green) on the grey frame.
  std::vector<cv::Mat> ch;
  cv::split(face, ch);
  double max_green = 0;
  cv::minMaxLoc(ch[1], nullptr, &max_green);
  EXPECT_GT(max_green, 200);
}

class RuntimeRender : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("padface_runtime_render_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_F(RuntimeRender, ReportAndResynthSinksWriteTheirFilesOverAClip) {
  const PepFapTemplates& templates = DefaultPepFapTemplates();
  const PadPepModel& model = DefaultPadPepModel();
  auto opened = OpenAnalysisInput(kClip, PipelineOptions{}, TwoPass::kOff, templates, model);
  ASSERT_TRUE(opened.ok()) << opened.error().message;
  auto avatar = Avatar::Build();
  ASSERT_TRUE(avatar.ok()) << avatar.error().message;
  AvatarRendering rendering{std::move(*avatar), {}};
  ReportOptions ro;
  ro.output_dir = dir_.string();
  ro.keyframes = 3;
  ro.link_fap = true;
  ReportSink report(ro, kClip, opened->info, templates, model, &rendering);
  const std::string video = (dir_ / "resynth.avi").string();
  auto resynth = ResynthSink::Create(video, 25.0, templates, model, rendering.avatar);
  ASSERT_TRUE(resynth.ok()) << resynth.error().message;
  const RunStats run = RunPipeline(*opened->source, opened->pipeline, {&report, &*resynth});
  ASSERT_FALSE(run.error) << run.error->message;
  ASSERT_GT(run.frames, 20);

  auto html = ReadFile((dir_ / "avatar_pad_track.html").string());
  ASSERT_TRUE(html.ok()) << html.error().message;
  EXPECT_NE(html->find("avatar_pad_track.pad.csv"), std::string::npos);
  EXPECT_NE(html->find("avatar_pad_track.fap"), std::string::npos);
  for (int i = 1; i <= 3; ++i) {
    for (const char* kind : {"face", "avatar"}) {
      const std::string name = "avatar_pad_track.kf" + std::to_string(i) + "." + kind + ".jpg";
      EXPECT_NE(html->find(name), std::string::npos) << name;
      const cv::Mat img = cv::imread((dir_ / name).string());
      ASSERT_FALSE(img.empty()) << name;
      EXPECT_EQ(img.rows, kThumbPx) << name;
    }
  }
  cv::VideoCapture cap(video);
  ASSERT_TRUE(cap.isOpened());
  EXPECT_EQ(cap.get(cv::CAP_PROP_FRAME_HEIGHT), kSideBySidePx);
  EXPECT_EQ(static_cast<int>(cap.get(cv::CAP_PROP_FRAME_COUNT)), run.frames);
}

TEST_F(RuntimeRender, AnIncompleteRunWritesNoReport) {
  auto avatar = Avatar::Build();
  ASSERT_TRUE(avatar.ok()) << avatar.error().message;
  AvatarRendering rendering{std::move(*avatar), {}};
  ReportOptions ro;
  ro.output_dir = dir_.string();
  SourceInfo info;
  ReportSink report(ro, kClip, info, DefaultPepFapTemplates(), DefaultPadPepModel(), &rendering);
  ASSERT_TRUE(report.Finish(false).ok());
  EXPECT_FALSE(fs::exists(dir_ / "avatar_pad_track.html"));
}

TEST_F(RuntimeRender, TrajectoryLoadsInterpolatesAndRenders) {
  const fs::path csv = dir_ / "traj.csv";
  ASSERT_TRUE(WriteFileAtomic(csv.string(), "time,P,A,D\n0,0,0,0\n0.4,0.6,0.4,0.2\n").ok());
  const PadPepModel& model = DefaultPadPepModel();
  auto tr = LoadTrajectory(csv.string(), model, false);
  ASSERT_TRUE(tr.ok()) << tr.error().message;
  ASSERT_EQ(tr->t.size(), 2u);
  EXPECT_EQ(tr->labels[1], "PAD " + FormatPad({0.6, 0.4, 0.2}));
  // Halfway: Eq. 3 of the PAD halfway between the keys, which is not the
  // mean of the keys' PEPs (Eq. 3 is quadratic in PAD).
  size_t seg = 0;
  const Peps mid = TrajectoryPepsAt(*tr, 0.2, &seg);
  const Peps a = PadToPeps(model, {0, 0, 0}), b = PadToPeps(model, {0.6, 0.4, 0.2});
  const Peps halfway = PadToPeps(model, {0.3, 0.2, 0.1});
  double off_the_mean = 0;
  for (int i = 0; i < kPepCount; ++i) {
    EXPECT_NEAR(mid.values()[i], halfway.values()[i], 1e-12);
    off_the_mean = std::max(off_the_mean,
                            std::abs(mid.values()[i] - 0.5 * (a.values()[i] + b.values()[i])));
  }
  EXPECT_GT(off_the_mean, 1e-3);  // the model's quadratic terms matter on this ramp
  size_t first = 0;
  EXPECT_EQ(TrajectoryPepsAt(*tr, 0.0, &first).values(), a.values());  // at a key: its PEPs
  EXPECT_EQ(TrajectoryPepsAt(*tr, 5.0, &seg).values(), b.values());  // past the end: the last

  auto avatar = Avatar::Build();
  ASSERT_TRUE(avatar.ok()) << avatar.error().message;
  CameraOptions cam;
  cam.width = 160;
  cam.height = 120;
  const std::string video = (dir_ / "traj.avi").string();
  auto v = RenderTrajectoryVideo(*tr, DefaultPepFapTemplates(), *avatar, cam, 10.0, video);
  ASSERT_TRUE(v.ok()) << v.error().message;
  EXPECT_EQ(v->planned, 5);  // 0, 0.1, ..., 0.4 s
  EXPECT_EQ(v->frames, 5);
  EXPECT_FALSE(v->stopped);
  cv::VideoCapture cap(video);
  ASSERT_TRUE(cap.isOpened());
  EXPECT_EQ(static_cast<int>(cap.get(cv::CAP_PROP_FRAME_COUNT)), 5);
  // A stop after two frames (asked once before anything, then before every
  // frame): the video is closed with those.
  int asked = 0;
  auto stopped = RenderTrajectoryVideo(*tr, DefaultPepFapTemplates(), *avatar, cam, 10.0, video,
                                       [&] { return ++asked > 3; });
  ASSERT_TRUE(stopped.ok()) << stopped.error().message;
  EXPECT_TRUE(stopped->stopped);
  EXPECT_EQ(stopped->frames, 2);
  // A stop before the first frame writes nothing, not an empty video.
  const std::string never = (dir_ / "never.avi").string();
  stopped = RenderTrajectoryVideo(*tr, DefaultPepFapTemplates(), *avatar, cam, 10.0, never,
                                  [] { return true; });
  ASSERT_TRUE(stopped.ok()) << stopped.error().message;
  EXPECT_TRUE(stopped->stopped);
  EXPECT_EQ(stopped->frames, 0);
  EXPECT_FALSE(fs::exists(never));
}

TEST_F(RuntimeRender, TrajectoryErrorsNameTheFileAndLine) {
  const fs::path csv = dir_ / "bad.csv";
  ASSERT_TRUE(WriteFileAtomic(csv.string(), "time,P,A,D\n0,0,0,0\n0,0.1,0,0\n").ok());
  auto tr = LoadTrajectory(csv.string(), DefaultPadPepModel(), false);
  ASSERT_FALSE(tr.ok());
  EXPECT_EQ(tr.error().message, csv.string() + ":3: time must increase");
  ASSERT_TRUE(WriteFileAtomic(csv.string(), "time,3.1\n0,1.5\n").ok());
  tr = LoadTrajectory(csv.string(), DefaultPadPepModel(), false);
  ASSERT_FALSE(tr.ok());
  EXPECT_EQ(tr.error().message, csv.string() + ":2: PEP values must lie in [-1, 1]");
}

TEST_F(RuntimeRender, SheetsHoldOneCellPerExpression) {
  auto avatar = Avatar::Build();
  ASSERT_TRUE(avatar.ok()) << avatar.error().message;
  const CameraOptions cam;
  auto cats = RenderExpressionSheet(SheetKind::kCategories, DefaultPadPepModel(),
                                    DefaultPepFapTemplates(), *avatar, cam, true);
  ASSERT_TRUE(cats.ok()) << cats.error().message;
  EXPECT_EQ(cats->cells, static_cast<int>(JaffeCategoryPads().size()));
  EXPECT_EQ(cats->cells, 7);
  auto words = RenderExpressionSheet(SheetKind::kWords, DefaultPadPepModel(),
                                     DefaultPepFapTemplates(), *avatar, cam, true);
  ASSERT_TRUE(words.ok()) << words.error().message;
  EXPECT_EQ(words->cells, 1 + static_cast<int>(Words(Vocabulary::kPaper).size()));
  // 4 columns of 300 px cells for the categories, 5 for the words.
  EXPECT_GE(cats->image.cols, 4 * 300);
  EXPECT_GE(words->image.cols, 5 * 300);
}

// `render` as a request: one expression to a PNG of the view's size with the
// report naming it; a value out of range or an output that would destroy an
// input is a usage error and writes nothing; the window takes one expression
// only; a failure to draw is not a usage error.
TEST_F(RuntimeRender, RenderJobWritesTheRequestAndTellsUsageErrorsApart) {
  const PadPepModel& model = DefaultPadPepModel();
  const PepFapTemplates& templates = DefaultPepFapTemplates();
  RenderJob job;
  job.expression.emotion = "happy";
  job.view.size = "160x120";
  job.output = (dir_ / "happy.png").string();
  bool usage = true;
  auto report = RunRenderJob(job, model, templates, &usage);
  ASSERT_TRUE(report.ok()) << report.error().message;
  EXPECT_FALSE(usage);
  EXPECT_NE(report->find("wrote " + job.output + " (160x120, PAD "), std::string::npos) << *report;
  const cv::Mat img = cv::imread(job.output);
  EXPECT_EQ(img.cols, 160);
  EXPECT_EQ(img.rows, 120);

  const auto usage_error = [&](RenderJob j, const std::string& words) {
    bool u = false;
    auto r = RunRenderJob(j, model, templates, &u);
    ASSERT_FALSE(r.ok()) << words;
    EXPECT_TRUE(u) << r.error().message;
    EXPECT_NE(r.error().message.find(words), std::string::npos) << r.error().message;
  };
  RenderJob bad = job;
  bad.output = (dir_ / "never.png").string();
  bad.view.yaw = 120;
  usage_error(bad, "--yaw");
  bad = job;
  bad.output = (dir_ / "never.png").string();
  bad.kind = RenderKind::kTrajectory;
  bad.fps = 0;
  usage_error(bad, "--fps");
  bad = job;
  bad.kind = RenderKind::kPepsOf;
  bad.peps_of.photo = job.output;  // the PNG just written, as the photo
  usage_error(bad, "is the input");
  bad.output = (dir_ / "face.png").string();
  bad.peps_of.photo = (dir_ / "face.photo.png").string();
  fs::copy_file(job.output, bad.peps_of.photo);
  bad.peps_of.parts = true;
  usage_error(bad, "--parts");
  bad = job;
  bad.kind = RenderKind::kCategorySheet;
  bad.window = true;
  usage_error(bad, "--window shows one expression");
  bad = job;
  bad.output = (dir_ / "never.png").string();
  bad.expression.emotion.clear();
  bad.expression.pad = "0.5,2,0";
  usage_error(bad, "PAD must lie in");
  EXPECT_FALSE(fs::exists(dir_ / "never.png"));
  EXPECT_FALSE(fs::exists(dir_ / "face.png"));

  bad = job;
  bad.output = (dir_ / "no_such_folder" / "x.png").string();
  usage = true;
  report = RunRenderJob(bad, model, templates, &usage);
  ASSERT_FALSE(report.ok());
  EXPECT_FALSE(usage) << report.error().message;
}

TEST_F(RuntimeRender, PepsOfAPhotoWithoutAFaceIsAnError) {
  const std::string img = (dir_ / "grey.png").string();
  ASSERT_TRUE(cv::imwrite(img, cv::Mat(240, 320, CV_8UC3, cv::Scalar(128, 128, 128))));
  auto avatar = Avatar::Build();
  ASSERT_TRUE(avatar.ok()) << avatar.error().message;
  PepsOfOptions o;
  o.photo = img;
  auto r = RenderPepsOf(o, DefaultPadPepModel(), DefaultPepFapTemplates(), *avatar,
                        CameraOptions{}, true);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().message, img + ": no face with PEPs found (dlib found no usable face)");
  o.photo = (dir_ / "missing.png").string();
  r = RenderPepsOf(o, DefaultPadPepModel(), DefaultPepFapTemplates(), *avatar, CameraOptions{},
                   true);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().message.rfind("--peps-of: ", 0), 0u) << r.error().message;
}

// `padface analyze`'s per-input run in-process: the files it names are the
// files it writes, every sink sees every frame, progress counts up, and an
// output naming an input is refused before anything is opened.
// Counts into the test's tallies (AnalyzeInput owns the sink and drops it
// when the input is done).
struct SinkTally {
  int frames = 0;
  bool finished_complete = false;
};
class CountingSink : public FrameSink {
 public:
  explicit CountingSink(SinkTally* tally) : tally_(tally) {}
  Status Write(const capture::Frame&, const PipelineFrame&) override {
    ++tally_->frames;
    return Status::Ok();
  }
  Status Finish(bool complete) override {
    tally_->finished_complete = complete;
    return Status::Ok();
  }

 private:
  SinkTally* tally_;
};

size_t LineCount(const std::string& path) {
  auto text = ReadFile(path);
  EXPECT_TRUE(text.ok()) << path;
  return text.ok() ? static_cast<size_t>(std::count(text->begin(), text->end(), '\n')) : 0;
}

TEST_F(RuntimeRender, AnalyzeInputWritesTheFilesItNamesAndFeedsEverySink) {
  AnalyzeInputOptions o;
  o.outputs.output_dir = dir_.string();
  o.outputs.jsonl = true;
  o.outputs.fap = true;
  o.inputs = {kClip};
  SinkTally extra;
  int sinks_made = 0;
  o.extra_sink = [&]() -> Expected<std::unique_ptr<FrameSink>> {
    ++sinks_made;
    return std::unique_ptr<FrameSink>(std::make_unique<CountingSink>(&extra));
  };
  std::vector<int> progress;
  int64_t frame_count = 0;
  o.on_frame = [&](const std::string& input, int frames, int64_t count) {
    EXPECT_EQ(input, kClip);
    progress.push_back(frames);
    frame_count = count;
  };
  const BatchResult r =
      AnalyzeInput(kClip, o, DefaultPepFapTemplates(), DefaultPadPepModel(), nullptr);
  ASSERT_TRUE(r.error.empty()) << r.error;
  ASSERT_GT(r.frames, 20);
  EXPECT_GT(r.tracked, r.frames / 2);
  EXPECT_EQ(r.input, kClip);
  EXPECT_FALSE(r.interrupted);
  EXPECT_EQ(sinks_made, 1);
  EXPECT_EQ(extra.frames, r.frames);
  EXPECT_TRUE(extra.finished_complete);
  ASSERT_EQ(progress.size(), static_cast<size_t>(r.frames));
  EXPECT_EQ(progress.back(), r.frames);
  EXPECT_GE(frame_count, r.frames - 1);  // the container's estimate
  const std::vector<std::string> files = AnalyzeOutputFiles(o.outputs, kClip);
  ASSERT_EQ(files.size(), 3u);
  EXPECT_EQ(files[0], (dir_ / "avatar_pad_track.pad.csv").string());
  EXPECT_EQ(files[1], (dir_ / "avatar_pad_track.pad.jsonl").string());
  EXPECT_EQ(files[2], (dir_ / "avatar_pad_track.fap").string());
  EXPECT_EQ(LineCount(files[0]), static_cast<size_t>(r.frames) + 1);  // a header
  EXPECT_EQ(LineCount(files[1]), static_cast<size_t>(r.frames));
  auto fap = ReadFile(files[2]);
  ASSERT_TRUE(fap.ok()) << fap.error().message;
  EXPECT_FALSE(fap->empty());
  // The summary names the input and its CSV; the index links no page.
  const std::string table = BatchSummaryTable({r}, o.outputs);
  EXPECT_NE(table.find("avatar_pad_track.mp4"), std::string::npos) << table;
  EXPECT_NE(table.find(files[0]), std::string::npos) << table;
  const std::vector<report::IndexEntry> index = BatchIndexEntries({r}, o.outputs);
  ASSERT_EQ(index.size(), 1u);
  EXPECT_EQ(index[0].status, "done");
  EXPECT_TRUE(index[0].html.empty());
  EXPECT_EQ(index[0].frames, r.frames);
  EXPECT_NE(BatchProgressLine(r, 1, 2).find("[1/2]"), std::string::npos);
  ASSERT_TRUE(WriteBatchIndex({r}, o.outputs).ok());
  auto page = ReadFile((dir_ / "index.html").string());
  ASSERT_TRUE(page.ok()) << page.error().message;
  EXPECT_NE(page->find("avatar_pad_track.mp4"), std::string::npos);
  // Progress by tenths over this clip: 10, 20, ... 100, each once, in order.
  std::vector<int> tenths;
  for (int f = 1; f <= r.frames; ++f)
    if (const int t = TenthPassed(f, r.frames)) tenths.push_back(t);
  ASSERT_EQ(tenths.size(), 10u);
  for (int i = 0; i < 10; ++i) EXPECT_EQ(tenths[i], 10 * (i + 1));
  EXPECT_EQ(TenthPassed(5, 0), 0);  // frame count unknown: no progress
  EXPECT_EQ(TenthPassed(11, 10), 0);  // past an underestimated count: nothing above 100
}

// `analyze` end to end (AnalyzeInput, the default two passes) on a video file
// that qualifies: CREMA-D's HAP clip then its NEU clip, written as one
// lossless file. It is read twice, and its CSV holds the second read's rows,
// which are OpenAnalysisInput's two-pass rows of the same file (against the
// calm frames' neutral) and not the causal read's. A stop during the second
// read keeps the causal read's outputs whole (the second read is staged
// beside them and dropped), not the second read's first rows.
TEST_F(RuntimeRender, AnalyzeReadsAQualifyingFileTwiceAndAStopInTheSecondKeepsTheFirst) {
  PADFACE_REQUIRE_DATA_PATH(hap, "videos/crema-d/1001_DFA_HAP_XX.flv");
  PADFACE_REQUIRE_DATA_PATH(neu, "videos/crema-d/1001_DFA_NEU_XX.flv");
  const std::string clip = (dir_ / "hap_then_neu.mkv").string();
  {
    auto joined = test::Joined(hap, neu);
    ASSERT_TRUE(joined);
    std::unique_ptr<capture::VideoWriter> writer;
    while (true) {
      auto next = joined->Next();
      ASSERT_TRUE(next.ok());
      if (!next->has_value()) break;
      const cv::Mat& image = (*next)->image_bgr;
      if (!writer) {
        auto w = capture::VideoWriter::Open(clip, capture::VideoCodec::kFfv1, joined->info().fps,
                                            image.cols, image.rows);
        ASSERT_TRUE(w.ok()) << w.error().message;
        writer = std::move(*w);
      }
      ASSERT_TRUE(writer->Write(image).ok());
    }
    ASSERT_TRUE(writer);
    ASSERT_TRUE(writer->Close().ok());
  }
  const std::vector<std::string> two = test::AnalysisRows(clip, TwoPass::kClipState);
  const std::vector<std::string> causal = test::AnalysisRows(clip, TwoPass::kOff);
  ASSERT_GT(two.size(), 80u);
  ASSERT_NE(two, causal);
  auto csv_text = [](const std::vector<std::string>& rows) {
    std::string text = PadCsvHeader();
    for (const std::string& row : rows) text += row;
    return text;
  };

  std::atomic<bool> stop{false};
  bool second_started = false;
  int stop_at = 0;  // 0: never
  AnalyzeInputOptions o;
  o.outputs.jsonl = true;
  o.inputs = {clip};
  o.stop = &stop;
  o.on_second_read = [&](const std::string& input) {
    EXPECT_EQ(input, clip);
    second_started = true;
  };
  o.on_frame = [&](const std::string&, int frames, int64_t) {
    if (second_started && frames == stop_at) stop = true;
  };
  const auto staged_left = [](const fs::path& dir) {
    for (const auto& e : fs::directory_iterator(dir))
      if (e.path().string().find(".second-read") != std::string::npos) return true;
    return false;
  };

  const fs::path whole = dir_ / "whole";
  fs::create_directories(whole);
  // A staged file of a run killed in its second read goes.
  ASSERT_TRUE(WriteFileAtomic((whole / "hap_then_neu.pad.csv.second-read").string(), "stale").ok());
  o.outputs.output_dir = whole.string();
  const BatchResult r = AnalyzeInput(clip, o, DefaultPepFapTemplates(), DefaultPadPepModel(), nullptr);
  ASSERT_TRUE(r.error.empty()) << r.error;
  EXPECT_TRUE(r.second_read);
  EXPECT_TRUE(second_started);
  EXPECT_FALSE(r.interrupted);
  EXPECT_EQ(r.frames, static_cast<int>(two.size()));
  auto got = ReadFile((whole / "hap_then_neu.pad.csv").string());
  ASSERT_TRUE(got.ok());
  EXPECT_EQ(*got, csv_text(two));
  EXPECT_FALSE(staged_left(whole));

  const fs::path cut = dir_ / "cut";
  fs::create_directories(cut);
  o.outputs.output_dir = cut.string();
  second_started = false;
  stop_at = 10;
  const BatchResult s = AnalyzeInput(clip, o, DefaultPepFapTemplates(), DefaultPadPepModel(), nullptr);
  EXPECT_TRUE(s.error.empty()) << s.error;
  EXPECT_TRUE(s.second_read);
  EXPECT_TRUE(s.interrupted);
  EXPECT_EQ(s.frames, static_cast<int>(causal.size()));
  got = ReadFile((cut / "hap_then_neu.pad.csv").string());
  ASSERT_TRUE(got.ok());
  EXPECT_EQ(*got, csv_text(causal));
  auto jsonl = ReadFile((cut / "hap_then_neu.pad.jsonl").string());
  ASSERT_TRUE(jsonl.ok());
  EXPECT_EQ(static_cast<size_t>(std::count(jsonl->begin(), jsonl->end(), '\n')), causal.size());
  EXPECT_FALSE(staged_left(cut));
  const std::string line = BatchProgressLine(s, 1, 1);
  EXPECT_NE(line.find("causal read"), std::string::npos) << line;
  EXPECT_NE(line.find("not marked done"), std::string::npos) << line;

  // A rename that fails part-way (the JSON Lines' name taken by a folder
  // while the second read runs): an error naming that file and saying where
  // each read is; no staged file left.
  const fs::path refused = dir_ / "refused";
  fs::create_directories(refused);
  o.outputs.output_dir = refused.string();
  stop_at = 0;
  stop = false;
  const fs::path jsonl_path = refused / "hap_then_neu.pad.jsonl";
  o.on_second_read = [&](const std::string&) {
    fs::remove(jsonl_path);
    fs::create_directories(jsonl_path / "taken");
  };
  const BatchResult f = AnalyzeInput(clip, o, DefaultPepFapTemplates(), DefaultPadPepModel(), nullptr);
  EXPECT_NE(f.error.find("cannot replace " + jsonl_path.string()), std::string::npos) << f.error;
  EXPECT_NE(f.error.find("the second read is in " + (refused / "hap_then_neu.pad.csv").string()),
            std::string::npos)
      << f.error;
  EXPECT_FALSE(staged_left(refused));
}

TEST_F(RuntimeRender, AnalyzeInputRefusesAnOutputNamingAnInput) {
  // A copy of the clip, so that a failure could not destroy the repository's.
  const fs::path copy = dir_ / "clip.mp4";
  fs::copy_file(kClip, copy);
  const auto size = fs::file_size(copy);
  AnalyzeInputOptions o;
  o.outputs.output_dir = dir_.string();
  o.outputs.resynth = copy.string();
  o.inputs = {copy.string()};
  auto avatar = Avatar::Build();
  ASSERT_TRUE(avatar.ok()) << avatar.error().message;
  AvatarRendering rendering{std::move(*avatar), {}};
  const BatchResult r =
      AnalyzeInput(copy.string(), o, DefaultPepFapTemplates(), DefaultPadPepModel(), &rendering);
  EXPECT_NE(r.error.find(copy.string()), std::string::npos) << r.error;
  EXPECT_EQ(r.frames, 0);
  EXPECT_EQ(fs::file_size(copy), size);
  EXPECT_FALSE(fs::exists(dir_ / "clip.pad.csv"));
}

TEST(TrackCsv, RowsHaveTheHeadersColumnsWithAndWithoutAFace) {
  const std::string header = TrackCsvHeader();
  const auto columns = [](const std::string& line) {
    return std::count(line.begin(), line.end(), ',') + 1;
  };
  FrameAnalysis lost;
  lost.track.frame_index = 3;
  lost.track.timestamp_s = 0.12;
  const std::string lost_row = TrackCsvRow(lost);
  EXPECT_EQ(columns(lost_row), columns(header));
  EXPECT_EQ(lost_row.rfind("3,0.120000,lost,0.0000,,,", 0), 0u) << lost_row;
  FrameAnalysis seen = lost;
  seen.track.state = TrackState::kTracking;
  seen.track.confidence = 0.9;
  Landmarks68 lm;
  for (int k = 0; k < kLandmarkCount; ++k) lm[k] = {100.0 + k, 50.0};
  seen.track.landmarks_px = lm;
  seen.pose = HeadPose{};
  seen.has_peps = true;
  seen.peps.value[PepId::k3_1] = 0.25;
  const std::string row = TrackCsvRow(seen);
  EXPECT_EQ(columns(row), columns(header));
  EXPECT_NE(row.find(",100.00,50.00,"), std::string::npos) << row;
  EXPECT_NE(row.find(",0.2500,"), std::string::npos) << row;

  // The overlay draws on the frame (landmarks, bars), nothing without a face but the state.
  cv::Mat img(240, 320, CV_8UC3, cv::Scalar(0, 0, 0));
  DrawTrackOverlay(img, seen, AnalyzerOptions{});
  cv::Mat blank(240, 320, CV_8UC3, cv::Scalar(0, 0, 0));
  DrawTrackOverlay(blank, lost, AnalyzerOptions{});
  EXPECT_GT(cv::countNonZero(img.reshape(1)), cv::countNonZero(blank.reshape(1)));
  EXPECT_GT(cv::countNonZero(blank.reshape(1)), 0);  // the state text
}


// One input of `track` in-process: a CSV row per frame as it is made, the
// overlay video with as many frames, the calibration window's frames marked
// and the neutral given after it, and a stop keeping what was made so far.
int VideoFrameCount(const std::string& path) {
  cv::VideoCapture cap(path);
  int n = 0;
  cv::Mat f;
  while (cap.read(f)) ++n;
  return n;
}

TEST_F(RuntimeRender, TrackInputWritesARowAndAnOverlayFramePerFrameAndCalibrates) {
  auto source = capture::OpenFrameSource(kClip);
  ASSERT_TRUE(source.ok()) << source.error().message;
  const double fps = (*source)->info().fps;
  auto analyzer = tracking::FaceAnalyzer::Create(
      AnalyzerOptions{}, DefaultPepFapTemplates(),
      tracking::NeutralEstimator::DefaultStranger(AnalyzerOptions{}.stranger));
  ASSERT_TRUE(analyzer.ok()) << analyzer.error().message;
  std::ostringstream csv;
  TrackInputOptions o;
  o.csv = &csv;
  o.overlay = (dir_ / "overlay.mp4").string();
  o.calibrate_s = 0.5;  // the recording's first second is the avatar at rest
  int progress = 0;
  o.on_frame = [&](int frames) { progress = frames; };
  std::string calibration_failure;
  o.on_calibration_failure = [&](const std::string& why, bool) { calibration_failure = why; };
  const TrackInputResult r = TrackInput(**source, *analyzer, o);
  ASSERT_FALSE(r.error) << r.error->message;
  EXPECT_FALSE(r.stopped);
  EXPECT_GT(r.frames, 100);
  EXPECT_EQ(progress, r.frames);
  EXPECT_EQ(r.with_face, r.frames);  // the avatar is always in view
  EXPECT_TRUE(calibration_failure.empty()) << calibration_failure;
  const std::string text = csv.str();
  EXPECT_EQ(static_cast<int>(std::count(text.begin(), text.end(), '\n')), r.frames);
  auto table = CsvTable::Parse(TrackCsvHeader() + text, "track rows");
  ASSERT_TRUE(table.ok()) << table.error().message;
  const auto mode = table->Column("neutral_mode"), ts = table->Column("timestamp");
  ASSERT_TRUE(mode && ts);
  int calibrating = 0, given = 0;
  for (size_t row = 0; row < table->rows(); ++row) {
    const double t = std::stod(table->At(row, *ts));
    const std::string& m = table->At(row, *mode);
    if (t < 0.5 - 1e-6) {
      EXPECT_EQ(m, "calibrating") << "t " << t;
      ++calibrating;
    } else {
      EXPECT_EQ(m, "given") << "t " << t;
      ++given;
    }
  }
  EXPECT_EQ(calibrating, static_cast<int>(std::ceil(0.5 * fps - 1e-6)));
  EXPECT_GT(given, 0);
  EXPECT_EQ(VideoFrameCount(o.overlay), r.frames);

  // Stopped after 10 frames: 10 rows, a playable 10-frame overlay.
  auto again = capture::OpenFrameSource(kClip);
  ASSERT_TRUE(again.ok());
  analyzer->Reset();
  std::ostringstream csv10;
  TrackInputOptions o10;
  o10.csv = &csv10;
  o10.overlay = (dir_ / "overlay10.mp4").string();
  int seen = 0;
  o10.on_frame = [&](int frames) { seen = frames; };
  o10.stop = [&] { return seen >= 10; };
  const TrackInputResult r10 = TrackInput(**again, *analyzer, o10);
  EXPECT_TRUE(r10.stopped);
  EXPECT_FALSE(r10.error);
  EXPECT_EQ(r10.frames, 10);
  const std::string t10 = csv10.str();
  EXPECT_EQ(std::count(t10.begin(), t10.end(), '\n'), 10);
  EXPECT_EQ(VideoFrameCount(o10.overlay), 10);
}

}  // namespace
}  // namespace padface::runtime
