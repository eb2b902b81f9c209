# padface_inverse: training of the PAD -> PEP model and the evaluation
# protocol helpers; the Ceres PAD estimator joins it in the inverse issue.
add_library(padface_inverse
  src/fit.cc
  src/estimator.cc
  src/pep_rows.cc
)
target_include_directories(padface_inverse PUBLIC include)
target_link_libraries(padface_inverse PUBLIC padface_core Eigen3::Eigen Ceres::ceres)
