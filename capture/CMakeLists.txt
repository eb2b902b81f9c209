# padface_capture: frame sources (video files, images, image folders) that
# yield timestamped BGR frames. Depends on OpenCV (core, imgcodecs, videoio).
add_library(padface_capture
  src/frame_source.cc
  src/recording_writer.cc
  src/recording.cc
  src/video_check.cc
)
target_include_directories(padface_capture PUBLIC include)
target_link_libraries(padface_capture
  PUBLIC padface_core opencv_core
  PRIVATE padface_warnings opencv_imgproc opencv_imgcodecs opencv_videoio
          nlohmann_json::nlohmann_json)
