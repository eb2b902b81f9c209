#include "padface/runtime/batch.h"

#include <fmt/core.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <mutex>
#include <thread>

#include "padface/core/io.h"

namespace padface::runtime {
namespace {

namespace fs = std::filesystem;

thread_local int spare_jobs = 0;  // BatchSpareJobs() of the input this thread runs

std::string DonePath(const BatchOptions& o, const std::string& input) {
  return BatchOutputPath(o.output_dir, input, ".done");
}

std::vector<std::string> OutputsOf(const BatchOptions& o, const std::string& input) {
  return o.outputs ? o.outputs(input) : std::vector<std::string>{};
}

// What <stem>.done records: the settings' digest, the input's and each
// output's, so a resume never trusts a stale or foreign result (another
// input with the same stem, changed settings, an output rewritten or cut
// short by another run). Fails when a file cannot be read.
Expected<std::string> DoneRecord(const BatchOptions& o, const std::string& input) {
  auto in = FileDigest(input);
  if (!in) return in.error();
  std::string r = fmt::format("settings {}\ninput {}\n", DigestHex(o.settings), *in);
  for (const std::string& out : OutputsOf(o, input)) {
    auto d = FileDigest(out);
    if (!d) return d.error();
    r += fmt::format("output {} {}\n", fs::path(out).filename().string(), *d);
  }
  return r;
}

// The bookkeeping around one input's work.
BatchResult RunOne(const BatchOptions& o, const std::string& input, const BatchWork& work) {
  if (!o.force && AlreadyDone(o, input)) {
    BatchResult r;
    r.input = input;
    r.skipped = true;
    return r;
  }
  std::error_code ec;
  fs::remove(DonePath(o, input), ec);
  BatchResult r = work(input);
  r.input = input;
  if (!r.error.empty() || r.interrupted) return r;
  if (r.frames == 0) {
    r.error = "no frames";
    return r;
  }
  std::string digests;
  if (!fs::is_directory(input, ec)) {
    auto record = DoneRecord(o, input);
    if (!record) {
      r.error = record.error().message;
      return r;
    }
    digests = *record;
  }
  if (Status st = WriteFileAtomic(
          DonePath(o, input),
          fmt::format("frames {}\ntracked {}\n{}{}", r.frames, r.tracked, o.settings, digests));
      !st)
    r.error = st.error().message;
  return r;
}

}  // namespace

std::vector<std::string> ExpandInputs(const std::vector<std::string>& inputs) {
  static const std::vector<std::string> kVideo = {".mp4",  ".avi", ".mov", ".mkv",  ".flv",
                                                  ".webm", ".m4v", ".mpg", ".mpeg", ".wmv"};
  std::vector<std::string> out;
  for (const std::string& in : inputs) {
    std::error_code ec;
    if (!fs::is_directory(in, ec)) {
      out.push_back(in);
      continue;
    }
    std::vector<std::string> videos;
    for (const auto& entry : fs::directory_iterator(in, ec)) {
      if (!entry.is_regular_file(ec)) continue;
      std::string ext = entry.path().extension().string();
      std::transform(ext.begin(), ext.end(), ext.begin(),
                     [](unsigned char c) { return std::tolower(c); });
      if (std::find(kVideo.begin(), kVideo.end(), ext) != kVideo.end())
        videos.push_back(entry.path().string());
    }
    std::sort(videos.begin(), videos.end());
    if (videos.empty()) {
      out.push_back(in);
    } else {
      out.insert(out.end(), videos.begin(), videos.end());
    }
  }
  return out;
}

Status CheckDistinctStems(const std::vector<std::string>& inputs) {
  std::vector<std::string> stems;
  for (const std::string& in : inputs) stems.push_back(fs::path(in).stem().string());
  std::sort(stems.begin(), stems.end());
  if (auto dup = std::adjacent_find(stems.begin(), stems.end()); dup != stems.end())
    return Error{"two inputs named '" + *dup +
                 "': their outputs would collide; analyse them into different -o folders"};
  return Status::Ok();
}

std::string BatchOutputPath(const std::string& output_dir, const std::string& input,
                            const std::string& suffix) {
  return (fs::path(output_dir) / (fs::path(input).stem().string() + suffix)).string();
}

bool AlreadyDone(const BatchOptions& o, const std::string& input) {
  auto done = ReadFile(DonePath(o, input));
  if (!done || done->find(o.settings) == std::string::npos) return false;
  std::error_code ec;
  if (fs::is_directory(input, ec)) return false;  // an image folder: no digest
  auto now = DoneRecord(o, input);
  return now && done->find(*now) != std::string::npos;
}


int BatchSpareJobs() { return spare_jobs; }

int BatchJobs(int requested, size_t inputs) {
  // More threads than inputs would only idle.
  const int cores = std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  return std::max(1, std::min<int>(static_cast<int>(std::min<size_t>(inputs, 1u << 20)),
                                   requested > 0 ? requested : cores));
}

Expected<std::vector<BatchResult>> RunBatch(const std::vector<std::string>& inputs,
                                            const BatchOptions& o, const BatchWork& work) {
  std::error_code ec;
  fs::create_directories(o.output_dir, ec);
  if (ec) return Error{o.output_dir + ": " + ec.message()};
  // Two runs into one folder would interleave their rows: the second refuses.
  auto folder_lock = OutputLock::Acquire(o.output_dir, false);
  if (!folder_lock) return folder_lock.error();
  const int jobs = BatchJobs(o.jobs, inputs.size());
  const int requested =
      o.jobs > 0 ? o.jobs : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  std::vector<BatchResult> results(inputs.size());
  // Jobs requested but idle: none started for want of inputs, and each
  // worker that finds no input left. An input may claim one for itself
  // (BatchSpareJobs) and gives it back when done, so the threads at work
  // never exceed the jobs requested.
  std::atomic<int> idle{requested - jobs};
  std::atomic<size_t> next{0};
  size_t finished = 0;  // guarded by `mutex`
  std::mutex mutex;
  std::vector<std::thread> pool;
  for (int j = 0; j < jobs; ++j) {
    pool.emplace_back([&] {
      for (size_t i = next++; i < inputs.size(); i = next++) {
        if (o.stop && *o.stop) {  // an input not begun is not opened, nor reported done
          results[i].input = inputs[i];
          results[i].not_started = true;
          results[i].error = "not started (interrupted)";
          continue;
        }
        int available = idle.load();
        bool claimed = false;
        while (available > 0 && !(claimed = idle.compare_exchange_weak(available, available - 1))) {
        }
        spare_jobs = claimed ? 1 : 0;
        results[i] = RunOne(o, inputs[i], work);
        spare_jobs = 0;
        if (claimed) ++idle;
        std::lock_guard<std::mutex> lock(mutex);
        ++finished;
        if (o.on_done) o.on_done(results[i], finished, inputs.size());
      }
      ++idle;  // no input left for this job: a later input may use it
    });
  }
  for (std::thread& t : pool) t.join();
  return results;
}

Expected<Shard> ParseShard(const std::string& text) {
  const auto slash = text.find('/');
  auto number = [](const std::string& t, int* out) {
    if (t.empty() || t.size() > 6 || t.find_first_not_of("0123456789") != std::string::npos)
      return false;
    *out = std::stoi(t);
    return true;
  };
  Shard s;
  if (slash == std::string::npos || !number(text.substr(0, slash), &s.k) ||
      !number(text.substr(slash + 1), &s.n))
    return Error{"'" + text + "' is not K/N (e.g. 3/16: the third of 16 shares)"};
  if (s.n < 1 || s.n > 100000 || s.k < 1 || s.k > s.n)
    return Error{"'" + text + "': need 1 <= K <= N <= 100000"};
  return s;
}

std::vector<std::string> ShardOf(const std::vector<std::string>& inputs, const Shard& shard) {
  std::vector<std::string> out;
  for (size_t i = 0; i < inputs.size(); ++i)
    if (static_cast<int>(i % static_cast<size_t>(shard.n)) == shard.k - 1) out.push_back(inputs[i]);
  return out;
}

}  // namespace padface::runtime
