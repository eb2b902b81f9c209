add_executable(padface
  main.cc
  cmd_analyze.cc
  cmd_cameras.cc
  cmd_db.cc
  cmd_emotion.cc
  cmd_fit.cc
  cmd_forward.cc
  cmd_estimate.cc
  cmd_render.cc
  cmd_track.cc
  cmd_train.cc
  cmd_live.cc
  cmd_record.cc
  cmd_replay.cc
  cmd_neutral.cc
)
target_link_libraries(padface PRIVATE
  padface_core padface_synth padface_render padface_inverse padface_capture padface_tracking
  padface_camera padface_database
  padface_live padface_report opencv_imgproc opencv_imgcodecs opencv_videoio
  CLI11::CLI11 fmt::fmt nlohmann_json::nlohmann_json)

# padface_live: the per-frame pipeline and the live loop (window, threads,
# panels, recording), shared by the padface binary, its tests and bench_live.
add_library(padface_live STATIC
  frame_pipeline.cc
  live_capture.cc
  live_loop.cc
  live_session.cc
  live_view.cc
)
target_include_directories(padface_live PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(padface_live PUBLIC
  padface_core padface_synth padface_render padface_inverse padface_capture padface_tracking
  padface_camera opencv_imgproc fmt::fmt nlohmann_json::nlohmann_json)
