// Tracking on real faces and on synthetic ground truth:
//   - landmark accuracy on human-annotated images (../shared/data/landmarks);
//   - PEP sign semantics over JAFFE category means (each subject's NE images
//     as that subject's neutral);
//   - exactness on synthetic ground truth: a neutral photo (Debian's public-
//     domain astronaut.png) warped piecewise-affinely by the landmark
//     displacements of known PEPs, tracked and measured; and a pure head
//     roll / scale / translation that must read as no expression;
//   - tracking continuity on the real clips (../shared/data/videos);
//   - the neutral of a stranger on the CREMA-D clips (bias on NEU, signal
//     kept on HAP) against a running median and a population average.
// Every test prints its figures (the report quotes them).
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include <gtest/gtest.h>

#include "padface/core/model_files.h"
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "padface/capture/frame_source.h"
#include "padface/synth/forward.h"
#include "padface/tracking/face_analyzer.h"
#include "padface/tracking/face_observation.h"
#include "piecewise_warp.h"
#include "test_support.h"

namespace padface {
using synth::PepsToFaps;
using synth::PredictPep;
using tracking::AnalyzerOptions;
using tracking::DefaultNeutralFacePrior;
using tracking::DisplaceLandmarks;
using tracking::FaceAnalyzer;
using tracking::FaceBox;
using tracking::FaceObservation;
using tracking::FaceTracker;
using tracking::FrameAnalysis;
using tracking::NeutralEstimator;
using tracking::NeutralFace;
using tracking::ObserveStill;
using tracking::StrangerNeutralOptions;
using tracking::TrackResult;
using tracking::TrackState;
using tracking::ViewYaw;
namespace {

using test::HandTemplates;
using test::WarpPiecewiseAffine;
using capture::OpenFrameSource;
using capture::ReadImageBgr;


namespace fs = std::filesystem;

const char* kAstronaut = "/usr/lib/python3/dist-packages/skimage/data/astronaut.png";

FaceTracker& SharedTracker() {
  static FaceTracker* t = [] {
    auto r = FaceTracker::Create();
    PADFACE_CHECK(r.ok(), "shape model must load (libdlib-data)");
    return new FaceTracker(std::move(*r));
  }();
  return *t;
}

Expected<Landmarks68> ReadPts(const std::string& path) {
  std::ifstream in(path);
  if (!in) return Error{path + ": cannot read"};
  std::string line;
  Landmarks68 l{};
  int n = 0;
  bool inside = false;
  while (std::getline(in, line)) {
    if (line.find('{') != std::string::npos) { inside = true; continue; }
    if (line.find('}') != std::string::npos) break;
    if (!inside) continue;
    std::istringstream s(line);
    double x, y;
    if (s >> x >> y) {
      if (n >= kLandmarkCount) return Error{path + ": more than 68 points"};
      l[n++] = {x - 1.0, y - 1.0};  // 1-based -> 0-based pixel centres
    }
  }
  if (n != kLandmarkCount) return Error{path + ": expected 68 points, got " + std::to_string(n)};
  return l;
}

TEST(LandmarkAccuracy, AnnotatedImagesWithinPublishedRange) {
  PADFACE_REQUIRE_DATA_PATH(root, "landmarks");
  std::vector<std::pair<std::string, std::string>> pairs;  // image, pts
  for (const auto& e : fs::recursive_directory_iterator(root)) {
    if (e.path().extension() != ".pts") continue;
    for (const fs::path& dir : {e.path().parent_path(), e.path().parent_path().parent_path() / "imgs"}) {
      for (const char* ext : {".jpg", ".png", ".ppm"}) {
        const fs::path img = dir / (e.path().stem().string() + ext);
        if (fs::exists(img)) pairs.emplace_back(img.string(), e.path().string());
      }
    }
  }
  std::sort(pairs.begin(), pairs.end());
  ASSERT_GE(pairs.size(), 10u);
  FaceTracker& tracker = SharedTracker();
  double sum = 0;
  int n = 0;
  std::printf("landmark error / outer-eye-corner distance:\n");
  for (const auto& [img_path, pts_path] : pairs) {
    auto gt = ReadPts(pts_path);
    ASSERT_TRUE(gt.ok()) << gt.error().message;
    auto img = ReadImageBgr(img_path);
    ASSERT_TRUE(img.ok()) << img.error().message;
    cv::Mat gray;
    cv::cvtColor(*img, gray, cv::COLOR_BGR2GRAY);
    // The annotated face: the detection nearest the annotation's centre.
    double gx = 0, gy = 0;
    for (const Point2& p : *gt) { gx += p.x / 68; gy += p.y / 68; }
    // Where HOG finds no face (profile, occlusion), the box comes from the
    // annotation through the tracker's detector-framing model, as is usual
    // when landmark models are scored.
    const auto dets = tracker.Detect(gray, true);
    FaceBox box = tracker.BoxFromLandmarks(*gt);
    bool detected = false;
    for (const auto& d : dets) {
      if (std::hypot(d.box.cx() - gx, d.box.cy() - gy) < 0.5 * d.box.width &&
          (!detected || std::hypot(d.box.cx() - gx, d.box.cy() - gy) < std::hypot(box.cx() - gx, box.cy() - gy))) {
        box = d.box;
        detected = true;
      }
    }
    const Landmarks68 l = tracker.FitLandmarks(gray, box);
    const double iod = std::hypot((*gt)[45].x - (*gt)[36].x, (*gt)[45].y - (*gt)[36].y);
    double e = 0;
    for (int i = 0; i < kLandmarkCount; ++i) e += std::hypot(l[i].x - (*gt)[i].x, l[i].y - (*gt)[i].y);
    e /= kLandmarkCount * iod;
    std::printf("  %-40s %.4f%s\n", fs::relative(img_path, root).c_str(), e,
                detected ? "" : "  (no HOG detection: box from the annotation)");
    EXPECT_LT(e, detected ? 0.12 : 0.2) << img_path;
    sum += e;
    ++n;
  }
  std::printf("  mean over %d images: %.4f\n", n, sum / n);
  EXPECT_LT(sum / n, 0.075);
  EXPECT_GT(sum / n, 0.01);  // a value this low would mean a scoring bug
}

// ------------------------------------------------------------------ JAFFE
AnalyzerOptions StillOptions() {
  AnalyzerOptions o;
  o.filter = false;
  return o;
}

// Stills through one path: ObserveStill (db build, the neutral images, the
// neutral-prior training) sees a JAFFE image exactly as FaceAnalyzer::Analyze
// does as a still (analyze on an image), and NeutralFromImages of that image
// is its head-frame shape.
TEST(StillPath, ObserveStillIsWhatAnalyzeAndTheNeutralImagesSee) {
  PADFACE_REQUIRE_DATA_PATH(ne, "jaffe/images/KA.NE1.26.tiff");
  PADFACE_REQUIRE_DATA_PATH(ha, "jaffe/images/KA.HA1.29.tiff");
  auto image = ReadImageBgr(ha);
  ASSERT_TRUE(image.ok()) << image.error().message;
  const AnalyzerOptions ao = StillOptions();
  auto tracker = FaceTracker::Create(ao.tracker);
  ASSERT_TRUE(tracker.ok()) << tracker.error().message;
  const FaceObservation seen = ObserveStill(*tracker, *image, ao.observation());
  ASSERT_TRUE(seen.has_face());
  ASSERT_TRUE(seen.pose.has_value());
  ASSERT_TRUE(seen.pupils_hf.has_value());
  auto analyzer = FaceAnalyzer::Create(ao, HandTemplates(),
                                       NeutralEstimator::Stranger(DefaultNeutralFacePrior()));
  ASSERT_TRUE(analyzer.ok()) << analyzer.error().message;
  const FrameAnalysis a = analyzer->Analyze(*image, 0, 0.0, /*is_still=*/true);
  ASSERT_TRUE(a.track.landmarks_px.has_value());
  for (int k = 0; k < kLandmarkCount; ++k) {
    EXPECT_EQ((*a.track.landmarks_px)[k].x, (*seen.track.landmarks_px)[k].x) << k;
    EXPECT_EQ((*a.track.landmarks_px)[k].y, (*seen.track.landmarks_px)[k].y) << k;
  }
  ASSERT_TRUE(a.pose.has_value());
  EXPECT_EQ(a.pose->yaw_rad, seen.pose->yaw_rad);
  EXPECT_EQ(a.pupils_px->left.x, seen.pupils_px->left.x);
  // The same tracker again (reset by ObserveStill): the same face.
  const FaceObservation again = ObserveStill(*tracker, *image, ao.observation());
  EXPECT_EQ(again.landmarks_hf[30].x, seen.landmarks_hf[30].x);
  // One neutral image: its shape is the neutral's.
  auto ne_image = ReadImageBgr(ne);
  ASSERT_TRUE(ne_image.ok());
  auto face = analyzer->NeutralFromImages({*ne_image}, {ne});
  ASSERT_TRUE(face.ok()) << face.error().message;
  const FaceObservation ne_seen = ObserveStill(*tracker, *ne_image, ao.observation());
  for (int k = 0; k < kLandmarkCount; ++k)
    EXPECT_NEAR(face->landmarks_hf[k].x, ne_seen.landmarks_hf[k].x, 1e-12) << k;
  EXPECT_NEAR(face->yaw_rad, ViewYaw(*ne_seen.pose), 1e-12);
}

TEST(JaffeSemantics, CategoryMeansHaveExpectedSigns) {
  PADFACE_REQUIRE_DATA_PATH(dir, "jaffe/images");
  std::map<std::string, std::vector<std::string>> by_subject;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.path().extension() == ".tiff") by_subject[e.path().filename().string().substr(0, 2)].push_back(e.path().string());
  }
  ASSERT_EQ(by_subject.size(), 10u);
  auto analyzer = FaceAnalyzer::Create(StillOptions(), HandTemplates(),
                                       NeutralEstimator::Stranger(DefaultNeutralFacePrior()));
  ASSERT_TRUE(analyzer.ok()) << analyzer.error().message;
  std::map<std::string, std::array<double, kPepCount>> sum;
  std::map<std::string, int> count;
  for (auto& [subject, files] : by_subject) {
    std::sort(files.begin(), files.end());
    std::vector<cv::Mat> ne;
    std::vector<std::string> ne_names;
    for (const auto& f : files) {
      if (fs::path(f).filename().string().substr(3, 2) == "NE") {
        ne.push_back(*ReadImageBgr(f));
        ne_names.push_back(f);
      }
    }
    auto neutral = analyzer->NeutralFromImages(ne, ne_names);
    ASSERT_TRUE(neutral.ok()) << neutral.error().message;
    analyzer->neutral() = NeutralEstimator::Given(*neutral);
    for (const auto& f : files) {
      const std::string cat = fs::path(f).filename().string().substr(3, 2);
      auto img = ReadImageBgr(f);
      ASSERT_TRUE(img.ok());
      analyzer->Reset();
      const FrameAnalysis a = analyzer->Analyze(*img, 0, 0.0, true);
      ASSERT_TRUE(a.has_peps) << f;
      for (int i = 0; i < kPepCount; ++i) sum[cat][i] += a.peps.value[PepAt(i)];
      ++count[cat];
    }
  }
  std::printf("JAFFE category means of the 18 PEPs (n images):\n%-8s", "cat");
  for (const PepInfo& p : PepTable()) std::printf("%7s", std::string(p.code).c_str());
  std::printf("\n");
  std::map<std::string, std::array<double, kPepCount>> mean;
  for (const auto& [cat, s] : sum) {
    std::printf("%s (%2d)", cat.c_str(), count[cat]);
    for (int i = 0; i < kPepCount; ++i) {
      mean[cat][i] = s[i] / count[cat];
      std::printf("%7.3f", mean[cat][i]);
    }
    std::printf("\n");
  }
  const auto m = [&](const char* cat, PepId id) { return mean[cat][Index(id)]; };
  const auto both = [&](const char* cat, PepId l, PepId r) { return 0.5 * (m(cat, l) + m(cat, r)); };
  EXPECT_GT(m("HA", PepId::k3_2), 0);
  EXPECT_GT(m("HA", PepId::k3_4), 0);
  EXPECT_GT(both("SU", PepId::k1_1L, PepId::k1_1R), 0);
  EXPECT_GT(both("SU", PepId::k2_1L, PepId::k2_1R), 0);
  EXPECT_GT(m("SU", PepId::k3_1), 0);
  EXPECT_GT(m("SU", PepId::k4_1), 0);
  EXPECT_LT(both("AN", PepId::k1_1L, PepId::k1_1R), 0);
  EXPECT_GT(both("AN", PepId::k1_2L, PepId::k1_2R), 0);
  EXPECT_LT(both("AN", PepId::k1_3L, PepId::k1_3R), 0);
  EXPECT_GT(both("SA", PepId::k1_3L, PepId::k1_3R), 0);
  EXPECT_LT(both("DI", PepId::k1_1L, PepId::k1_1R), 0);
  // Neutral images against their own neutral read near 0.
  for (int i = 0; i < kPepCount; ++i) EXPECT_LT(std::abs(mean["NE"][i]), 0.15) << Info(PepAt(i)).code;
}

// -------------------------------------------------------------- synthetic

// Skips (or fails, when data is required) without the public-domain photo.
#define PADFACE_REQUIRE_ASTRONAUT()                                                   \
  do {                                                                                \
    if (!fs::exists(kAstronaut)) {                                                    \
      if (test::DataRequired()) FAIL() << kAstronaut << " missing (install python3-skimage)"; \
      GTEST_SKIP() << kAstronaut << " missing (install python3-skimage)";             \
    }                                                                                 \
  } while (0)

// A still-image analyzer whose given neutral is `photo` itself.
Expected<FaceAnalyzer> AnalyzerWithPhotoAsNeutral(const cv::Mat& photo) {
  auto analyzer = FaceAnalyzer::Create(StillOptions(), HandTemplates(),
                                       NeutralEstimator::Stranger(DefaultNeutralFacePrior()));
  if (!analyzer) return analyzer.error();
  auto neutral = analyzer->NeutralFromImages({photo}, {kAstronaut});
  if (!neutral) return neutral.error();
  analyzer->neutral() = NeutralEstimator::Given(*neutral);
  return analyzer;
}

std::string fmt_pep(PepId id, double truth, double measured) {
  char b[64];
  std::snprintf(b, sizeof b, "%s %+.2f->%+.2f  ", std::string(Info(id).code).c_str(), truth, measured);
  return b;
}

struct SyntheticCase {
  const char* name;
  std::vector<std::pair<PepId, double>> peps;
};

TEST(SyntheticWarp, RecoversKnownPeps) {
  PADFACE_REQUIRE_ASTRONAUT();
  const cv::Mat photo = *ReadImageBgr(kAstronaut);
  auto analyzer = AnalyzerWithPhotoAsNeutral(photo);
  ASSERT_TRUE(analyzer.ok()) << analyzer.error().message;
  ASSERT_TRUE(analyzer->neutral().Current());
  const NeutralFace neutral = *analyzer->neutral().Current();
  analyzer->Reset();
  const FrameAnalysis base = analyzer->Analyze(photo, 0, 0, true);
  ASSERT_TRUE(base.track.landmarks_px);
  const Landmarks68 l0 = *base.track.landmarks_px;

  using P = PepId;
  const std::vector<SyntheticCase> cases = {
      {"brows up", {{P::k1_1L, 0.6}, {P::k1_1R, 0.6}}},
      {"brows down", {{P::k1_1L, -0.5}, {P::k1_1R, -0.5}}},
      {"brows squeezed", {{P::k1_2L, 0.7}, {P::k1_2R, 0.7}}},
      {"brows /\\", {{P::k1_3L, 0.6}, {P::k1_3R, 0.6}}},
      {"brows \\/", {{P::k1_3L, -0.6}, {P::k1_3R, -0.6}}},
      {"eyes wide", {{P::k2_1L, 0.5}, {P::k2_1R, 0.5}}},
      {"eyes narrowed", {{P::k2_1L, -0.5}, {P::k2_1R, -0.5}}},
      {"mouth open", {{P::k3_1, 0.5}}},
      {"corners up", {{P::k3_2, 0.6}}},
      {"corners down", {{P::k3_2, -0.5}}},
      {"mouth stretched", {{P::k3_4, 0.6}}},
      {"mouth narrowed", {{P::k3_4, -0.5}}},
      {"jaw lowered", {{P::k4_1, 0.5}}},
      {"jaw shifted left", {{P::k4_2, 0.6}}},
      {"happy", {{P::k3_2, 0.6}, {P::k3_4, 0.5}, {P::k2_1L, -0.2}, {P::k2_1R, -0.2}}},
      {"surprise", {{P::k1_1L, 0.5}, {P::k1_1R, 0.5}, {P::k2_1L, 0.4}, {P::k2_1R, 0.4}, {P::k3_1, 0.4}, {P::k4_1, 0.4}}},
  };
  const std::vector<PepId> measured = {P::k1_1L, P::k1_1R, P::k1_2L, P::k1_2R, P::k1_3L, P::k1_3R, P::k2_1L,
                                       P::k2_1R, P::k3_1,  P::k3_2,  P::k3_4,  P::k4_1,  P::k4_2};
  double sum_err = 0, max_err = 0;
  int n_err = 0;
  std::printf("synthetic warp (astronaut.png): driven PEP truth -> measured; max |error| over the 13 measured PEPs\n");
  for (const SyntheticCase& c : cases) {
    Peps truth;
    for (const auto& [id, v] : c.peps) truth[id] = v;
    const Landmarks68 moved = DisplaceLandmarks(l0, neutral, PepsToFaps(HandTemplates(), truth));
    const cv::Mat warped = WarpPiecewiseAffine(photo, l0, moved);
    analyzer->Reset();
    const FrameAnalysis a = analyzer->Analyze(warped, 0, 0, true);
    ASSERT_TRUE(a.has_peps) << c.name;
    double case_max = 0;
    std::string driven;
    for (PepId id : measured) {
      const double e = std::abs(a.peps.value[id] - truth[id]);
      case_max = std::max(case_max, e);
      sum_err += e;
      ++n_err;
      if (truth[id] != 0) driven += fmt_pep(id, truth[id], a.peps.value[id]);
    }
    max_err = std::max(max_err, case_max);
    std::printf("  %-18s %s max|err| %.3f\n", c.name, driven.c_str(), case_max);
    // Tolerances (dlib's shape prior shrinks unusual local deformations, and
    // 1.1/1.3 share the brow points): driven PEPs keep their sign and lie
    // within 0.45 of the truth; no PEP is off by more than 0.55; the mean
    // error over all cases and measured PEPs is below 0.1.
    for (const auto& [id, v] : c.peps) {
      EXPECT_NEAR(a.peps.value[id], v, 0.45) << c.name << " " << Info(id).code;
      EXPECT_GT(a.peps.value[id] * v, 0) << c.name << " " << Info(id).code << ": wrong sign";
    }
    EXPECT_LT(case_max, 0.55) << c.name;
  }
  std::printf("  mean |error| over all cases and measured PEPs: %.4f, max %.3f\n", sum_err / n_err, max_err);
  EXPECT_LT(sum_err / n_err, 0.1);
}

TEST(SyntheticWarp, HeadRollScaleTranslationIsNoExpression) {
  PADFACE_REQUIRE_ASTRONAUT();
  const cv::Mat photo = *ReadImageBgr(kAstronaut);
  auto analyzer = AnalyzerWithPhotoAsNeutral(photo);
  ASSERT_TRUE(analyzer.ok()) << analyzer.error().message;
  struct Motion { const char* name; double angle_deg, scale, tx, ty; };
  double worst = 0;
  std::printf("rigid image motions of the neutral photo: max |PEP| over the 13 landmark PEPs\n");
  for (const Motion& mo : {Motion{"roll +12", 12, 1, 0, 0}, Motion{"roll -20", -20, 1, 0, 0},
                           Motion{"scale 0.7", 0, 0.7, 0, 0}, Motion{"scale 1.3", 0, 1.3, 0, 0},
                           Motion{"shift 60,-40", 0, 1, 60, -40},
                           Motion{"all", 15, 0.8, -30, 25}}) {
    cv::Mat m = cv::getRotationMatrix2D(cv::Point2f(256, 256), mo.angle_deg, mo.scale);
    m.at<double>(0, 2) += mo.tx;
    m.at<double>(1, 2) += mo.ty;
    cv::Mat moved;
    cv::warpAffine(photo, moved, m, photo.size(), cv::INTER_LINEAR, cv::BORDER_REFLECT);
    analyzer->Reset();
    const FrameAnalysis a = analyzer->Analyze(moved, 0, 0, true);
    ASSERT_TRUE(a.has_peps) << mo.name;
    double mx = 0;
    std::string which;
    for (int i = 0; i < kPepCount; ++i) {
      const PepId id = PepAt(i);
      if (id == PepId::k2_2L || id == PepId::k2_2R || id == PepId::k2_3L || id == PepId::k2_3R || id == PepId::k3_3) continue;
      if (std::abs(a.peps.value[id]) > mx) { mx = std::abs(a.peps.value[id]); which = std::string(Info(id).code); }
      // Tolerance 0.35: one pixel of landmark noise at this face size is
      // ~0.2 of PEP 1.2 (its Fmax is 8% of the eye distance).
      EXPECT_LT(std::abs(a.peps.value[id]), 0.35) << mo.name << " " << Info(id).code;
    }
    std::printf("  %-14s max |PEP| %.3f (%s), roll %.1f deg\n", mo.name, mx, which.c_str(),
                a.pose ? a.pose->roll_rad * 180 / M_PI : 0.0);
    worst = std::max(worst, mx);
  }
  std::printf("  worst %.3f\n", worst);
}

// ------------------------------------------------------------------ videos
struct ClipRun {
  int frames = 0, tracked = 0, jumps = 0, redetections = 0;
  std::vector<int> jump_frames;
  int first_tracked = -1, first_lost_after_tracked = -1;
  std::vector<TrackState> states;
};

ClipRun RunClip(const std::string& path) {
  ClipRun r;
  auto src = OpenFrameSource(path);
  PADFACE_CHECK(src.ok(), "clip must open");
  FaceTracker& tracker = SharedTracker();
  tracker.Reset();
  std::optional<FaceBox> prev;
  while (true) {
    auto f = (*src)->Next();
    if (!f.ok() || !f->has_value()) break;
    const TrackResult t = tracker.Track((*f)->image_bgr, (*f)->index, (*f)->timestamp_s);
    r.states.push_back(t.state);
    ++r.frames;
    if (t.landmarks_px) {
      ++r.tracked;
      if (r.first_tracked < 0) r.first_tracked = (*f)->index;
      const FaceBox b = tracker.BoxFromLandmarks(*t.landmarks_px);
      // An identity jump: the tracked face moves by more than half its width
      // between consecutive frames without a re-acquisition or a re-anchoring
      // (a drift correction within the identity gate, counted apart).
      if (prev && t.state == TrackState::kTracking && !t.reanchored &&
          std::hypot(b.cx() - prev->cx(), b.cy() - prev->cy()) > 0.5 * prev->width) {
        ++r.jumps;
        r.jump_frames.push_back((*f)->index);
      }
      if (t.state == TrackState::kTracking && t.reanchored) ++r.redetections;
      prev = b;
    } else {
      if (r.first_tracked >= 0 && r.first_lost_after_tracked < 0) r.first_lost_after_tracked = (*f)->index;
      prev.reset();
    }
  }
  return r;
}

TEST(VideoTracking, ContinuityOnRealClips) {
  PADFACE_REQUIRE_DATA_PATH(root, "videos");
  const std::vector<std::string> with_face = {
      "clips/single_face.mp4",     "clips/WolfgangLanger_Pexels.mp4", "clips/liveportrait_d0.mp4",
      "clips/liveportrait_d6.mp4", "clips/liveportrait_d9.mp4",       "clips/liveportrait_d12.mp4",
      "clips/liveportrait_d19.mp4", "crema-d/1001_DFA_ANG_XX.flv",    "crema-d/1001_DFA_DIS_XX.flv",
      "crema-d/1001_DFA_FEA_XX.flv", "crema-d/1001_DFA_HAP_XX.flv",   "crema-d/1001_DFA_NEU_XX.flv",
      "crema-d/1001_DFA_SAD_XX.flv"};
  std::printf("fraction of frames tracked, identity jumps:\n");
  for (const std::string& c : with_face) {
    const ClipRun r = RunClip(root + "/" + c);
    const double frac = static_cast<double>(r.tracked) / std::max(1, r.frames);
    int reacq = 0;
    for (TrackState s : r.states) reacq += s == TrackState::kReacquired;
    std::string jf;
    for (int j : r.jump_frames) jf += " " + std::to_string(j);
    std::printf("  %-36s %4d frames  tracked %.3f  reacquisitions %d  re-anchorings %d  jumps %d%s\n", c.c_str(),
                r.frames, frac, reacq, r.redetections, r.jumps, jf.c_str());
    EXPECT_GE(frac, 0.95) << c;
    EXPECT_EQ(r.jumps, 0) << c;
  }
  {
    const ClipRun r = RunClip(root + "/clips/no_face.mp4");
    std::printf("  %-36s %4d frames  tracked %d\n", "clips/no_face.mp4", r.frames, r.tracked);
    EXPECT_GT(r.frames, 50);
    EXPECT_EQ(r.tracked, 0);
  }
  // Hand-annotated cuts: face_noface.mov shows the face in frames 0-71 and
  // none from frame 72 (black, then sky); noface_face.mov shows no face in
  // frames 0-95 and the face from frame 96 to 167 (168 is black).
  {
    const ClipRun r = RunClip(root + "/clips/face_noface.mov");
    std::printf("  %-36s first tracked %d, lost from %d\n", "clips/face_noface.mov", r.first_tracked, r.first_lost_after_tracked);
    EXPECT_EQ(r.first_tracked, 0);
    EXPECT_NEAR(r.first_lost_after_tracked, 72, 2);
    int tracked_after = 0;
    for (int i = 75; i < r.frames; ++i) tracked_after += r.states[i] != TrackState::kLost;
    EXPECT_EQ(tracked_after, 0);
  }
  {
    const ClipRun r = RunClip(root + "/clips/noface_face.mov");
    std::printf("  %-36s first tracked %d, lost from %d\n", "clips/noface_face.mov", r.first_tracked, r.first_lost_after_tracked);
    EXPECT_NEAR(r.first_tracked, 96, 2);
    int tracked_in_face = 0;
    for (int i = 98; i < 167 && i < r.frames; ++i) tracked_in_face += r.states[i] != TrackState::kLost;
    EXPECT_GE(tracked_in_face, 66);
  }
}

// ---------------------------------------------------------- CREMA-D neutral
// PAD by a brute-force weighted least-squares over a grid (a stand-in for
// the inverse library, enough to report a bias as P).
Pad GridInverse(const Peps& peps, const Peps& conf) {
  const PadPepModel& model = DefaultPadPepModel();
  Pad best;
  double best_e = 1e300;
  for (int i = -20; i <= 20; ++i) {
    for (int j = -20; j <= 20; ++j) {
      for (int k = -20; k <= 20; ++k) {
        const Pad p{i / 20.0, j / 20.0, k / 20.0};
        double e = 0;
        for (int q = 0; q < kPepCount; ++q) {
          const auto& c = model.by_pep[q];
          const double r = (PredictPep(c, p) - peps[PepAt(q)]) / c.residual_sd;
          e += conf[PepAt(q)] * r * r;
        }
        e += 0.1 * (p.p * p.p + p.a * p.a + p.d * p.d);
        if (e < best_e) { best_e = e; best = p; }
      }
    }
  }
  return best;
}

struct ClipPeps {
  Peps mean, conf;
  int n = 0;
};

ClipPeps MeanPeps(const std::string& path, NeutralEstimator neutral) {
  auto analyzer = FaceAnalyzer::Create(AnalyzerOptions{}, HandTemplates(), std::move(neutral));
  PADFACE_CHECK(analyzer.ok(), "analyzer");
  auto src = OpenFrameSource(path);
  PADFACE_CHECK(src.ok(), "clip");
  ClipPeps out;
  while (true) {
    auto f = (*src)->Next();
    if (!f.ok() || !f->has_value()) break;
    const FrameAnalysis a = analyzer->Analyze((*f)->image_bgr, (*f)->index, (*f)->timestamp_s, false);
    if (!a.has_peps) continue;
    for (int i = 0; i < kPepCount; ++i) {
      out.mean[PepAt(i)] += a.peps.value[PepAt(i)];
      out.conf[PepAt(i)] += a.peps.confidence[PepAt(i)];
    }
    ++out.n;
  }
  for (int i = 0; i < kPepCount; ++i) {
    out.mean[PepAt(i)] /= std::max(1, out.n);
    out.conf[PepAt(i)] /= std::max(1, out.n);
  }
  return out;
}

TEST(StrangerNeutral, CremaNeutralBiasAndHappySignal) {
  PADFACE_REQUIRE_DATA_PATH(dir, "videos/crema-d");
  StrangerNeutralOptions population, median, stranger;
  population.identity_sd_scale = 1e-6;       // gain 0: the population average only
  median.identity_sd_scale = 1e6;            // gain 1: the clip's running median
  const std::vector<std::pair<const char*, StrangerNeutralOptions>> strategies = {
      {"population", population}, {"running median", median}, {"stranger (ours)", stranger}};
  std::map<std::string, std::map<std::string, std::pair<double, Pad>>> res;  // strategy, clip
  std::printf("CREMA-D 1001: mean |PEP| over the paper's 12, PAD of the clip-mean PEPs (grid inverse)\n");
  for (const char* clip : {"NEU", "HAP"}) {
    const std::string path = dir + "/1001_DFA_" + clip + "_XX.flv";
    for (const auto& [name, o] : strategies) {
      const ClipPeps c = MeanPeps(path, NeutralEstimator::Stranger(DefaultNeutralFacePrior(), o));
      ASSERT_GT(c.n, 40);
      double abs12 = 0;
      for (PepId id : PaperPeps()) abs12 += std::abs(c.mean[id]) / 12;
      const Pad pad = GridInverse(c.mean, c.conf);
      res[name][clip] = {abs12, pad};
      std::printf("  %s %-16s mean|PEP| %.3f  PAD (%+.2f %+.2f %+.2f)  3.2 %+.3f 3.4 %+.3f 1.1 %+.3f/%+.3f\n", clip, name,
                  abs12, pad.p, pad.a, pad.d, c.mean[PepId::k3_2], c.mean[PepId::k3_4],
                  c.mean[PepId::k1_1L], c.mean[PepId::k1_1R]);
    }
  }
  const auto p = [&](const char* s, const char* clip) { return res[s][clip].second.p; };
  // NEU: ours is less biased than the population average, in PEPs and in P.
  EXPECT_LT(res["stranger (ours)"]["NEU"].first, res["population"]["NEU"].first);
  EXPECT_LT(std::abs(p("stranger (ours)", "NEU")), std::abs(p("population", "NEU")));
  // With the JAFFE-trained model (models/pad_pep.json) the stranger neutral
  // leaves a bias of about -0.35 in P on this clip (population: -0.65; with
  // the first model -0.30 / -0.55: the PEPs are the same, the retrained
  // model reads them more strongly). The bound is the model's reading of
  // that bias, on the 0.05 grid.
  EXPECT_LT(std::abs(p("stranger (ours)", "NEU")), 0.4);
  // HAP vs NEU: ours keeps more of the happy-minus-neutral P difference than
  // the running median, which turns a held expression into "neutral".
  EXPECT_GT(p("stranger (ours)", "HAP") - p("stranger (ours)", "NEU"),
            p("running median", "HAP") - p("running median", "NEU") + 0.1);
}

}  // namespace
}  // namespace padface

namespace padface {
namespace {

// Two faces: the tracker keeps the one it follows when a larger (better
// scoring) face appears, and after a loss re-acquires the one nearest its
// last position rather than the best-scoring one.
TEST(MultipleFaces, FollowsTheSamePerson) {
  PADFACE_REQUIRE_ASTRONAUT();
  const cv::Mat photo = *ReadImageBgr(kAstronaut);
  // Face crops: A small (left), B large (right).
  const cv::Mat face = photo(cv::Rect(120, 20, 200, 240));
  cv::Mat a, b;
  cv::resize(face, a, cv::Size(), 1.0, 1.0);
  cv::resize(face, b, cv::Size(), 1.4, 1.4);
  const auto canvas = [&](bool with_a, bool with_b) {
    cv::Mat c(400, 800, CV_8UC3, cv::Scalar(40, 40, 40));
    if (with_a) a.copyTo(c(cv::Rect(60, 80, a.cols, a.rows)));
    if (with_b) b.copyTo(c(cv::Rect(480, 30, b.cols, b.rows)));
    return c;
  };
  FaceTracker& tracker = SharedTracker();
  tracker.Reset();
  int index = 0;
  const auto step = [&](const cv::Mat& img) {
    const TrackResult r = tracker.Track(img, index, index / 25.0);
    ++index;
    return r;
  };
  // The larger face scores higher on its own.
  {
    cv::Mat gray;
    cv::cvtColor(canvas(true, true), gray, cv::COLOR_BGR2GRAY);
    const auto dets = tracker.Detect(gray);
    ASSERT_EQ(dets.size(), 2u);
    ASSERT_GT(dets.front().box.cx(), 400) << "B is expected to score higher";
  }
  std::vector<double> xs;
  for (int i = 0; i < 5; ++i) {
    const TrackResult r = step(canvas(true, false));
    ASSERT_TRUE(r.landmarks_px);
    xs.push_back((*r.landmarks_px)[30].x);
  }
  for (int i = 0; i < 10; ++i) {
    const TrackResult r = step(canvas(true, true));
    ASSERT_TRUE(r.landmarks_px);
    EXPECT_LT((*r.landmarks_px)[30].x, 400) << "frame " << index - 1 << ": jumped to the other face";
  }
  const TrackResult gone = step(cv::Mat(400, 800, CV_8UC3, cv::Scalar(0, 0, 0)));
  EXPECT_EQ(gone.state, TrackState::kLost);
  const TrackResult back = step(canvas(true, true));
  EXPECT_EQ(back.state, TrackState::kReacquired);
  EXPECT_EQ(back.faces_detected, 2);
  ASSERT_TRUE(back.landmarks_px);
  EXPECT_LT((*back.landmarks_px)[30].x, 400) << "re-acquired the other face";
  // After Reset there is no identity to keep: the best-scoring face wins.
  tracker.Reset();
  index = 100;
  const TrackResult fresh = step(canvas(true, true));
  ASSERT_TRUE(fresh.landmarks_px);
  EXPECT_GT((*fresh.landmarks_px)[30].x, 400);
}

}  // namespace
}  // namespace padface
