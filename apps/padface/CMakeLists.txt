# Two binaries from main.cc (see its header): padface-full runs every
# subcommand; padface, the front users run, links only the core and the
# forward model, runs the light subcommands itself and execs padface-full for
# the others (a light command in ~5 ms instead of ~0.5 s of loading ~140
# shared libraries).
set(_padface_light_commands cmd_emotion.cc cmd_forward.cc)
add_executable(padface-full
  main.cc
  ${_padface_light_commands}
  cmd_analyze.cc
  cmd_cameras.cc
  cmd_export_avatar.cc
  cmd_db.cc
  cmd_db_build.cc
  cmd_db_evaluate.cc
  cmd_fit.cc
  cmd_estimate.cc
  cmd_render.cc
  cmd_track.cc
  cmd_train.cc
  cmd_live.cc
  cmd_record.cc
  cmd_replay.cc
  cmd_neutral.cc
  pipeline_flags.cc
  vmc_flags.cc
)
target_link_libraries(padface-full PRIVATE
  padface_core padface_synth padface_render padface_inverse padface_capture padface_tracking
  padface_camera padface_database padface_gltf
  padface_runtime padface_runtime_render padface_live padface_report opencv_imgproc
  CLI11::CLI11 fmt::fmt nlohmann_json::nlohmann_json)

# The heavy subcommands' names and summaries, as padface-full registers them
# (rewritten only when they change).
set(_heavy_commands ${CMAKE_CURRENT_BINARY_DIR}/generated/heavy_commands.inc)
add_custom_command(
  OUTPUT ${_heavy_commands}
  BYPRODUCTS ${_heavy_commands}.tmp
  COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_CURRENT_BINARY_DIR}/generated
  COMMAND $<TARGET_FILE:padface-full> --list-commands ${_heavy_commands}.tmp
  COMMAND ${CMAKE_COMMAND} -E copy_if_different ${_heavy_commands}.tmp ${_heavy_commands}
  DEPENDS padface-full
  COMMENT "Listing padface-full's subcommands for the padface front"
  VERBATIM)
add_executable(padface main.cc ${_padface_light_commands} ${_heavy_commands})
target_compile_definitions(padface PRIVATE PADFACE_FRONT)
target_include_directories(padface PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(padface PRIVATE
  padface_core padface_synth CLI11::CLI11 fmt::fmt nlohmann_json::nlohmann_json)

# padface_live: `live` (runtime/live_loop.h, in padface_runtime_live) with
# this folder's headers (model_options.h) on its users' include path: the
# padface binary, its tests and the live benchmarks.
add_library(padface_live INTERFACE)
target_include_directories(padface_live INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(padface_live INTERFACE padface_runtime_live)
