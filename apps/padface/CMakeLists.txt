add_executable(padface
  main.cc
  cmd_analyze.cc
  frame_pipeline.cc
  cmd_cameras.cc
  cmd_db.cc
  cmd_emotion.cc
  cmd_fit.cc
  cmd_forward.cc
  cmd_estimate.cc
  cmd_render.cc
  cmd_track.cc
  cmd_train.cc
  cmd_replay.cc
)
target_link_libraries(padface PRIVATE
  padface_core padface_synth padface_render padface_inverse padface_capture padface_tracking
  padface_camera padface_database
  padface_report opencv_imgproc opencv_imgcodecs opencv_videoio
  CLI11::CLI11 fmt::fmt nlohmann_json::nlohmann_json)
