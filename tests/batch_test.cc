// The batch runner (padface/runtime/batch.h) in-process with a stand-in for
// the per-input work (it writes one output file per input): input expansion,
// resume with the .done digests, a bad input among good ones, two jobs at
// once, the folder lock, a stop.
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <set>
#include <thread>

#include "padface/core/io.h"
#include "padface/runtime/batch.h"

namespace padface::runtime {
namespace {

namespace fs = std::filesystem;

class Batch : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("padface_batch_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_ / "in");
    out_ = (dir_ / "out").string();
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string Input(const std::string& name, const std::string& content = "frames") {
    const fs::path p = dir_ / "in" / name;
    fs::create_directories(p.parent_path());
    std::ofstream(p) << content;
    return p.string();
  }
  BatchOptions Options() {
    BatchOptions o;
    o.output_dir = out_;
    o.jobs = 1;
    o.settings = "temporal 1\n";
    o.outputs = [this](const std::string& in) {
      return std::vector<std::string>{BatchOutputPath(out_, in, ".pad.csv")};
    };
    return o;
  }
  // Writes <stem>.pad.csv; an input whose content is "bad" fails.
  BatchWork Work() {
    return [this](const std::string& in) {
      ++calls;
      BatchResult r;
      auto content = ReadFile(in);
      if (content && *content == "bad") {
        r.error = in + ": not a video";
        return r;
      }
      std::ofstream(BatchOutputPath(out_, in, ".pad.csv")) << "frame\n0\n";
      r.frames = 3;
      r.tracked = 2;
      return r;
    };
  }
  fs::path dir_;
  std::string out_;
  std::atomic<int> calls{0};
};

TEST_F(Batch, FoldersExpandToTheirVideosSortedAndImageFoldersStay) {
  Input("clips/b.mp4");
  Input("clips/a.MKV");
  Input("clips/notes.txt");
  Input("stills/1.png");
  const std::string file = Input("c.avi");
  const auto in = ExpandInputs(
      {(dir_ / "in" / "clips").string(), (dir_ / "in" / "stills").string(), file});
  EXPECT_EQ(in, (std::vector<std::string>{(dir_ / "in" / "clips" / "a.MKV").string(),
                                          (dir_ / "in" / "clips" / "b.mp4").string(),
                                          (dir_ / "in" / "stills").string(), file}));
  Status st = CheckDistinctStems({"x/a.mp4", "y/a.mkv"});
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.error().message.find("'a'"), std::string::npos);
  EXPECT_TRUE(CheckDistinctStems({"x/a.mp4", "y/b.mkv"}).ok());
}

TEST_F(Batch, ResumeSkipsWhatIsDoneAndRedoesWhatChanged) {
  const std::vector<std::string> in = {Input("a.mp4", "aaa"), Input("b.mp4", "bbb")};
  auto first = RunBatch(in, Options(), Work());
  ASSERT_TRUE(first.ok()) << first.error().message;
  EXPECT_EQ(calls, 2);
  for (const BatchResult& r : *first) {
    EXPECT_TRUE(r.error.empty()) << r.error;
    EXPECT_FALSE(r.skipped);
    EXPECT_TRUE(fs::exists(BatchOutputPath(out_, r.input, ".done")));
  }
  // Again: both skipped, the work not called.
  auto second = RunBatch(in, Options(), Work());
  ASSERT_TRUE(second.ok());
  EXPECT_EQ(calls, 2);
  EXPECT_TRUE((*second)[0].skipped && (*second)[1].skipped);
  // An output rewritten by someone else, and an input changed: those redone.
  std::ofstream(BatchOutputPath(out_, in[0], ".pad.csv")) << "cut short";
  std::ofstream(in[1]) << "bbb, re-encoded";
  auto third = RunBatch(in, Options(), Work());
  ASSERT_TRUE(third.ok());
  EXPECT_EQ(calls, 4);
  EXPECT_FALSE((*third)[0].skipped || (*third)[1].skipped);
  // Other settings redo everything; --force too.
  BatchOptions other = Options();
  other.settings = "temporal 0\n";
  ASSERT_TRUE(RunBatch(in, other, Work()).ok());
  EXPECT_EQ(calls, 6);
  other.force = true;
  ASSERT_TRUE(RunBatch(in, other, Work()).ok());
  EXPECT_EQ(calls, 8);
}

TEST_F(Batch, ABadInputAmongGoodOnesFailsAloneAndIsNotMarkedDone) {
  const std::vector<std::string> in = {Input("a.mp4"), Input("broken.mp4", "bad"),
                                       Input("c.mp4")};
  std::vector<std::string> reported;
  BatchOptions o = Options();
  o.jobs = 2;
  o.on_done = [&](const BatchResult& r, size_t finished, size_t total) {
    EXPECT_EQ(total, 3u);
    EXPECT_EQ(finished, reported.size() + 1);
    reported.push_back(r.input);
  };
  auto results = RunBatch(in, o, Work());
  ASSERT_TRUE(results.ok());
  ASSERT_EQ(results->size(), 3u);
  EXPECT_EQ(reported.size(), 3u);
  EXPECT_TRUE((*results)[0].error.empty());
  EXPECT_NE((*results)[1].error.find("broken.mp4: not a video"), std::string::npos);
  EXPECT_TRUE((*results)[2].error.empty());
  EXPECT_TRUE(fs::exists(BatchOutputPath(out_, in[0], ".done")));
  EXPECT_FALSE(fs::exists(BatchOutputPath(out_, in[1], ".done")));
  EXPECT_TRUE(fs::exists(BatchOutputPath(out_, in[2], ".done")));
  // A re-run retries only the bad one.
  calls = 0;
  o.on_done = nullptr;
  ASSERT_TRUE(RunBatch(in, o, Work()).ok());
  EXPECT_EQ(calls, 1);
}

TEST_F(Batch, TwoJobsRunTwoInputsAtOnce) {
  const std::vector<std::string> in = {Input("a.mp4"), Input("b.mp4"), Input("c.mp4"),
                                       Input("d.mp4")};
  std::mutex m;
  std::condition_variable cv;
  int running = 0, most = 0;
  std::set<std::thread::id> threads;
  BatchOptions o = Options();
  o.jobs = 2;
  auto results = RunBatch(in, o, [&](const std::string& input) {
    std::unique_lock<std::mutex> lock(m);
    threads.insert(std::this_thread::get_id());
    most = std::max(most, ++running);
    cv.notify_all();
    // Wait (bounded) for the other job to be inside its input too.
    cv.wait_for(lock, std::chrono::seconds(5), [&] { return most >= 2; });
    --running;
    BatchResult r;
    r.frames = 1;
    std::ofstream(BatchOutputPath(out_, input, ".pad.csv")) << "x";
    return r;
  });
  ASSERT_TRUE(results.ok());
  EXPECT_EQ(most, 2);
  EXPECT_EQ(threads.size(), 2u);
  for (const BatchResult& r : *results) EXPECT_TRUE(r.error.empty()) << r.error;
}

TEST_F(Batch, ASecondRunIntoTheFolderIsRefusedAndNoFramesIsAnError) {
  fs::create_directories(out_);
  const std::vector<std::string> in = {Input("a.mp4")};
  {
    auto lock = OutputLock::Acquire(out_, false);
    ASSERT_TRUE(lock.ok());
    // flock is per open file description: the runner's own Acquire conflicts.
    auto refused = RunBatch(in, Options(), Work());
    ASSERT_FALSE(refused.ok());
    EXPECT_NE(refused.error().message.find(out_), std::string::npos) << refused.error().message;
    EXPECT_EQ(calls, 0);
  }
  auto empty = RunBatch(in, Options(), [](const std::string&) { return BatchResult{}; });
  ASSERT_TRUE(empty.ok());
  EXPECT_EQ((*empty)[0].error, "no frames");
  EXPECT_FALSE(fs::exists(BatchOutputPath(out_, in[0], ".done")));
}

TEST_F(Batch, AStopLeavesTheRestNotStartedAndAnInterruptedInputNotDone) {
  const std::vector<std::string> in = {Input("a.mp4"), Input("b.mp4"), Input("c.mp4")};
  std::atomic<bool> stop{false};
  BatchOptions o = Options();
  o.stop = &stop;
  auto results = RunBatch(in, o, [&](const std::string&) {
    stop = true;  // arrives while the first input runs
    BatchResult r;
    r.frames = 2;
    r.interrupted = true;
    return r;
  });
  ASSERT_TRUE(results.ok());
  EXPECT_TRUE((*results)[0].interrupted);
  EXPECT_FALSE(fs::exists(BatchOutputPath(out_, in[0], ".done")));
  EXPECT_TRUE((*results)[1].not_started);
  EXPECT_TRUE((*results)[2].not_started);
}

// BatchSpareJobs inside `work`: an input holds at most one idle job, and the
// inputs at work plus the jobs they hold never exceed the jobs requested
// (with instant work more inputs than jobs would have been staged at once:
// -j 4 on three inputs gave each of them a spare). 0 outside the batch.
TEST_F(Batch, SpareJobsNeverExceedTheJobsRequested) {
  auto run = [&](int jobs, int inputs, int* max_busy, int* spares) {
    std::vector<std::string> in;
    for (int k = 0; k < inputs; ++k) in.push_back(Input("c" + std::to_string(k) + ".mp4"));
    std::atomic<int> busy{0}, peak{0}, held{0};
    BatchOptions o = Options();
    o.jobs = jobs;
    o.force = true;
    auto results = RunBatch(in, o, [&](const std::string& input) {
      const int spare = BatchSpareJobs();
      EXPECT_TRUE(spare == 0 || spare == 1) << spare;
      held += spare;
      const int now = busy += 1 + spare;
      for (int p = peak.load(); now > p && !peak.compare_exchange_weak(p, now);) {
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
      busy -= 1 + spare;
      BatchResult r;
      r.frames = 1;
      std::ofstream(BatchOutputPath(out_, input, ".pad.csv")) << "x";
      return r;
    });
    EXPECT_TRUE(results.ok());
    *max_busy = peak.load();
    *spares = held.load();
  };
  int busy = 0, spares = 0;
  run(1, 3, &busy, &spares);  // one job: never a spare
  EXPECT_EQ(busy, 1);
  EXPECT_EQ(spares, 0);
  run(2, 1, &busy, &spares);  // one input, two jobs: it holds the other
  EXPECT_EQ(busy, 2);
  EXPECT_EQ(spares, 1);
  for (int jobs : {2, 3, 4}) {
    run(jobs, 5, &busy, &spares);
    EXPECT_LE(busy, jobs) << "-j " << jobs;
  }
  run(4, 3, &busy, &spares);  // three inputs at once hold the one idle job between them
  EXPECT_LE(busy, 4);
  EXPECT_GE(spares, 1);
  EXPECT_EQ(BatchSpareJobs(), 0);
}

}  // namespace
}  // namespace padface::runtime
