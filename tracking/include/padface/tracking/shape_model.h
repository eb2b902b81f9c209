#pragma once
// ShapeModel: dlib's 68-point shape predictor (the cascade of regression trees
// of Kazemi & Sullivan, CVPR 2014, as trained in Debian's libdlib-data), loaded
// once per process and shared read-only by every tracker and thread.
//
// WHAT THIS REPRESENTS: the trained predictor, immutable once loaded. The
// trees live in one flat block: a binary cache file read into memory backed
// by 2 MB transparent huge pages where the kernel offers them (else
// memory-mapped), read-only (the split features and leaf vectors as raw
// floats, so nothing is parsed at start-up), written once from dlib's .dat. Prediction walks the trees exactly
// as dlib::shape_predictor does and calls dlib's own feature extraction, so
// the landmarks are identical to the .dat loaded by dlib (tested).
//
// THE CACHE: `<cache_dir>/<stem>-<path hash>.v<N>.padface-shape`. Its header
// carries a format version, the source .dat's size, file identity (device,
// inode, modification and status-change times in ns) and a 64-bit hash of its
// bytes, and a hash of the payload. When the .dat's size and identity are
// those recorded, its 100 MB are not read again (the check make and ccache
// use; a rewrite changes the status-change time, which no tool can set
// back); otherwise the .dat is hashed, and a cache whose hash still matches
// (the file touched or reinstalled unchanged) is re-stamped in place. A .dat
// modified less than 2 s before the load may still be changing within one
// timestamp tick: its identity is not recorded, so the next load hashes it
// again ("racily clean", as git and ccache treat it). Caches of the same
// .dat in other format versions are removed when this version's is written. Load
// rebuilds the cache (parse the .dat with dlib, write to a temporary file,
// rename) when it is missing, of another version, stale (the .dat's size or
// hash changed) or corrupt (its payload hash). The payload hash is checked
// once per cache file: after a good check, `<cache>.verified` records the
// cache's own identity (device, inode, size, times; not while it is under
// 2 s old), and a load finding that identity unchanged does not hash the
// payload's 66 MB again (any write to the cache moves its times).
// Concurrent processes may rebuild at once: the rename is atomic and
// both write the same bytes. When the cache cannot be written the flat block is
// kept in memory and LoadInfo says why.
//
// THREAD SAFETY: every member is const after Load; any number of threads may
// call Predict on one object at once (no shared scratch: what a prediction
// keeps between its steps is on its own stack or thread_local). Share it as
// std::shared_ptr<const ShapeModel>. Shared() is safe to call from any thread.

#include <cstdint>
#include <memory>
#include <opencv2/core/mat.hpp>
#include <string>

#include "padface/core/landmarks.h"
#include "padface/core/status.h"
#include "padface/tracking/linear_warp.h"

namespace padface::tracking {

// A box in whole pixels, corners inclusive (dlib's rectangle).
struct PixelRect {
  long left = 0, top = 0, right = -1, bottom = -1;
};

// How Load obtained the model (for benchmarks and diagnostics).
struct ShapeModelLoadInfo {
  enum class Source {
    kCache,    // the cache file was valid and mapped
    kRebuilt,  // the .dat was parsed and the cache (re)written, then mapped
    kMemory,   // the .dat was parsed; no cache (none asked for, or not writable)
  };
  Source source = Source::kMemory;
  std::string cache_path;  // empty without a cache directory
  std::string note;        // why it was rebuilt or not cached; empty when kCache
                           // (except "re-stamped" / "not re-stamped: ...": the
                           // .dat touched, its bytes unchanged)
  bool source_hashed = false;  // the .dat's bytes were read and hashed by this load
  // The cache's payload was hashed by this load (false: the cache file's
  // identity matched the one recorded when its payload last hashed right,
  // in <cache>.verified beside it; or no cache was mapped).
  bool payload_hashed = false;
  // The cache file was read into memory the kernel accepted as huge-page
  // memory (madvise MADV_HUGEPAGE succeeded; the kernel may still back parts
  // of it with 4 KB pages, e.g. when memory is fragmented: AnonHugePages in
  // /proc/self/smaps says how much it did) (false: memory-mapped, or no
  // cache). Each process holds its own copy (~64 MB of private memory; the
  // threads of one process share it, ShapeModel::Shared). A process's first prediction reads ~7,500 leaves spread over the
  // file's 66 MB; the first touch of each 4 KB page of a mapping cost ~2 us
  // on the benchmark machine (a VM), ~35 ms for that first prediction.
  bool huge_pages = false;
  double seconds = 0;      // wall time of Load
};
const char* ShapeModelSourceName(ShapeModelLoadInfo::Source s);  // "cache", "rebuilt", "memory"

class ShapeModel {
 public:
  // Loads `dat_path` (dlib's shape_predictor_68_face_landmarks.dat or another
  // 68-point predictor) through the cache in `cache_dir` (created if missing;
  // empty: no cache, the .dat is parsed every time). Fails naming the file when
  // the .dat is missing, is not a dlib shape predictor, has another number of
  // landmarks or trees of unequal depth.
  static Expected<std::shared_ptr<const ShapeModel>> Load(const std::string& dat_path,
                                                          const std::string& cache_dir);

  // The process-wide model of `dat_path` through DefaultShapeCacheDir(): the
  // first call loads it, later calls (from any thread) return the same object;
  // it stays loaded until the process ends. A failed load is not remembered.
  static Expected<std::shared_ptr<const ShapeModel>> Shared(const std::string& dat_path);

  ~ShapeModel();
  ShapeModel(const ShapeModel&) = delete;
  ShapeModel& operator=(const ShapeModel&) = delete;

  // The 68 landmarks (whole pixels of `gray`, as dlib returns them) of the face
  // in `box`. Requires: `gray` 8-bit, one channel, non-empty (checked).
  Landmarks68 Predict(const cv::Mat& gray, const PixelRect& box) const;
  // The same on the image `crop` stands for (cv::warpAffine's, INTER_LINEAR,
  // BORDER_REPLICATE), reading only the pixels the trees use: the landmarks
  // Predict(that image, box) gives, bit for bit, without making the image.
  Landmarks68 Predict(const LinearWarp& crop, const PixelRect& box) const;

  const ShapeModelLoadInfo& load_info() const;
  const std::string& dat_path() const;

 private:
  struct Data;
  explicit ShapeModel(std::unique_ptr<Data> data);
  template <class PixelAt>
  Landmarks68 PredictOn(const PixelAt& pixel, long cols, long rows, const PixelRect& box) const;
  std::unique_ptr<Data> data_;
};

// $PADFACE_CACHE_DIR if set (an empty value turns the cache off), else
// $XDG_CACHE_HOME/padface, else $HOME/.cache/padface, else "" (no cache).
std::string DefaultShapeCacheDir();

// dlib::shape_predictor loaded from the .dat by dlib itself (no cache): the
// reference the cached model is tested against. Same thread-safety as
// ShapeModel (dlib's operator() is const).
class DlibShapePredictor {
 public:
  static Expected<DlibShapePredictor> Load(const std::string& dat_path);
  DlibShapePredictor(DlibShapePredictor&&) noexcept;
  DlibShapePredictor& operator=(DlibShapePredictor&&) noexcept;
  ~DlibShapePredictor();
  Landmarks68 Predict(const cv::Mat& gray, const PixelRect& box) const;

 private:
  struct Impl;
  explicit DlibShapePredictor(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace padface::tracking
