#pragma once
// Mailbox<T>: a single-slot hand-over between two threads where the newest
// value wins. Put() replaces a value the reader has not taken yet (that
// value is dropped and counted); Take() waits for a value, up to a timeout.
// Close() wakes the reader for good (Take() then returns what is left, then
// nullopt). This is how the puppeteer engine's capture, processing and render
// threads hand frames on without stalling each other: a slow stage sees the
// newest frame, never a backlog.
// THREAD SAFETY: any number of threads may call any member.

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <optional>
#include <utility>

namespace padface::runtime {

template <typename T>
class Mailbox {
 public:
  // Stores `value`; returns true when it replaced an untaken one (a drop).
  bool Put(T value) {
    bool replaced;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      replaced = slot_.has_value();
      if (replaced) ++dropped_;
      slot_ = std::move(value);
      ++put_;
    }
    ready_.notify_one();
    return replaced;
  }
  // The newest value, waiting up to `timeout` for one; nullopt on timeout or
  // when closed and empty.
  std::optional<T> Take(std::chrono::milliseconds timeout) {
    std::unique_lock<std::mutex> lock(mutex_);
    ready_.wait_for(lock, timeout, [&] { return slot_.has_value() || closed_; });
    std::optional<T> out = std::move(slot_);
    slot_.reset();
    return out;
  }
  // The value if there is one, without waiting.
  std::optional<T> TryTake() { return Take(std::chrono::milliseconds(0)); }
  void Close() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      closed_ = true;
    }
    ready_.notify_all();
  }
  bool closed() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return closed_;
  }
  // Values replaced before anyone took them.
  uint64_t dropped() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return dropped_;
  }
  uint64_t put_count() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return put_;
  }

 private:
  mutable std::mutex mutex_;
  std::condition_variable ready_;
  std::optional<T> slot_;
  bool closed_ = false;
  uint64_t dropped_ = 0, put_ = 0;
};

}  // namespace padface::runtime
