#include "padface/database/face_shapes.h"

#include <algorithm>
#include <filesystem>
#include <opencv2/imgproc.hpp>

#include "padface/capture/frame_source.h"
#include "padface/database/database.h"
#include "padface/inverse/pad_labels.h"
#include "padface/tracking/face_observation.h"
#include "padface/tracking/face_tracker.h"
#include "padface/tracking/pep_measure.h"

namespace padface::database {
using tracking::FaceObservation;
using tracking::FaceObservationOptions;
using tracking::FaceTracker;
using tracking::ObserveStill;
using tracking::ShapeSample;
using inverse::CanonicalCategory;
namespace {
using capture::ReadImageBgr;

namespace fs = std::filesystem;

struct ImageJob {
  std::string path, set, subject;
  bool neutral = false;
  std::string category;
};

std::vector<std::string> ImagesIn(const fs::path& dir) {
  std::vector<std::string> out;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    std::string ext = e.path().extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(),
                   [](unsigned char c) { return std::tolower(c); });
    if (ext == ".jpg" || ext == ".jpeg" || ext == ".png" || ext == ".tiff" || ext == ".tif")
      out.push_back(e.path().string());
  }
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace

Expected<std::vector<ShapeSample>> CollectFaceShapes(
    const std::string& jaffe_dir, const std::string& faces_dir, std::vector<std::string>* left_out,
    const std::function<void(size_t, size_t)>& progress) {
  std::vector<ImageJob> jobs;
  if (!jaffe_dir.empty()) {
    auto entries = ReadJaffeEntries(jaffe_dir);
    if (!entries) return entries.error();
    for (const DbEntry& e : *entries) {
      auto c = CanonicalCategory(e.expression);
      if (!c) return Error{e.name + ": " + c.error().message};
      jobs.push_back({e.path, "jaffe", e.subject, *c == "NEU", *c == "NEU" ? "" : *c});
    }
  }
  if (!faces_dir.empty()) {
    const fs::path root(faces_dir);
    const fs::path ln = root / "london" / "neutral", ls = root / "london" / "smiling",
                   cn = root / "canada" / "neutral";
    for (const fs::path& d : {ln, ls, cn}) {
      if (!fs::is_directory(d)) {
        return Error{d.string() + ": missing (expected london/neutral, london/smiling, canada/neutral)"};
      }
    }
    for (const std::string& p : ImagesIn(ln))
      jobs.push_back({p, "london", fs::path(p).stem().string().substr(0, 3), true, ""});
    for (const std::string& p : ImagesIn(ls))
      jobs.push_back({p, "london", fs::path(p).stem().string().substr(0, 3), false, "HAP"});
    for (const std::string& p : ImagesIn(cn))
      jobs.push_back({p, "canada", fs::path(p).stem().string(), true, ""});
  }
  if (jobs.empty()) return Error{"no face collection given (a JAFFE folder and/or a faces folder)"};
  auto tracker = FaceTracker::Create();
  if (!tracker) return tracker.error();
  std::vector<ShapeSample> samples;
  for (size_t i = 0; i < jobs.size(); ++i) {
    const ImageJob& j = jobs[i];
    auto img = ReadImageBgr(j.path);
    if (!img) return img.error();
    const FaceObservation face = ObserveStill(*tracker, *img, FaceObservationOptions{});
    if (progress) progress(i + 1, jobs.size());
    if (!face.has_face()) {
      if (left_out) left_out->push_back(j.path + ": no face found");
      continue;
    }
    ShapeSample s;
    s.set = j.set;
    s.subject = j.subject;
    s.name = fs::path(j.path).filename().string();
    s.neutral = j.neutral;
    s.category = j.category;
    s.landmarks_hf = face.landmarks_hf;
    samples.push_back(std::move(s));
  }
  return samples;
}

Expected<std::vector<tracking::ShapeSample>> ExcludeSubjects(
    const std::vector<tracking::ShapeSample>& samples, const std::vector<std::string>& exclude,
    const std::string& origin, size_t* left_out) {
  for (const std::string& ex : exclude) {
    if (ex.find(':') == std::string::npos) return Error{"--exclude: '" + ex + "': expected SET:SUBJECT"};
  }
  *left_out = 0;
  std::vector<tracking::ShapeSample> kept;
  for (const tracking::ShapeSample& s : samples) {
    if (std::find(exclude.begin(), exclude.end(), s.set + ":" + s.subject) != exclude.end()) {
      ++*left_out;
    } else {
      kept.push_back(s);
    }
  }
  if (!exclude.empty() && *left_out == 0) return Error{"--exclude matched no shape in " + origin};
  return kept;
}

}  // namespace padface::database
