// ShapeModel: dlib's shape predictor in one flat, memory-mapped block. Includes
// only dlib's shape-predictor header (not the HOG detector), so this unit
// compiles in a few seconds; it gets the same -O3/AVX2 flags as
// face_tracker.cc (tracking/CMakeLists.txt) so dlib's feature extraction is
// compiled identically to the predictor it replaces.
#include "padface/tracking/shape_model.h"

#include "hash64.h"

#include <dlib/image_processing/shape_predictor.h>
#include <dlib/opencv/cv_image.h>
#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

namespace padface::tracking {

const char* ShapeModelSourceName(ShapeModelLoadInfo::Source s) {
  switch (s) {
    case ShapeModelLoadInfo::Source::kCache:
      return "cache";
    case ShapeModelLoadInfo::Source::kRebuilt:
      return "rebuilt";
    case ShapeModelLoadInfo::Source::kMemory:
      return "memory";
  }
  return "?";
}

namespace {

// dlib::shape_predictor keeps its trained data private and has no accessors.
// Naming a private member in an explicit instantiation is not access-checked
// (C++17 [temp.explicit]/14), which lets this unit read the four members to
// write the cache; nothing else touches dlib's internals.
template <typename Tag, typename Tag::type Member>
struct PrivateMember {
  friend typename Tag::type Get(Tag) { return Member; }
};
struct InitialShapeTag {
  using type = dlib::matrix<float, 0, 1> dlib::shape_predictor::*;
  friend type Get(InitialShapeTag);
};
struct ForestsTag {
  using type = std::vector<std::vector<dlib::impl::regression_tree>> dlib::shape_predictor::*;
  friend type Get(ForestsTag);
};
struct AnchorsTag {
  using type = std::vector<std::vector<unsigned long>> dlib::shape_predictor::*;
  friend type Get(AnchorsTag);
};
struct DeltasTag {
  using type = std::vector<std::vector<dlib::vector<float, 2>>> dlib::shape_predictor::*;
  friend type Get(DeltasTag);
};
template struct PrivateMember<InitialShapeTag, &dlib::shape_predictor::initial_shape>;
template struct PrivateMember<ForestsTag, &dlib::shape_predictor::forests>;
template struct PrivateMember<AnchorsTag, &dlib::shape_predictor::anchor_idx>;
template struct PrivateMember<DeltasTag, &dlib::shape_predictor::deltas>;

Expected<uint64_t> HashFile(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return Error{path + ": cannot be read: " + std::strerror(errno)};
  std::vector<unsigned char> buf(1 << 20);
  Hash64 h;
  while (true) {
    const ssize_t n = ::read(fd, buf.data(), buf.size());
    if (n < 0) {
      if (errno == EINTR) continue;
      const std::string why = std::strerror(errno);
      ::close(fd);
      return Error{path + ": read failed: " + why};
    }
    if (n == 0) break;
    h.Update(buf.data(), static_cast<size_t>(n));
  }
  ::close(fd);
  return h.Final();
}

constexpr uint32_t kCacheVersion = 2;  // 2: the .dat's file identity in the header
constexpr char kMagic[8] = {'P', 'A', 'D', 'F', 'S', 'H', 'P', '\n'};
constexpr size_t kPayloadOffset = 128;

struct CacheHeader {
  char magic[8];
  uint32_t version;
  uint32_t header_bytes;
  uint64_t source_size;
  uint64_t source_hash;
  uint64_t payload_bytes;
  uint64_t payload_hash;
  uint32_t parts;     // landmarks
  uint32_t cascades;  // cascade levels
  uint32_t trees;     // trees per cascade level
  uint32_t splits;    // split nodes per tree (leaves = splits + 1)
  uint32_t pixels;    // feature pixels per cascade level
  uint32_t reserved[3];
  // The .dat's identity when source_hash was taken (SourceId).
  int64_t source_mtime_ns;
  int64_t source_ctime_ns;
  uint64_t source_inode;
  uint64_t source_device;
};
static_assert(sizeof(CacheHeader) == 112 && sizeof(CacheHeader) <= kPayloadOffset);

// What Load knows of the .dat: its size and identity from stat(2), and its
// hash once computed (lazily: only when the identity differs from the
// cache's or the cache is rebuilt).
// A file's identity as stat(2) gives it: device, inode, size, modification
// and status-change times (what make and ccache trust for "unchanged").
struct FileIdentity {
  uint64_t device = 0, inode = 0, size = 0;
  int64_t mtime_ns = 0, ctime_ns = 0;
  // A file modified (mtime or ctime) less than this before the stat may
  // still be changing within one timestamp tick: its identity is not
  // recorded ("racily clean", as git and ccache treat it), so the next load
  // hashes it again.
  static constexpr int64_t kRacyNs = 2'000'000'000;
  bool racy = false;

  static FileIdentity Of(const struct stat& st) {
    const int64_t now_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
                               std::chrono::system_clock::now().time_since_epoch())
                               .count();
    FileIdentity id;
    id.size = static_cast<uint64_t>(st.st_size);
    id.mtime_ns = int64_t{st.st_mtim.tv_sec} * 1000000000 + st.st_mtim.tv_nsec;
    id.ctime_ns = int64_t{st.st_ctim.tv_sec} * 1000000000 + st.st_ctim.tv_nsec;
    id.inode = static_cast<uint64_t>(st.st_ino);
    id.device = static_cast<uint64_t>(st.st_dev);
    id.racy = id.mtime_ns >= now_ns - kRacyNs || id.ctime_ns >= now_ns - kRacyNs;
    return id;
  }
};

// The .dat: its path, identity and (once taken) hash.
struct SourceId : FileIdentity {
  std::string path;
  std::optional<uint64_t> hash;

  static Expected<SourceId> Of(const std::string& path) {
    struct stat st {};
    if (::stat(path.c_str(), &st) != 0) return Error{path + ": cannot be read: " + std::strerror(errno)};
    SourceId id;
    static_cast<FileIdentity&>(id) = FileIdentity::Of(st);
    id.path = path;
    return id;
  }
  bool SameFileAs(const CacheHeader& h) const {
    return h.source_inode != 0 && h.source_mtime_ns == mtime_ns && h.source_ctime_ns == ctime_ns &&
           h.source_inode == inode && h.source_device == device;
  }
  // The size and hash always; the identity unless racy (then zero, which
  // no file has: inode 0 is not a file's).
  void Stamp(CacheHeader* h) const {
    h->source_size = size;
    h->source_hash = *hash;
    h->source_mtime_ns = racy ? 0 : mtime_ns;
    h->source_ctime_ns = racy ? 0 : ctime_ns;
    h->source_inode = racy ? 0 : inode;
    h->source_device = racy ? 0 : device;
  }
  Expected<uint64_t> Hash() {
    if (!hash) {
      auto h = HashFile(path);
      if (!h) return h.error();
      hash = *h;
    }
    return *hash;
  }
};

struct SplitRecord {
  uint32_t idx1, idx2;
  float thresh;
};
static_assert(sizeof(SplitRecord) == 12);

// Byte offsets (from the payload start) of the five arrays, each 64-aligned.
struct Layout {
  size_t initial_shape, anchors, deltas, splits, leaves, bytes;
  static size_t Align(size_t x) { return (x + 63) / 64 * 64; }
  static Layout Of(const CacheHeader& h) {
    Layout l{};
    const size_t dims = 2 * size_t{h.parts};
    const size_t cf = size_t{h.cascades} * h.pixels, ct = size_t{h.cascades} * h.trees;
    l.initial_shape = 0;
    l.anchors = Align(l.initial_shape + dims * sizeof(float));
    l.deltas = Align(l.anchors + cf * sizeof(uint32_t));
    l.splits = Align(l.deltas + cf * 2 * sizeof(float));
    l.leaves = Align(l.splits + ct * h.splits * sizeof(SplitRecord));
    l.bytes = l.leaves + ct * (size_t{h.splits} + 1) * dims * sizeof(float);
    return l;
  }
};

// The cache file image (header + payload) of a dlib predictor; fails when
// the predictor's forests are not regular (every tree of one depth, every
// level with as many trees and pixels) or hold non-finite values.
Expected<std::vector<unsigned char>> Flatten(const dlib::shape_predictor& sp, const std::string& dat,
                                             const SourceId& source) {
  const auto& initial = sp.*Get(InitialShapeTag{});
  const auto& forests = sp.*Get(ForestsTag{});
  const auto& anchors = sp.*Get(AnchorsTag{});
  const auto& deltas = sp.*Get(DeltasTag{});
  CacheHeader h{};
  std::memcpy(h.magic, kMagic, sizeof(kMagic));
  h.version = kCacheVersion;
  h.header_bytes = sizeof(CacheHeader);
  source.Stamp(&h);
  h.parts = static_cast<uint32_t>(initial.size() / 2);
  h.cascades = static_cast<uint32_t>(forests.size());
  const auto irregular = [&](const std::string& what) {
    return Error{dat + ": the shape predictor's " + what +
                 " (the flat model needs every tree of one depth and every cascade level alike)"};
  };
  if (h.cascades == 0 || forests[0].empty() || anchors.size() != forests.size() ||
      deltas.size() != forests.size()) {
    return irregular("cascade levels are empty or inconsistent");
  }
  h.trees = static_cast<uint32_t>(forests[0].size());
  h.splits = static_cast<uint32_t>(forests[0][0].splits.size());
  h.pixels = static_cast<uint32_t>(anchors[0].size());
  const size_t dims = initial.size();
  for (size_t c = 0; c < forests.size(); ++c) {
    if (forests[c].size() != h.trees) return irregular("levels have different numbers of trees");
    if (anchors[c].size() != h.pixels || deltas[c].size() != h.pixels) {
      return irregular("levels have different numbers of feature pixels");
    }
    for (const auto& tree : forests[c]) {
      if (tree.splits.size() != h.splits || tree.leaf_values.size() != h.splits + 1u) {
        return irregular("trees have different depths");
      }
      for (const auto& leaf : tree.leaf_values) {
        if (static_cast<size_t>(leaf.size()) != dims) return irregular("leaves have the wrong size");
      }
    }
  }
  const Layout l = Layout::Of(h);
  h.payload_bytes = l.bytes;
  std::vector<unsigned char> file(kPayloadOffset + l.bytes, 0);
  unsigned char* payload = file.data() + kPayloadOffset;
  const auto bad = [&](const std::string& what) {
    return Error{dat + ": the shape predictor holds " + what};
  };
  float* shape = reinterpret_cast<float*>(payload + l.initial_shape);
  for (size_t k = 0; k < dims; ++k) {
    shape[k] = initial(static_cast<long>(k));
    if (!std::isfinite(shape[k])) return bad("a non-finite mean shape");
  }
  uint32_t* anchor = reinterpret_cast<uint32_t*>(payload + l.anchors);
  float* delta = reinterpret_cast<float*>(payload + l.deltas);
  SplitRecord* split = reinterpret_cast<SplitRecord*>(payload + l.splits);
  float* leaves = reinterpret_cast<float*>(payload + l.leaves);
  for (size_t c = 0; c < forests.size(); ++c) {
    for (size_t i = 0; i < h.pixels; ++i) {
      if (anchors[c][i] >= h.parts) return bad("a feature anchored to no landmark");
      *anchor++ = static_cast<uint32_t>(anchors[c][i]);
      *delta++ = deltas[c][i].x();
      *delta++ = deltas[c][i].y();
    }
    for (const auto& tree : forests[c]) {
      for (const auto& s : tree.splits) {
        if (s.idx1 >= h.pixels || s.idx2 >= h.pixels || !std::isfinite(s.thresh)) {
          return bad("a split on a pixel it does not have");
        }
        *split++ = {static_cast<uint32_t>(s.idx1), static_cast<uint32_t>(s.idx2), s.thresh};
      }
      for (const auto& leaf : tree.leaf_values) {
        for (size_t k = 0; k < dims; ++k) {
          const float v = leaf(static_cast<long>(k));
          if (!std::isfinite(v)) return bad("a non-finite leaf value");
          *leaves++ = v;
        }
      }
    }
  }
  Hash64 ph;
  ph.Update(payload, l.bytes);
  h.payload_hash = ph.Final();
  std::memcpy(file.data(), &h, sizeof(h));
  return file;
}

// Writes `bytes` to `path` through a temporary file in the same directory
// and an atomic rename (a reader never sees a half-written cache).
Status WriteAtomically(const std::string& path, const std::vector<unsigned char>& bytes) {
  const std::string tmp = path + ".tmp." + std::to_string(::getpid()) + "." +
                          std::to_string(std::hash<std::thread::id>{}(std::this_thread::get_id()));
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) return Error{tmp + ": cannot be created: " + std::strerror(errno)};
  size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const std::string why = std::strerror(errno);
      ::close(fd);
      ::unlink(tmp.c_str());
      return Error{tmp + ": write failed: " + why};
    }
    done += static_cast<size_t>(n);
  }
  if (::close(fd) != 0 || ::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    ::unlink(tmp.c_str());
    return Error{path + ": cannot be written: " + why};
  }
  return Status{};
}

// The cache file's own identity (FileIdentity) when its payload last hashed
// right, recorded in <cache>.verified: a later load that finds the same
// identity and payload hash does not hash the payload's 66 MB again (any
// write to the cache changes its times). Not recorded while the cache is
// racily new.
struct CacheFileId : FileIdentity {
  static CacheFileId Of(const struct stat& st) {
    CacheFileId id;
    static_cast<FileIdentity&>(id) = FileIdentity::Of(st);
    return id;
  }
  // The record's one line for this identity and payload hash.
  std::string Record(uint64_t payload_hash) const {
    char line[200];
    std::snprintf(line, sizeof(line), "padface-shape-verified %u %llu %llu %llu %lld %lld %016llx\n",
                  kCacheVersion, static_cast<unsigned long long>(device),
                  static_cast<unsigned long long>(inode), static_cast<unsigned long long>(size),
                  static_cast<long long>(mtime_ns), static_cast<long long>(ctime_ns),
                  static_cast<unsigned long long>(payload_hash));
    return line;
  }
};

std::string VerifiedPath(const std::string& cache_path) { return cache_path + ".verified"; }

// Whether <cache>.verified records exactly this identity and payload hash.
bool RecordedAsVerified(const std::string& cache_path, const CacheFileId& id, uint64_t payload_hash) {
  if (id.racy) return false;
  std::ifstream in(VerifiedPath(cache_path), std::ios::binary);
  std::string line;
  if (!in || !std::getline(in, line)) return false;
  return line + "\n" == id.Record(payload_hash);
}

}  // namespace

struct ShapeModel::Data {
  std::string dat_path;
  ShapeModelLoadInfo info;
  // The file image: mapped (map != nullptr) or owned in `memory`.
  void* map = nullptr;
  size_t map_bytes = 0;
  std::vector<unsigned char> memory;
  CacheHeader header{};
  const SplitRecord* splits = nullptr;
  const float* leaves = nullptr;
  // Small arrays in the types dlib's feature extraction takes.
  dlib::matrix<float, 0, 1> initial_shape;
  std::vector<std::vector<unsigned long>> anchor_idx;
  std::vector<std::vector<dlib::vector<float, 2>>> deltas;

  // When the file was read into huge pages (ReadIntoHugePages): the whole
  // anonymous region `map` lies in.
  void* region = nullptr;
  size_t region_bytes = 0;

  ~Data() { Unmap(); }

  void Unmap() {
    if (region) {
      ::munmap(region, region_bytes);
    } else if (map) {
      ::munmap(map, map_bytes);
    }
    region = nullptr;
    map = nullptr;
  }

  // The cache file's `bytes` read into anonymous memory backed by
  // transparent huge pages, or null (then the file is mapped as it was).
  // Why: the leaves a prediction reads are spread over the whole file (66 MB,
  // 16,000 pages of 4 KB), and the first read of each page in a process
  // costs ~2 us of CPU on the benchmark machine (a VM), MAP_POPULATE or not:
  // reading one byte of every page of the mapped file took 29-39 ms, of the
  // same bytes read into 2 MB pages 20 ms for the read and 3 ms for the touch
  // (33 pages), so a process's first prediction took ~35 ms instead of
  // ~0.7. Only where the kernel offers huge pages for madvise'd memory (with
  // 4 KB pages the copy is slower than the mapping: 176 ms).
  void* ReadIntoHugePages(int fd, size_t bytes) {
    static const bool offered = [] {
      std::ifstream f("/sys/kernel/mm/transparent_hugepage/enabled");
      std::string line;
      std::getline(f, line);
      return line.find("[always]") != std::string::npos ||
             line.find("[madvise]") != std::string::npos;
    }();
    if (!offered || bytes == 0) return nullptr;
    constexpr size_t kHuge = size_t{2} << 20;
    // Whole huge pages from a 2 MB boundary inside the reservation.
    const size_t span = (bytes + kHuge - 1) / kHuge * kHuge;
    const size_t reserved = span + kHuge;
    void* r = ::mmap(nullptr, reserved, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (r == MAP_FAILED) return nullptr;
    auto* aligned = reinterpret_cast<unsigned char*>(
        (reinterpret_cast<uintptr_t>(r) + kHuge - 1) & ~uintptr_t{kHuge - 1});
    if (::madvise(aligned, span, MADV_HUGEPAGE) != 0) {
      ::munmap(r, reserved);
      return nullptr;
    }
    size_t done = 0;
    while (done < bytes) {
      const ssize_t got = ::pread(fd, aligned + done, bytes - done, static_cast<off_t>(done));
      if (got <= 0) {
        if (got < 0 && errno == EINTR) continue;
        break;
      }
      done += static_cast<size_t>(got);
    }
    if (done != bytes || ::mprotect(r, reserved, PROT_READ) != 0) {
      ::munmap(r, reserved);
      return nullptr;
    }
    region = r;
    region_bytes = reserved;
    return aligned;
  }

  // Points the arrays into the file image `base` (`bytes` long) after
  // checking its header against the source; `why` says what failed.
  // With `source`, the header must describe it: its size, and its identity
  // or (hashing the .dat) its hash; `restamp` is set when only the identity
  // differs. Without (a block just flattened from the .dat) that is known.
  // `payload_verified`: the payload is known to hash right (CacheFileId):
  // not hashed again. `payload_hashed` (may be null) is set when it was.
  bool Attach(const unsigned char* base, size_t bytes, SourceId* source, bool* restamp,
              std::string* why, bool payload_verified = false, bool* payload_hashed = nullptr) {
    if (bytes < kPayloadOffset) {
      *why = "the cache is truncated";
      return false;
    }
    std::memcpy(&header, base, sizeof(header));
    const CacheHeader& h = header;
    if (std::memcmp(h.magic, kMagic, sizeof(kMagic)) != 0) {
      *why = "the cache is not a padface shape cache";
      return false;
    }
    if (h.version != kCacheVersion || h.header_bytes != sizeof(CacheHeader)) {
      *why = "the cache has format version " + std::to_string(h.version) + ", this build reads " +
             std::to_string(kCacheVersion);
      return false;
    }
    if (source != nullptr) {
      if (h.source_size != source->size) {
        *why = "the cache is stale (the .dat's size or hash changed)";
        return false;
      }
      if (!source->SameFileAs(h)) {
        auto hash = source->Hash();
        if (!hash) {
          *why = hash.error().message;
          return false;
        }
        if (h.source_hash != *hash) {
          *why = "the cache is stale (the .dat's size or hash changed)";
          return false;
        }
        *restamp = true;
      }
    }
    if (h.parts != kLandmarkCount || h.cascades == 0 || h.trees == 0 || h.pixels == 0 ||
        h.splits == 0 || h.splits > 1023) {
      *why = "the cache's dimensions are implausible";
      return false;
    }
    const Layout l = Layout::Of(h);
    if (h.payload_bytes != l.bytes || bytes != kPayloadOffset + l.bytes) {
      *why = "the cache's size does not match its header";
      return false;
    }
    const unsigned char* payload = base + kPayloadOffset;
    if (!payload_verified) {
      Hash64 ph;
      ph.Update(payload, l.bytes);
      if (payload_hashed != nullptr) *payload_hashed = true;
      if (ph.Final() != h.payload_hash) {
        *why = "the cache is damaged (payload hash mismatch)";
        return false;
      }
    }
    splits = reinterpret_cast<const SplitRecord*>(payload + l.splits);
    leaves = reinterpret_cast<const float*>(payload + l.leaves);
    const size_t n_splits = size_t{h.cascades} * h.trees * h.splits;
    for (size_t i = 0; i < n_splits; ++i) {
      if (splits[i].idx1 >= h.pixels || splits[i].idx2 >= h.pixels) {
        *why = "the cache holds a split on a pixel it does not have";
        return false;
      }
    }
    const float* shape = reinterpret_cast<const float*>(payload + l.initial_shape);
    initial_shape.set_size(2 * h.parts);
    for (uint32_t k = 0; k < 2 * h.parts; ++k) initial_shape(k) = shape[k];
    const uint32_t* anchor = reinterpret_cast<const uint32_t*>(payload + l.anchors);
    const float* delta = reinterpret_cast<const float*>(payload + l.deltas);
    anchor_idx.assign(h.cascades, std::vector<unsigned long>(h.pixels));
    deltas.assign(h.cascades, std::vector<dlib::vector<float, 2>>(h.pixels));
    for (uint32_t c = 0; c < h.cascades; ++c) {
      for (uint32_t i = 0; i < h.pixels; ++i) {
        if (*anchor >= h.parts) {
          *why = "the cache holds a feature anchored to no landmark";
          return false;
        }
        anchor_idx[c][i] = *anchor++;
        deltas[c][i] = dlib::vector<float, 2>(delta[0], delta[1]);
        delta += 2;
      }
    }
    return true;
  }

  // Maps `path` read-only and attaches it; false (with `why`) when missing or invalid.
  bool MapFile(const std::string& path, SourceId* source, bool* restamp, std::string* why) {
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) {
      *why = "no cache yet";
      return false;
    }
    struct stat st {};
    if (::fstat(fd, &st) != 0 || st.st_size < static_cast<off_t>(kPayloadOffset)) {
      ::close(fd);
      *why = "the cache is truncated";
      return false;
    }
    const size_t n = static_cast<size_t>(st.st_size);
    void* m = ReadIntoHugePages(fd, n);
    if (!m) m = ::mmap(nullptr, n, PROT_READ, MAP_PRIVATE, fd, 0);
    ::close(fd);
    if (m == MAP_FAILED) {
      *why = std::string("the cache cannot be mapped: ") + std::strerror(errno);
      return false;
    }
    map = m;
    map_bytes = n;
    // The header's payload hash, read before Attach copies the header (a
    // file too short for it fails in Attach).
    uint64_t payload_hash = 0;
    if (map_bytes >= sizeof(CacheHeader)) {
      CacheHeader h;
      std::memcpy(&h, m, sizeof(h));
      payload_hash = h.payload_hash;
    }
    const CacheFileId id = CacheFileId::Of(st);
    const bool verified = RecordedAsVerified(path, id, payload_hash);
    bool hashed = false;
    if (!Attach(static_cast<const unsigned char*>(m), map_bytes, source, restamp, why, verified,
                &hashed)) {
      Unmap();
      map_bytes = 0;
      return false;
    }
    info.payload_hashed = hashed;
    info.huge_pages = region != nullptr;
    if (hashed && !id.racy) {  // best effort: without the record the next load hashes again
      const std::string record = id.Record(payload_hash);
      (void)WriteAtomically(VerifiedPath(path),
                            std::vector<unsigned char>(record.begin(), record.end()));
    }
    return true;
  }
};

namespace {

Expected<dlib::shape_predictor> ParseDat(const std::string& dat_path) {
  dlib::shape_predictor sp;
  try {
    dlib::deserialize(dat_path) >> sp;
  } catch (const std::exception& e) {
    return Error{dat_path + ": not a dlib shape predictor: " + e.what()};
  }
  if (sp.num_parts() != kLandmarkCount) {
    return Error{dat_path + ": the model has " + std::to_string(sp.num_parts()) +
                 " landmarks, 68 are needed"};
  }
  return sp;
}

Status CheckDat(const std::string& dat_path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(dat_path, ec)) {
    return Error{dat_path +
                 ": shape model not found (install Debian's libdlib-data, or give the path of "
                 "shape_predictor_68_face_landmarks.dat)"};
  }
  return Status{};
}

// The cache file of `dat_path` in `cache_dir`: the .dat's stem and a hash of
// its absolute path (two .dat files of one name do not share a cache).
std::string CachePath(const std::string& dat_path, const std::string& cache_dir) {
  std::error_code ec;
  const std::filesystem::path abs = std::filesystem::absolute(dat_path, ec);
  const std::string key = ec ? dat_path : abs.lexically_normal().string();
  Hash64 h;
  h.Update(reinterpret_cast<const unsigned char*>(key.data()), key.size());
  char hex[17];
  std::snprintf(hex, sizeof(hex), "%016llx", static_cast<unsigned long long>(h.Final()));
  return (std::filesystem::path(cache_dir) /
          (std::filesystem::path(dat_path).stem().string() + "-" + std::string(hex, 8) + ".v" +
           std::to_string(kCacheVersion) + ".padface-shape"))
      .string();
}

// The caches of the same .dat in other format versions
// (<stem>-<hash>.v<M>.padface-shape beside `cache_path`), which no build of
// this version reads again: removed once this version's is written.
void RemoveOtherVersions(const std::string& cache_path) {
  const std::filesystem::path p(cache_path);
  const std::string name = p.filename().string();
  const std::string prefix = name.substr(0, name.rfind(".v") + 2), suffix = ".padface-shape";
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(p.parent_path(), ec)) {
    const std::string other = e.path().filename().string();
    if (other != name && other.size() > prefix.size() + suffix.size() &&
        other.compare(0, prefix.size(), prefix) == 0 &&
        other.compare(other.size() - suffix.size(), suffix.size(), suffix) == 0) {
      std::filesystem::remove(e.path(), ec);
    }
  }
}

}  // namespace

ShapeModel::ShapeModel(std::unique_ptr<Data> data) : data_(std::move(data)) {}
ShapeModel::~ShapeModel() = default;

Expected<std::shared_ptr<const ShapeModel>> ShapeModel::Load(const std::string& dat_path,
                                                             const std::string& cache_dir) {
  const auto t0 = std::chrono::steady_clock::now();
  if (Status s = CheckDat(dat_path); !s.ok()) return s.error();
  auto source = SourceId::Of(dat_path);
  if (!source) return source.error();
  std::error_code ec;
  auto data = std::make_unique<Data>();
  data->dat_path = dat_path;
  std::string why = "no cache directory";
  if (!cache_dir.empty()) {
    data->info.cache_path = CachePath(dat_path, cache_dir);
    bool restamp = false;
    if (data->MapFile(data->info.cache_path, &*source, &restamp, &why)) {
      data->info.source = ShapeModelLoadInfo::Source::kCache;
      if (restamp && !source->racy) {
        // The .dat was touched or reinstalled with the same bytes: the same
        // payload under the new identity, so later loads skip the hash again.
        const auto* base = static_cast<const unsigned char*>(data->map);
        std::vector<unsigned char> bytes(base, base + data->map_bytes);
        CacheHeader h = data->header;
        source->Stamp(&h);
        std::memcpy(bytes.data(), &h, sizeof(h));
        const Status written = WriteAtomically(data->info.cache_path, bytes);
        data->info.note = written.ok() ? "re-stamped (the .dat's identity changed, not its bytes)"
                                       : "not re-stamped: " + written.error().message;
      }
    }
  }
  if (!data->splits) {
    auto hash = source->Hash();
    if (!hash) return hash.error();
    auto sp = ParseDat(dat_path);
    if (!sp) return sp.error();
    auto file = Flatten(*sp, dat_path, *source);
    if (!file) return file.error();
    data->info.source = ShapeModelLoadInfo::Source::kMemory;
    data->info.note = why;
    if (!cache_dir.empty()) {
      std::filesystem::create_directories(cache_dir, ec);
      const Status written = WriteAtomically(data->info.cache_path, *file);
      std::string map_why;
      bool restamp = false;
      if (written.ok() && data->MapFile(data->info.cache_path, &*source, &restamp, &map_why)) {
        data->info.source = ShapeModelLoadInfo::Source::kRebuilt;
        RemoveOtherVersions(data->info.cache_path);
      } else {
        data->info.note += "; not cached: " + (written.ok() ? map_why : written.error().message);
      }
    }
    if (!data->splits) {
      data->memory = std::move(*file);
      std::string attach_why;
      const bool attached = data->Attach(data->memory.data(), data->memory.size(), nullptr,
                                         nullptr, &attach_why);
      PADFACE_CHECK(attached, ("a freshly flattened shape model must attach: " + attach_why).c_str());
    }
  }
  data->info.source_hashed = source->hash.has_value();
  data->info.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return std::shared_ptr<const ShapeModel>(new ShapeModel(std::move(data)));
}

Expected<std::shared_ptr<const ShapeModel>> ShapeModel::Shared(const std::string& dat_path) {
  static std::mutex mu;
  static std::map<std::string, std::shared_ptr<const ShapeModel>> loaded;
  const std::string cache_dir = DefaultShapeCacheDir();
  const std::string key = dat_path + '\n' + cache_dir;
  std::lock_guard<std::mutex> lock(mu);  // one load at a time; others wait for it
  if (auto it = loaded.find(key); it != loaded.end()) return it->second;
  auto model = Load(dat_path, cache_dir);
  if (model) loaded.emplace(key, *model);
  return model;
}

namespace {

// dlib::impl::extract_feature_pixel_values with the pixel read by `pixel(x,
// y)` (x, y inside the cols x rows image; 0 outside, as dlib reads): the
// same expression for each feature's position, with dlib's own types and
// functions, so the same roundings.
template <class PixelAt>
void FeaturePixels(const PixelAt& pixel, long cols, long rows, const dlib::rectangle& rect,
                   const dlib::matrix<float, 0, 1>& current,
                   const dlib::matrix<float, 0, 1>& reference,
                   const std::vector<unsigned long>& anchor_idx,
                   const std::vector<dlib::vector<float, 2>>& deltas, std::vector<float>& out) {
  const dlib::matrix<float, 2, 2> tform = dlib::matrix_cast<float>(
      dlib::impl::find_tform_between_shapes(reference, current).get_m());
  const dlib::point_transform_affine tform_to_img = dlib::impl::unnormalizing_tform(rect);
  const dlib::rectangle area(0, 0, cols - 1, rows - 1);  // dlib's get_rect(img)
  out.resize(deltas.size());
  for (size_t i = 0; i < out.size(); ++i) {
    const dlib::point p =
        tform_to_img(tform * deltas[i] + dlib::impl::location(current, anchor_idx[i]));
    out[i] = area.contains(p) ? static_cast<float>(pixel(p.x(), p.y())) : 0.0f;
  }
}

}  // namespace

Landmarks68 ShapeModel::Predict(const cv::Mat& gray, const PixelRect& box) const {
  PADFACE_CHECK(!gray.empty() && gray.type() == CV_8UC1, "ShapeModel::Predict needs 8-bit grey");
  return PredictOn(
      [&gray](long x, long y) { return gray.ptr<unsigned char>(static_cast<int>(y))[x]; },
      gray.cols, gray.rows, box);
}

Landmarks68 ShapeModel::Predict(const LinearWarp& crop, const PixelRect& box) const {
  return PredictOn(
      [&crop](long x, long y) { return crop.At(static_cast<int>(x), static_cast<int>(y)); },
      crop.cols(), crop.rows(), box);
}

template <class PixelAt>
Landmarks68 ShapeModel::PredictOn(const PixelAt& pixel, long cols, long rows,
                                  const PixelRect& box) const {
  const Data& d = *data_;
  const CacheHeader& h = d.header;
  const dlib::rectangle rect(box.left, box.top, box.right, box.bottom);
  // dlib::shape_predictor::operator(), over the flat trees: per cascade level
  // the feature pixels are read relative to the current shape, then every
  // tree adds the leaf its splits select (left when the pixel difference
  // exceeds the threshold; dlib's heap numbering: children 2i+1, 2i+2).
  dlib::matrix<float, 0, 1> current = d.initial_shape;
  std::vector<float> pixels;
  const size_t dims = 2 * size_t{h.parts}, leaves_per_tree = size_t{h.splits} + 1;
  float* cur = &current(0);
  // Within a cascade level the trees read only the level's pixels, so every
  // tree's leaf is chosen first and the leaves are then added in tree order
  // (the same additions in the same order as adding each leaf as its tree
  // is walked), each leaf's cache lines requested kLeafAhead trees before
  // they are added: the leaves are spread over the model's 66 MB, and
  // waiting for them was most of the prediction's time.
  constexpr uint32_t kLeafAhead = 4;
  thread_local std::vector<const float*> chosen;
  chosen.resize(h.trees);
  const size_t leaf_bytes = dims * sizeof(float);
  const auto prefetch = [leaf_bytes](const float* leaf) {
    const char* b = reinterpret_cast<const char*>(leaf);
    for (size_t o = 0; o < leaf_bytes; o += 64) __builtin_prefetch(b + o);
    __builtin_prefetch(b + leaf_bytes - 1);
  };
  for (uint32_t c = 0; c < h.cascades; ++c) {
    FeaturePixels(pixel, cols, rows, rect, current, d.initial_shape, d.anchor_idx[c], d.deltas[c],
                  pixels);
    for (uint32_t t = 0; t < h.trees; ++t) {
      const size_t tree = size_t{c} * h.trees + t;
      const SplitRecord* s = d.splits + tree * h.splits;
      uint32_t i = 0;
      while (i < h.splits) {
        i = pixels[s[i].idx1] - pixels[s[i].idx2] > s[i].thresh ? 2 * i + 1 : 2 * i + 2;
      }
      chosen[t] = d.leaves + (tree * leaves_per_tree + (i - h.splits)) * dims;
      if (t < kLeafAhead) prefetch(chosen[t]);
    }
    for (uint32_t t = 0; t < h.trees; ++t) {
      if (t + kLeafAhead < h.trees) prefetch(chosen[t + kLeafAhead]);
      const float* leaf = chosen[t];
      for (size_t k = 0; k < dims; ++k) cur[k] += leaf[k];
    }
  }
  const dlib::point_transform_affine to_img = dlib::impl::unnormalizing_tform(rect);
  Landmarks68 l{};
  for (int i = 0; i < kLandmarkCount; ++i) {
    const dlib::point p = to_img(dlib::impl::location(current, i));
    l[i] = {static_cast<double>(p.x()), static_cast<double>(p.y())};
  }
  return l;
}

const ShapeModelLoadInfo& ShapeModel::load_info() const { return data_->info; }
const std::string& ShapeModel::dat_path() const { return data_->dat_path; }

std::string DefaultShapeCacheDir() {
  if (const char* d = std::getenv("PADFACE_CACHE_DIR")) return d;
  if (const char* x = std::getenv("XDG_CACHE_HOME"); x && *x) {
    return (std::filesystem::path(x) / "padface").string();
  }
  if (const char* home = std::getenv("HOME"); home && *home) {
    return (std::filesystem::path(home) / ".cache" / "padface").string();
  }
  return "";
}

struct DlibShapePredictor::Impl {
  dlib::shape_predictor sp;
};

Expected<DlibShapePredictor> DlibShapePredictor::Load(const std::string& dat_path) {
  if (Status s = CheckDat(dat_path); !s.ok()) return s.error();
  auto sp = ParseDat(dat_path);
  if (!sp) return sp.error();
  auto impl = std::make_unique<Impl>();
  impl->sp = std::move(*sp);
  return DlibShapePredictor(std::move(impl));
}

DlibShapePredictor::DlibShapePredictor(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
DlibShapePredictor::DlibShapePredictor(DlibShapePredictor&&) noexcept = default;
DlibShapePredictor& DlibShapePredictor::operator=(DlibShapePredictor&&) noexcept = default;
DlibShapePredictor::~DlibShapePredictor() = default;

Landmarks68 DlibShapePredictor::Predict(const cv::Mat& gray, const PixelRect& box) const {
  PADFACE_CHECK(!gray.empty() && gray.type() == CV_8UC1, "DlibShapePredictor needs 8-bit grey");
  const dlib::full_object_detection shape = impl_->sp(
      dlib::cv_image<unsigned char>(gray), dlib::rectangle(box.left, box.top, box.right, box.bottom));
  Landmarks68 l{};
  for (int i = 0; i < kLandmarkCount; ++i) {
    l[i] = {static_cast<double>(shape.part(i).x()), static_cast<double>(shape.part(i).y())};
  }
  return l;
}

}  // namespace padface::tracking
