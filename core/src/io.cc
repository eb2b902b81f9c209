#include "padface/core/io.h"

#include <atomic>
#include <cerrno>
#include <climits>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

namespace padface {
namespace {

namespace fs = std::filesystem;

std::string Reason() { return std::strerror(errno); }

// Writes all of `data` to `fd`, retrying on EINTR and short writes.
bool WriteAll(int fd, std::string_view data) {
  size_t done = 0;
  while (done < data.size()) {
    const ssize_t n = ::write(fd, data.data() + done, data.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    if (n == 0) {
      errno = EIO;
      return false;
    }
    done += static_cast<size_t>(n);
  }
  return true;
}

// /dev/stdout and /proc/self/fd/N name descriptors (and may resolve to a
// regular file): such paths are always written in place.
bool UnderDevOrProc(const std::string& path) {
  return path.rfind("/dev/", 0) == 0 || path.rfind("/proc/", 0) == 0;
}

// The file a path finally names: a symlink's target (followed to the end;
// a dangling link names its own path), else the path itself.
std::string ResolveTarget(const std::string& path) {
  if (UnderDevOrProc(path)) return path;
  struct stat lst;
  if (::lstat(path.c_str(), &lst) != 0 || !S_ISLNK(lst.st_mode)) return path;
  char buf[PATH_MAX];
  if (::realpath(path.c_str(), buf) != nullptr) return buf;
  return path;
}

// Why a file cannot be created in the folder of `target`, or "" when it can.
std::string CannotCreateIn(const std::string& target) {
  const fs::path p(target);
  const std::string name = p.filename().string();
  if (name.size() > NAME_MAX) {
    return "file name too long (" + std::to_string(name.size()) + " bytes; at most " +
           std::to_string(NAME_MAX) + ")";
  }
  const std::string dir = p.has_parent_path() ? p.parent_path().string() : ".";
  struct stat st;
  if (::stat(dir.c_str(), &st) != 0) return "folder " + dir + ": " + Reason();
  if (!S_ISDIR(st.st_mode)) return dir + " is not a folder";
  if (::access(dir.c_str(), W_OK) != 0) return "folder " + dir + " is not writable: " + Reason();
  return "";
}

// The process's umask, read without changing it: umask(2) can only be read
// by setting it, and setting it to 0 for a moment would give a file that
// another thread (a batch job) creates in that moment mode 0666. Linux
// reports it in /proc/self/status ("Umask:", since 4.7); without that line
// it is set and restored, as before.
mode_t ProcessUmask() {
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line)) {
    if (line.rfind("Umask:", 0) == 0) return static_cast<mode_t>(std::stoul(line.substr(6), nullptr, 8));
  }
  const mode_t m = ::umask(0);
  ::umask(m);
  return m;
}

// The mode a new file gets from open(..., 0666) under the process's umask.
mode_t DefaultMode() { return 0666 & ~ProcessUmask(); }

std::string TempPathFor(const std::string& target) {
  static std::atomic<int> counter{0};  // batch jobs write files concurrently
  const fs::path p(target);
  const std::string dir = p.has_parent_path() ? p.parent_path().string() + "/" : "";
  // Short, so that a name near NAME_MAX still fits: ".<stem>.<pid>-<n>.tmp<ext>".
  std::string stem = p.stem().string();
  const std::string ext = p.extension().string();
  const std::string tag = "." + std::to_string(::getpid()) + "-" + std::to_string(++counter);
  const size_t room = NAME_MAX - std::min<size_t>(NAME_MAX, 1 + tag.size() + 4 + ext.size());
  if (stem.size() > room) stem.resize(room);
  return dir + "." + stem + tag + ".tmp" + ext;
}

bool FsyncPath(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY);
  if (fd < 0) return false;
  const bool ok = ::fsync(fd) == 0;
  const int saved = errno;
  ::close(fd);
  errno = saved;
  return ok;
}

constexpr uint64_t kFnvOffset = 1469598103934665603ull, kFnvPrime = 1099511628211ull;
uint64_t Fnv(uint64_t h, std::string_view data) {
  for (unsigned char c : data) {
    h ^= c;
    h *= kFnvPrime;
  }
  return h;
}
std::string Hex(uint64_t h) {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

// Reads a file in chunks, handing each to `f`; fails naming the path and the
// reason (a folder, a missing file, a read error).
Status ForEachChunk(const std::string& path, const std::function<void(std::string_view)>& f) {
  struct stat st;
  if (::stat(path.c_str(), &st) != 0) return Error{path + ": cannot open for reading: " + Reason()};
  if (S_ISDIR(st.st_mode)) return Error{path + ": is a folder, not a file"};
  const int fd = ::open(path.c_str(), O_RDONLY);
  if (fd < 0) return Error{path + ": cannot open for reading: " + Reason()};
  std::string buf(1 << 20, '\0');
  for (;;) {
    const ssize_t n = ::read(fd, buf.data(), buf.size());
    if (n < 0) {
      if (errno == EINTR) continue;
      const std::string why = Reason();
      ::close(fd);
      return Error{path + ": read error: " + why};
    }
    if (n == 0) break;
    f(std::string_view(buf.data(), static_cast<size_t>(n)));
  }
  ::close(fd);
  return Status::Ok();
}

}  // namespace

Expected<std::string> ReadFile(const std::string& path) {
  std::string out;
  if (Status st = ForEachChunk(path, [&](std::string_view c) { out.append(c); }); !st)
    return st.error();
  return out;
}

bool SameFile(const std::string& a, const std::string& b) {
  struct stat sa, sb;
  if (::stat(a.c_str(), &sa) != 0 || ::stat(b.c_str(), &sb) != 0) return false;
  return sa.st_dev == sb.st_dev && sa.st_ino == sb.st_ino;
}

Status CheckOutputNotInput(const std::string& output, const std::string& option,
                           const std::vector<std::string>& inputs) {
  if (output.empty() || output == "-") return Status::Ok();
  for (const std::string& in : inputs) {
    if (SameFile(output, in)) {
      return Error{option + " " + output + ": is the input " + in +
                   " (the same file); writing it would destroy the input: choose another "
                   "output path"};
    }
  }
  return Status::Ok();
}

Status WriteFileAtomic(const std::string& path, const std::string& contents) {
  // /dev/stdout may name a regular file (a shell redirection): write to the
  // descriptor, never through a temporary file renamed over /dev/stdout.
  if (path == "-" || path == "/dev/stdout" || path == "/proc/self/fd/1") {
    std::cout.flush();
    std::fflush(stdout);
    if (!WriteAll(STDOUT_FILENO, contents)) return Error{"stdout: write failed: " + Reason()};
    return Status::Ok();
  }
  const std::string target = ResolveTarget(path);
  struct stat st;
  const bool exists = ::stat(target.c_str(), &st) == 0;
  if (exists && S_ISDIR(st.st_mode)) return Error{path + ": is a folder, not a file"};
  if (exists && (!S_ISREG(st.st_mode) || UnderDevOrProc(target))) {
    // A device, FIFO or descriptor path: written in place, never replaced.
    const int fd = ::open(target.c_str(), O_WRONLY | O_TRUNC);
    if (fd < 0) return Error{path + ": cannot open for writing: " + Reason()};
    const bool ok = WriteAll(fd, contents);
    const std::string why = ok ? "" : Reason();
    if (::close(fd) != 0 && ok) return Error{path + ": close failed: " + Reason()};
    if (!ok) return Error{path + ": write failed: " + why};
    return Status::Ok();
  }
  if (const std::string why = CannotCreateIn(target); !why.empty())
    return Error{path + ": cannot write: " + why};
  const std::string tmp = TempPathFor(target);
  const mode_t mode = exists ? (st.st_mode & 07777) : DefaultMode();
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL, 0600);
  if (fd < 0) return Error{path + ": cannot write: " + Reason()};
  auto fail = [&](const std::string& what) {
    const std::string why = Reason();
    ::close(fd);
    ::unlink(tmp.c_str());
    return Error{path + ": " + what + ": " + why};
  };
  if (!WriteAll(fd, contents)) return fail("write failed");
  if (::fchmod(fd, mode) != 0) return fail("cannot set permissions");
  if (::fsync(fd) != 0) return fail("flush failed");
  if (::close(fd) != 0) {
    const std::string why = Reason();
    ::unlink(tmp.c_str());
    return Error{path + ": close failed: " + why};
  }
  if (std::rename(tmp.c_str(), target.c_str()) != 0) {
    const std::string why = Reason();
    ::unlink(tmp.c_str());
    return Error{path + ": rename failed: " + why};
  }
  return Status::Ok();
}

// ---------------------------------------------------------------------------

Expected<AtomicOutput> AtomicOutput::Begin(const std::string& path) {
  if (path == "-") return Error{path + ": this output cannot go to stdout; give a file path"};
  AtomicOutput out;
  out.target_ = ResolveTarget(path);
  struct stat st;
  if (::stat(out.target_.c_str(), &st) == 0) {
    if (S_ISDIR(st.st_mode)) return Error{path + ": is a folder, not a file"};
    if (!S_ISREG(st.st_mode) || UnderDevOrProc(out.target_)) {
      out.in_place_ = true;
      out.write_path_ = out.target_;
      return out;
    }
  }
  if (const std::string why = CannotCreateIn(out.target_); !why.empty())
    return Error{path + ": cannot write: " + why};
  out.write_path_ = TempPathFor(out.target_);
  return out;
}

AtomicOutput::AtomicOutput(AtomicOutput&& o) noexcept
    : target_(std::move(o.target_)),
      write_path_(std::move(o.write_path_)),
      in_place_(o.in_place_),
      done_(o.done_) {
  o.done_ = true;
}

AtomicOutput& AtomicOutput::operator=(AtomicOutput&& o) noexcept {
  if (this != &o) {
    Abort();
    target_ = std::move(o.target_);
    write_path_ = std::move(o.write_path_);
    in_place_ = o.in_place_;
    done_ = o.done_;
    o.done_ = true;
  }
  return *this;
}

AtomicOutput::~AtomicOutput() { Abort(); }

void AtomicOutput::Abort() {
  if (done_) return;
  done_ = true;
  if (!in_place_ && !write_path_.empty()) ::unlink(write_path_.c_str());
}

Status AtomicOutput::Commit() {
  if (done_) return Error{target_ + ": already committed or abandoned"};
  if (in_place_) {
    done_ = true;
    return Status::Ok();
  }
  struct stat st;
  if (::stat(write_path_.c_str(), &st) != 0) {
    const std::string why = Reason();
    Abort();
    return Error{target_ + ": the writer produced no file: " + why};
  }
  if (st.st_size == 0) {
    Abort();
    return Error{target_ + ": the writer produced an empty file (disk full?)"};
  }
  if (!FsyncPath(write_path_)) {
    const std::string why = Reason();
    Abort();
    return Error{target_ + ": flush failed: " + why};
  }
  if (std::rename(write_path_.c_str(), target_.c_str()) != 0) {
    const std::string why = Reason();
    Abort();
    return Error{target_ + ": rename failed: " + why};
  }
  done_ = true;
  return Status::Ok();
}

// ---------------------------------------------------------------------------

Status FlushStdout() {
  std::cout.flush();
  errno = 0;
  const bool flushed = std::fflush(stdout) == 0;
  const std::string why = errno ? Reason() : "write error";
  if (!flushed || std::ferror(stdout) || !std::cout) return Error{"stdout: write failed: " + why};
  return Status::Ok();
}

// ---------------------------------------------------------------------------

Expected<OutputLock> OutputLock::Acquire(const std::string& dir, bool wait) {
  const std::string path = (fs::path(dir) / ".padface.lock").string();
  OutputLock lock;
  lock.fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (lock.fd_ < 0) return Error{path + ": cannot create the lock file: " + Reason()};
  while (::flock(lock.fd_, LOCK_EX | (wait ? 0 : LOCK_NB)) != 0) {
    if (errno == EINTR) continue;
    if (errno == EWOULDBLOCK) {
      char buf[32] = {0};
      const ssize_t n = ::pread(lock.fd_, buf, sizeof buf - 1, 0);
      const std::string pid = n > 0 ? std::string(buf, static_cast<size_t>(n)) : "?";
      return Error{dir + ": another padface process (pid " + std::string(pid.c_str()) +
                   ") is writing this folder (lock " + path +
                   "); wait for it to finish or choose another output folder"};
    }
    return Error{path + ": cannot lock: " + Reason()};
  }
  const std::string pid = std::to_string(::getpid());
  if (::ftruncate(lock.fd_, 0) != 0 || ::pwrite(lock.fd_, pid.data(), pid.size(), 0) < 0)
    return Error{path + ": cannot write the lock file: " + Reason()};
  return lock;
}

OutputLock::OutputLock(OutputLock&& o) noexcept : fd_(o.fd_) { o.fd_ = -1; }

OutputLock& OutputLock::operator=(OutputLock&& o) noexcept {
  if (this != &o) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = o.fd_;
    o.fd_ = -1;
  }
  return *this;
}

OutputLock::~OutputLock() {
  if (fd_ >= 0) ::close(fd_);  // releases the flock
}

// ---------------------------------------------------------------------------

std::string DigestHex(std::string_view data) { return Hex(Fnv(kFnvOffset, data)); }

Expected<std::string> FileDigest(const std::string& path) {
  uint64_t h = kFnvOffset;
  if (Status st = ForEachChunk(path, [&](std::string_view c) { h = Fnv(h, c); }); !st)
    return st.error();
  return Hex(h);
}

}  // namespace padface
