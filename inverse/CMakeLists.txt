# padface_inverse: training of the PAD -> PEP model and the evaluation
# protocol helpers; the Ceres PAD estimator joins it in the inverse issue.
add_library(padface_inverse
  src/fit.cc
  src/kmeans.cc
  src/pad_labels.cc
  src/protocol.cc
  src/template_calibration.cc
)
target_include_directories(padface_inverse PUBLIC include)
target_link_libraries(padface_inverse PUBLIC padface_core PRIVATE padface_synth Eigen3::Eigen fmt::fmt)
