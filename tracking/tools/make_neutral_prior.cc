// padface_make_neutral_prior JAFFE_IMAGES_DIR OUT.json
//
// Builds the stranger prior of NeutralEstimator (models/neutral_face.json)
// from JAFFE (file names SS.EEn.N.tiff): per subject the median head-frame
// shape of its NE images; the prior mean is the mean over subjects,
// sd_identity the spread of the subject neutrals, sd_expression the RMS of
// every expressive image's shape around its own subject's neutral. SDs are
// floored at 0.004 eye distances (landmark noise).
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "padface/capture/frame_source.h"
#include "padface/core/io.h"
#include "padface/tracking/face_observation.h"
#include "padface/tracking/face_tracker.h"
#include "padface/tracking/neutral.h"
#include "padface/tracking/pep_measure.h"

int main(int argc, char** argv) {
  using namespace padface;
  using namespace padface::tracking;
  using padface::capture::ReadImageBgr;
  if (argc != 3) {
    std::fprintf(stderr, "usage: %s JAFFE_IMAGES_DIR OUT.json\n", argv[0]);
    return 2;
  }
  auto tracker = FaceTracker::Create();
  if (!tracker) {
    std::fprintf(stderr, "%s\n", tracker.error().message.c_str());
    return 1;
  }
  std::map<std::string, std::vector<Landmarks68>> neutral, expressive;
  std::vector<std::string> files;
  for (const auto& e : std::filesystem::directory_iterator(argv[1])) {
    if (e.path().extension() == ".tiff") files.push_back(e.path().string());
  }
  std::sort(files.begin(), files.end());
  for (const std::string& f : files) {
    const std::string name = std::filesystem::path(f).filename().string();
    const std::string subject = name.substr(0, 2), expr = name.substr(3, 2);
    auto img = ReadImageBgr(f);
    if (!img) continue;
    const FaceObservation face = ObserveStill(*tracker, *img, FaceObservationOptions{});
    if (!face.has_face()) {
      std::fprintf(stderr, "%s: no face\n", f.c_str());
      continue;
    }
    (expr == "NE" ? neutral : expressive)[subject].push_back(face.landmarks_hf);
  }
  std::map<std::string, Landmarks68> subject_neutral;
  for (const auto& [s, shapes] : neutral) {
    auto n = MakeNeutralFace(shapes);
    if (n) subject_neutral[s] = n->landmarks_hf;
  }
  if (subject_neutral.size() < 3) {
    std::fprintf(stderr, "need NE images of at least 3 subjects\n");
    return 1;
  }
  NeutralFacePrior p;
  const double k = static_cast<double>(subject_neutral.size());
  Landmarks68 mean{};
  for (int i = 0; i < kLandmarkCount; ++i) {
    for (const auto& [s, l] : subject_neutral) {
      mean[i].x += l[i].x / k;
      mean[i].y += l[i].y / k;
    }
  }
  // Identity spread that remains after fitting the mean to each subject's
  // rigid landmarks (what NeutralEstimator does for a stranger).
  std::map<std::string, Landmarks68> fitted;
  for (const auto& [s, l] : subject_neutral) fitted[s] = AlignRigid(mean, l);
  for (int i = 0; i < kLandmarkCount; ++i) {
    const double mx = mean[i].x, my = mean[i].y;
    double vx = 0, vy = 0;
    for (const auto& [s, l] : subject_neutral) {
      vx += std::pow(l[i].x - fitted[s][i].x, 2) / (k - 1);
      vy += std::pow(l[i].y - fitted[s][i].y, 2) / (k - 1);
    }
    double ex = 0, ey = 0;
    int ne = 0;
    for (const auto& [s, shapes] : expressive) {
      auto it = subject_neutral.find(s);
      if (it == subject_neutral.end()) continue;
      for (const Landmarks68& l : shapes) {
        ex += std::pow(l[i].x - it->second[i].x, 2);
        ey += std::pow(l[i].y - it->second[i].y, 2);
        ++ne;
      }
    }
    p.mean_hf[i] = {mx, my};
    p.sd_identity[i] = {std::max(0.004, std::sqrt(vx)), std::max(0.004, std::sqrt(vy))};
    p.sd_expression[i] = {std::max(0.004, std::sqrt(ex / std::max(1, ne))),
                          std::max(0.004, std::sqrt(ey / std::max(1, ne)))};
  }
  int n_neutral = 0, n_expr = 0;
  for (const auto& [s, v] : neutral) n_neutral += static_cast<int>(v.size());
  for (const auto& [s, v] : expressive) n_expr += static_cast<int>(v.size());
  p.description = "Stranger prior from JAFFE (Lyons et al. 1998; non-commercial research use): " +
                  std::to_string(subject_neutral.size()) + " subjects, " +
                  std::to_string(n_neutral) + " NE images, " + std::to_string(n_expr) +
                  " expressive images, dlib 68-point landmarks; made by padface_make_neutral_prior";
  Status s = WriteFileAtomic(argv[2], ToJson(p));
  if (!s) {
    std::fprintf(stderr, "%s\n", s.error().message.c_str());
    return 1;
  }
  std::printf("%s\n", p.description.c_str());
  return 0;
}
