# padface_inverse: training of the PAD -> PEP model and the evaluation
# protocol helpers, PAD labels, k-means, and the Ceres PAD estimator.
add_library(padface_inverse
  src/fit.cc
  src/category_filter.cc
  src/estimator.cc
  src/evaluation.cc
  src/kmeans.cc
  src/pad_labels.cc
  src/pep_rows.cc
  src/protocol.cc
  src/template_calibration.cc
)
target_include_directories(padface_inverse PUBLIC include)
target_link_libraries(padface_inverse PUBLIC padface_core Eigen3::Eigen Ceres::ceres PRIVATE padface_synth fmt::fmt)
