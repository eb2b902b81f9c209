# padface_capture: frame sources (video files, images, image folders) that
# yield timestamped BGR frames, and the codecs under them: FFmpeg for video
# files, libpng / libjpeg / libtiff for stills (not OpenCV's videoio and
# imgcodecs, which load about 200 shared libraries at every start).
find_package(PkgConfig REQUIRED)
pkg_check_modules(PADFACE_FFMPEG REQUIRED IMPORTED_TARGET libavformat libavcodec libswscale libavutil)
find_package(PNG REQUIRED)
find_package(JPEG REQUIRED)
find_package(TIFF REQUIRED)

add_library(padface_capture
  src/frame_source.cc
  src/image_codec.cc
  src/recording_writer.cc
  src/recording.cc
  src/video_check.cc
  src/video_codec.cc
)
target_include_directories(padface_capture PUBLIC include)
target_link_libraries(padface_capture
  PUBLIC padface_core opencv_core
  PRIVATE padface_warnings opencv_imgproc
          nlohmann_json::nlohmann_json PkgConfig::PADFACE_FFMPEG PNG::PNG JPEG::JPEG TIFF::TIFF)
