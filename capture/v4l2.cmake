# padface_camera: the V4L2 camera behind the V4l2Io interface (libv4l2).
# Kept apart from padface_capture's file decoding so that the kernel door
# stays one small library.
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBV4L2 REQUIRED IMPORTED_TARGET libv4l2)
add_library(padface_camera
  ${CMAKE_CURRENT_LIST_DIR}/src/camera_source.cc
  ${CMAKE_CURRENT_LIST_DIR}/src/v4l2_camera.cc
  ${CMAKE_CURRENT_LIST_DIR}/src/v4l2_io_kernel.cc
)
target_include_directories(padface_camera PUBLIC ${CMAKE_CURRENT_LIST_DIR}/include)
target_link_libraries(padface_camera
  PUBLIC padface_core padface_capture opencv_core
  PRIVATE opencv_imgproc PkgConfig::LIBV4L2)
