// ShapeModel: the flat, cached shape predictor against dlib's own one loaded
// from the .dat (identical landmarks), the cache's life cycle (written once,
// reused, rebuilt when missing, stale, damaged or of another version; kept in
// memory when it cannot be written), bad model files, and concurrent use
// (one model shared by trackers on several threads).
#include <sys/stat.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include <iostream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "padface/capture/frame_source.h"
#include "padface/tracking/face_tracker.h"
#include "padface/tracking/shape_model.h"
#include "test_support.h"

namespace padface {
using tracking::DlibShapePredictor;
using tracking::FaceBox;
using tracking::FaceDetectorLoadInfo;
using tracking::FaceTracker;
using tracking::LoadFaceDetector;
using tracking::PixelRect;
using tracking::ShapeModel;
using tracking::ShapeModelLoadInfo;
using tracking::ShapeModelSourceName;
using tracking::TrackResult;
using tracking::TrackerOptions;
using tracking::kDefaultShapeModelPath;
namespace {

using capture::OpenFrameSource;

namespace fs = std::filesystem;
using Source = ShapeModelLoadInfo::Source;

// A fresh directory under the build's temporary directory, removed at the end.
class TempDir {
 public:
  TempDir() {
    path_ = fs::temp_directory_path() /
            ("padface_shape_test_" + std::to_string(::getpid()) + "_" + std::to_string(next_++));
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    fs::permissions(path_, fs::perms::owner_all, ec);
    fs::remove_all(path_, ec);
  }
  std::string str() const { return path_.string(); }
  fs::path path() const { return path_; }

 private:
  static inline int next_ = 0;
  fs::path path_;
};

// The first `n` frames of a clip, grey.
std::vector<cv::Mat> GreyFrames(const std::string& clip, int n) {
  std::vector<cv::Mat> out;
  auto src = OpenFrameSource(clip);
  if (!src) return out;
  while (static_cast<int>(out.size()) < n) {
    auto f = (*src)->Next();
    if (!f || !f->has_value()) break;
    cv::Mat g;
    cv::cvtColor((**f).image_bgr, g, cv::COLOR_BGR2GRAY);
    out.push_back(g);
  }
  return out;
}

// The kernel's transparent huge pages setting allows them for madvise'd
// memory ("[always]" or "[madvise]").
static bool HugePagesOffered() {
  std::ifstream f("/sys/kernel/mm/transparent_hugepage/enabled");
  std::string line;
  std::getline(f, line);
  return line.find("[always]") != std::string::npos || line.find("[madvise]") != std::string::npos;
}

TEST(ShapeModel, CachedModelGivesDlibsLandmarksExactly) {
  PADFACE_REQUIRE_DATA_PATH(clip, "videos/crema-d/1001_DFA_HAP_XX.flv");
  TempDir dir;
  auto reference = DlibShapePredictor::Load(kDefaultShapeModelPath);
  ASSERT_TRUE(reference.ok()) << reference.error().message;
  auto rebuilt = ShapeModel::Load(kDefaultShapeModelPath, dir.str());
  ASSERT_TRUE(rebuilt.ok()) << rebuilt.error().message;
  EXPECT_EQ((*rebuilt)->load_info().source, Source::kRebuilt) << (*rebuilt)->load_info().note;
  auto cached = ShapeModel::Load(kDefaultShapeModelPath, dir.str());
  ASSERT_TRUE(cached.ok()) << cached.error().message;
  EXPECT_EQ((*cached)->load_info().source, Source::kCache) << (*cached)->load_info().note;
  // Where the kernel offers transparent huge pages for madvise'd memory the
  // cache is read into them (else mapped); the predictions below compare
  // both loads from the cache with dlib's.
  EXPECT_EQ((*cached)->load_info().huge_pages, HugePagesOffered());
  EXPECT_EQ((*rebuilt)->load_info().huge_pages, HugePagesOffered());
  EXPECT_FALSE((*rebuilt)->load_info().cache_path.empty());
  auto memory = ShapeModel::Load(kDefaultShapeModelPath, "");
  ASSERT_TRUE(memory.ok()) << memory.error().message;
  EXPECT_EQ((*memory)->load_info().source, Source::kMemory);
  std::printf("shape model load: rebuilt %.2f s, from the cache %.3f s, no cache %.2f s\n",
              (*rebuilt)->load_info().seconds, (*cached)->load_info().seconds,
              (*memory)->load_info().seconds);

  // Real faces at the detector's box, boxes jittered in position and size
  // (the cascade visits other pixels and leaves), boxes partly outside the
  // image (dlib reads 0 there) and a pure-noise image.
  std::vector<cv::Mat> frames = GreyFrames(clip, 12);
  ASSERT_FALSE(frames.empty());
  auto tracker = FaceTracker::Create();
  ASSERT_TRUE(tracker.ok()) << tracker.error().message;
  const auto dets = tracker->Detect(frames[0]);
  ASSERT_FALSE(dets.empty());
  const FaceBox face = dets.front().box;
  cv::Mat noise(240, 320, CV_8UC1);
  cv::randu(noise, 0, 256);
  frames.push_back(noise);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> jitter(-0.25, 0.25);
  int compared = 0, differing = 0;
  for (const cv::Mat& g : frames) {
    for (int k = 0; k < 20; ++k) {
      const double w = face.width * (1 + (k == 0 ? 0 : jitter(rng)));
      const double x = face.left + (k == 0 ? 0 : jitter(rng) * face.width) - (k == 19 ? face.left + w / 2 : 0);
      const double y = face.top + (k == 0 ? 0 : jitter(rng) * face.width);
      const PixelRect r{std::lround(x), std::lround(y), std::lround(x + w) - 1, std::lround(y + w) - 1};
      const Landmarks68 want = reference->Predict(g, r);
      for (const auto* model : {&*rebuilt, &*cached, &*memory}) {
        const Landmarks68 got = (*model)->Predict(g, r);
        ++compared;
        for (int i = 0; i < kLandmarkCount; ++i) {
          if (got[i].x != want[i].x || got[i].y != want[i].y) {
            ++differing;
            break;
          }
        }
      }
    }
  }
  std::printf("%d predictions compared with dlib's, %d differ\n", compared, differing);
  EXPECT_EQ(differing, 0);
}

TEST(ShapeModel, CacheRebuiltWhenMissingStaleDamagedOrOfAnotherVersion) {
  TempDir dir;
  // A private copy of the .dat, so that it can be changed.
  const std::string dat = (dir.path() / "shape_predictor_68_face_landmarks.dat").string();
  fs::copy_file(kDefaultShapeModelPath, dat);
  const std::string cache_dir = (dir.path() / "cache").string();
  const auto load = [&](Source want, const std::string& note_has) {
    auto m = ShapeModel::Load(dat, cache_dir);
    ASSERT_TRUE(m.ok()) << m.error().message;
    EXPECT_EQ((*m)->load_info().source, want)
        << ShapeModelSourceName((*m)->load_info().source) << ": " << (*m)->load_info().note;
    EXPECT_NE((*m)->load_info().note.find(note_has), std::string::npos) << (*m)->load_info().note;
  };
  // A cache of another format version of the same .dat: removed once this
  // version's is written.
  load(Source::kRebuilt, "no cache yet");
  std::vector<fs::path> first;
  for (const auto& e : fs::directory_iterator(cache_dir)) first.push_back(e.path());
  ASSERT_EQ(first.size(), 1u);
  std::string older = first[0].string();
  older.replace(older.rfind(".v"), 3, ".v1");
  std::ofstream(older) << "an old format";
  fs::remove(first[0]);
  load(Source::kRebuilt, "no cache yet");
  EXPECT_FALSE(fs::exists(older)) << older;
  load(Source::kCache, "");
  std::vector<fs::path> caches;
  for (const auto& e : fs::directory_iterator(cache_dir)) {
    // (and perhaps its .verified record: CachePayloadHashedOnceWhileUnchanged)
    if (e.path().extension() != ".verified") caches.push_back(e.path());
  }
  ASSERT_EQ(caches.size(), 1u) << "one cache file, no temporary left";
  const fs::path cache = caches[0];
  EXPECT_NE(cache.filename().string().find("shape_predictor_68_face_landmarks-"), std::string::npos);
  const auto poke = [&](std::streamoff at, char value) {
    std::fstream f(cache, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(at);
    f.put(value);
  };
  poke(fs::file_size(cache) - 5, 0x55);  // a leaf value
  load(Source::kRebuilt, "damaged");
  poke(8, 99);  // the format version
  load(Source::kRebuilt, "format version 99");
  fs::resize_file(cache, 1000);
  load(Source::kRebuilt, "size does not match");
  const auto changed_at = std::chrono::steady_clock::now();
  {  // the .dat changes (dlib ignores what follows the model): stale
    std::ofstream(dat, std::ios::app | std::ios::binary) << '\n';
  }
  load(Source::kRebuilt, "stale");
  const auto hashed = [&] {
    auto m = ShapeModel::Load(dat, cache_dir);
    EXPECT_TRUE(m.ok());
    return m.ok() && (*m)->load_info().source_hashed;
  };
  // Just changed (within 2 s): its identity is not trusted, it is hashed
  // again; once it has been still for 2 s the cache is stamped and the .dat
  // no longer read.
  // (A machine so loaded that the rebuild above took most of the 2 s cannot
  // show the window: then only the part after it is checked.)
  if (std::chrono::steady_clock::now() - changed_at < std::chrono::milliseconds(1500))
    EXPECT_TRUE(hashed()) << "a .dat changed within the last 2 s is hashed at every load";
  else
    std::cout << "note: the rebuild took over 1.5 s; the 2 s window not checked\n";
  std::this_thread::sleep_for(std::chrono::milliseconds(2100));
  load(Source::kCache, "re-stamped");
  EXPECT_FALSE(hashed()) << "a valid cache of an untouched .dat does not read the .dat";
  {  // the same size, one byte changed: the identity changed, so it is hashed: stale
    std::fstream f(dat, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(static_cast<std::streamoff>(fs::file_size(dat)) - 1);
    f.put(' ');
  }
  load(Source::kRebuilt, "stale");
  // Touched, bytes unchanged: hashed, the cache kept and (once the .dat has
  // been still for 2 s) re-stamped; the next load reads the .dat no more.
  fs::last_write_time(dat, fs::last_write_time(dat) - std::chrono::hours(1));
  EXPECT_TRUE(hashed());
  std::this_thread::sleep_for(std::chrono::milliseconds(2100));
  load(Source::kCache, "re-stamped");
  EXPECT_FALSE(hashed());
  {
    auto m = ShapeModel::Load(dat, cache_dir);
    ASSERT_TRUE(m.ok());
    EXPECT_EQ((*m)->load_info().note, "");
  }
}

// The cache's own payload hash (66 MB) is taken once per cache file: a load
// that hashed it right records the cache's identity in <cache>.verified
// (unless the cache is under 2 s old), later loads of the unchanged file
// skip the hash; a changed cache (its times move) is hashed again and found
// damaged; a record of another identity or a garbled one is not trusted.
TEST(ShapeModel, CachePayloadHashedOnceWhileUnchanged) {
  TempDir dir;
  const std::string cache_dir = (dir.path() / "cache").string();
  const auto load = [&](Source want) {
    auto m = ShapeModel::Load(kDefaultShapeModelPath, cache_dir);
    EXPECT_TRUE(m.ok());
    if (!m.ok()) return ShapeModelLoadInfo{};
    EXPECT_EQ((*m)->load_info().source, want) << (*m)->load_info().note;
    return (*m)->load_info();
  };
  const ShapeModelLoadInfo built = load(Source::kRebuilt);
  EXPECT_TRUE(built.payload_hashed);
  const fs::path verified = built.cache_path + ".verified";
  EXPECT_FALSE(fs::exists(verified)) << "a cache just written is not recorded";
  std::this_thread::sleep_for(std::chrono::milliseconds(2100));
  EXPECT_TRUE(load(Source::kCache).payload_hashed);
  ASSERT_TRUE(fs::exists(verified));
  const ShapeModelLoadInfo trusted = load(Source::kCache);
  EXPECT_FALSE(trusted.payload_hashed);
  EXPECT_EQ(trusted.note, "");
  EXPECT_FALSE(load(Source::kCache).payload_hashed);
  {  // a garbled record: hashed again (and recorded again)
    std::ofstream(verified) << "padface-shape-verified 2 0 0 0 0 0 0000000000000000\n";
  }
  EXPECT_TRUE(load(Source::kCache).payload_hashed);
  EXPECT_FALSE(load(Source::kCache).payload_hashed);
  {  // a leaf value changed: the cache's times move, so it is hashed: damaged
    std::fstream f(built.cache_path, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(static_cast<std::streamoff>(fs::file_size(built.cache_path)) - 5);
    f.put(0x55);
  }
  const ShapeModelLoadInfo damaged = load(Source::kRebuilt);
  EXPECT_NE(damaged.note.find("damaged"), std::string::npos) << damaged.note;
}

TEST(ShapeModel, UnwritableCacheDirectoryKeepsTheModelInMemory) {
  if (::geteuid() == 0) {
    // root writes anywhere: a regular file where the directory should be.
    TempDir dir;
    const std::string not_a_dir = (dir.path() / "file").string();
    std::ofstream(not_a_dir) << "x";
    auto m = ShapeModel::Load(kDefaultShapeModelPath, not_a_dir);
    ASSERT_TRUE(m.ok()) << m.error().message;
    EXPECT_EQ((*m)->load_info().source, Source::kMemory);
    EXPECT_NE((*m)->load_info().note.find("not cached"), std::string::npos) << (*m)->load_info().note;
    return;
  }
  TempDir dir;
  fs::permissions(dir.path(), fs::perms::owner_read | fs::perms::owner_exec);
  auto m = ShapeModel::Load(kDefaultShapeModelPath, dir.str());
  ASSERT_TRUE(m.ok()) << m.error().message;
  EXPECT_EQ((*m)->load_info().source, Source::kMemory);
}

TEST(ShapeModel, BadModelFilesFailNamingTheFile) {
  TempDir dir;
  const std::string missing = dir.str() + "/missing.dat";
  auto a = ShapeModel::Load(missing, dir.str());
  ASSERT_FALSE(a.ok());
  EXPECT_NE(a.error().message.find(missing), std::string::npos) << a.error().message;
  EXPECT_NE(a.error().message.find("not found"), std::string::npos) << a.error().message;
  const std::string text = dir.str() + "/text.dat";
  std::ofstream(text) << "not a model\n";
  auto b = ShapeModel::Load(text, dir.str());
  ASSERT_FALSE(b.ok());
  EXPECT_NE(b.error().message.find(text + ": not a dlib shape predictor"), std::string::npos)
      << b.error().message;
  auto t = FaceTracker::Create([&] {
    TrackerOptions o;
    o.shape_model_path = text;
    return o;
  }());
  ASSERT_FALSE(t.ok());
  EXPECT_NE(t.error().message.find(text), std::string::npos) << t.error().message;
}

TEST(ShapeModel, SharedOncePerProcessAndUsedByManyThreadsAtOnce) {
  PADFACE_REQUIRE_DATA_PATH(clip, "videos/crema-d/1001_DFA_ANG_XX.flv");
  // Shared() from several threads at once: one load, one object.
  std::vector<std::shared_ptr<const ShapeModel>> got(4);
  {
    std::vector<std::thread> ts;
    for (size_t k = 0; k < got.size(); ++k) {
      ts.emplace_back([&, k] {
        auto m = ShapeModel::Shared(kDefaultShapeModelPath);
        if (m) got[k] = *m;
      });
    }
    for (auto& t : ts) t.join();
  }
  for (const auto& m : got) {
    ASSERT_NE(m, nullptr);
    EXPECT_EQ(m.get(), got[0].get());
  }
  // Trackers on four threads, one model: every thread's landmarks equal the
  // ones of a tracker run alone.
  std::vector<cv::Mat> frames = GreyFrames(clip, 40);
  ASSERT_GE(frames.size(), 20u);
  const auto track_all = [&](std::vector<Landmarks68>* out) {
    auto tracker = FaceTracker::Create(TrackerOptions{}, got[0]);
    if (!tracker) return;
    for (size_t i = 0; i < frames.size(); ++i) {
      const TrackResult r = tracker->Track(frames[i], static_cast<int>(i), i / 30.0);
      out->push_back(r.landmarks_px.value_or(Landmarks68{}));
    }
  };
  std::vector<Landmarks68> alone;
  track_all(&alone);
  ASSERT_EQ(alone.size(), frames.size());
  std::vector<std::vector<Landmarks68>> parallel(4);
  {
    std::vector<std::thread> ts;
    for (auto& p : parallel) ts.emplace_back(track_all, &p);
    for (auto& t : ts) t.join();
  }
  for (const auto& p : parallel) {
    ASSERT_EQ(p.size(), alone.size());
    for (size_t i = 0; i < p.size(); ++i) {
      for (int k = 0; k < kLandmarkCount; ++k) {
        ASSERT_EQ(p[i][k].x, alone[i][k].x) << "frame " << i << " landmark " << k;
        ASSERT_EQ(p[i][k].y, alone[i][k].y) << "frame " << i << " landmark " << k;
      }
    }
  }
}

TEST(FaceDetectorCache, WrittenOnceThenReadBackAsTheSameDetector) {
  TempDir dir;
  const FaceDetectorLoadInfo decoded = LoadFaceDetector(dir.str());
  EXPECT_FALSE(decoded.from_cache);
  ASSERT_TRUE(fs::exists(decoded.cache_path)) << decoded.cache_path;
  const FaceDetectorLoadInfo cached = LoadFaceDetector(dir.str());
  EXPECT_TRUE(cached.from_cache);
  EXPECT_EQ(cached.serialized, decoded.serialized) << "the cached detector differs from dlib's";
  std::printf("face detector load: decoded by dlib %.3f s, from the cache %.3f s\n",
              decoded.seconds, cached.seconds);
  {  // damaged: decoded again and rewritten
    std::fstream f(cached.cache_path, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(static_cast<std::streamoff>(fs::file_size(cached.cache_path) / 2));
    f.put('\x5a');
  }
  const FaceDetectorLoadInfo redone = LoadFaceDetector(dir.str());
  EXPECT_FALSE(redone.from_cache);
  EXPECT_EQ(redone.serialized, decoded.serialized);
  EXPECT_TRUE(LoadFaceDetector(dir.str()).from_cache);
  const FaceDetectorLoadInfo none = LoadFaceDetector("");
  EXPECT_FALSE(none.from_cache);
  EXPECT_TRUE(none.cache_path.empty());
  EXPECT_EQ(none.serialized, decoded.serialized);
}

}  // namespace
}  // namespace padface
