#pragma once
// File helpers and the output policy every padface command follows.
//
// The policy (README, Reliability):
//   - an output path that resolves to an input (same device and inode) is
//     refused (CheckOutputNotInput);
//   - an existing file is never removed before the new one is complete: files
//     are written beside their target and renamed over it once flushed
//     (WriteFileAtomic, AtomicOutput);
//   - a non-regular output path (a device such as /dev/null or /dev/stdout, a
//     FIFO, or "-" for stdout) is written in place, never renamed over; a
//     symlink stays a symlink (its target is replaced);
//   - every write, flush and close is checked, stdout included (FlushStdout).
//
// THREAD SAFETY: the functions are reentrant; an AtomicOutput or OutputLock
// has a single owner.

#include <string>
#include <string_view>
#include <vector>

#include "padface/core/status.h"

namespace padface {

// Reads a whole file; fails with a message naming the path and the reason
// (a folder, a missing file, a read error).
Expected<std::string> ReadFile(const std::string& path);

// True when both paths exist and name the same file (same device and inode;
// symlinks followed).
bool SameFile(const std::string& a, const std::string& b);

// Refuses an output that resolves to one of `inputs`: "OPTION PATH: is the
// input INPUT; choose another output path". `option` names the flag ("-o").
Status CheckOutputNotInput(const std::string& output, const std::string& option,
                           const std::vector<std::string>& inputs);

// Writes `contents` to `path` following the policy above: a regular file (or
// a new one) through a temporary file beside it, fsync and rename; a symlink's
// target the same way; "-" to stdout; a device or FIFO in place. Fails with a
// message naming the path and the system's reason.
Status WriteFileAtomic(const std::string& path, const std::string& contents);

// A file written by a library that wants a path (a video writer): write to
// write_path(), then Commit() renames it over the target (or, for a
// non-regular target, the writer wrote in place). Destroyed without Commit()
// the partial file is removed and the target is untouched.
class AtomicOutput {
 public:
  // Ensures: write_path() is in the target's folder and keeps its extension
  // (libraries choose the container by it). Fails when the folder is missing
  // or not writable, or the name is too long, with the reason.
  static Expected<AtomicOutput> Begin(const std::string& path);
  AtomicOutput(AtomicOutput&& other) noexcept;
  AtomicOutput& operator=(AtomicOutput&& other) noexcept;
  AtomicOutput(const AtomicOutput&) = delete;
  AtomicOutput& operator=(const AtomicOutput&) = delete;
  ~AtomicOutput();

  const std::string& write_path() const { return write_path_; }
  const std::string& target() const { return target_; }
  // Requires: the writer has closed write_path(). Checks the file is not
  // empty, fsyncs and renames it over the target.
  Status Commit();
  // Removes the partial file (also done by the destructor before Commit()).
  void Abort();

 private:
  AtomicOutput() = default;
  std::string target_, write_path_;
  bool in_place_ = false, done_ = false;
};

// Flushes stdout (C and C++ streams) and reports a write error on it (a full
// disk, a closed pipe) as an Error naming stdout and the reason.
Status FlushStdout();

// An advisory lock (flock) on DIR/.padface.lock: two processes writing one
// output folder do not interleave. Released by the destructor.
class OutputLock {
 public:
  // Fails at once (wait = false) when another process holds the lock, with a
  // message naming the folder and that process's pid; waits with wait = true.
  static Expected<OutputLock> Acquire(const std::string& dir, bool wait);
  OutputLock(OutputLock&& other) noexcept;
  OutputLock& operator=(OutputLock&& other) noexcept;
  OutputLock(const OutputLock&) = delete;
  OutputLock& operator=(const OutputLock&) = delete;
  ~OutputLock();

 private:
  OutputLock() = default;
  int fd_ = -1;
};

// A 64-bit FNV-1a digest as 16 hex digits (to detect a changed or foreign
// file, not an adversary).
std::string DigestHex(std::string_view data);
// The digest of a file's bytes; fails with the reason when it cannot be read.
Expected<std::string> FileDigest(const std::string& path);

}  // namespace padface
