include(GoogleTest)

# Shared by every test executable: the data root and the source root.
add_library(padface_test_support INTERFACE)
target_compile_definitions(padface_test_support INTERFACE
  PADFACE_TEST_DATA_ROOT="${PADFACE_DATA_ROOT}"
  PADFACE_TEST_SOURCE_ROOT="${PROJECT_SOURCE_DIR}")
target_include_directories(padface_test_support INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(padface_test_support INTERFACE GTest::gtest_main padface_core)

# Foundation: core types, model files, forward model, fitting.
add_executable(padface_core_tests
  analysis_page_test.cc
  core_test.cc
  fap_file_test.cc
  forward_fit_test.cc
  model_files_test.cc
  protocol_test.cc
  svg_plot_test.cc
)
target_link_libraries(padface_core_tests PRIVATE
  padface_core padface_synth padface_inverse padface_report padface_test_support
  nlohmann_json::nlohmann_json)
gtest_discover_tests(padface_core_tests DISCOVERY_TIMEOUT 60)

# The CLI end to end: outputs and exit codes.
add_test(NAME cli.foundation
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh $<TARGET_FILE:padface> ${PROJECT_SOURCE_DIR})

# The front answers heavy commands' --help and argument errors as
# padface-full does (apps/padface/command_spec.h).
add_test(NAME cli.front_parity
         COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/front_parity_test.py $<TARGET_FILE:padface>
                 $<TARGET_FILE:padface-full>
                 ${PROJECT_BINARY_DIR}/apps/padface/generated/heavy_commands.inc)

# The CNN comparison's table (scripts/eval-cnn.sh, issue 13's fifteenth round):
# verdict parsing, weighted / argmax PAD, correlation, 0.2 s sampling, bad input.
add_test(NAME Python.eval_cnn_table
         COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/eval_cnn_table_test.py ${PROJECT_SOURCE_DIR})

# The V4L2 camera through a fake device (no camera or V4L2 in this kernel).
add_executable(padface_camera_tests
  fake_v4l2_device.cc
  v4l2_camera_test.cc
)
target_link_libraries(padface_camera_tests PRIVATE
  padface_camera padface_test_support opencv_imgproc opencv_imgcodecs)
gtest_discover_tests(padface_camera_tests DISCOVERY_TIMEOUT 60)

# The pseudo expression database (JAFFE), calibration and the model recipe.
add_executable(padface_database_tests database_test.cc)
target_link_libraries(padface_database_tests PRIVATE
  padface_database padface_inverse padface_test_support opencv_imgcodecs)
gtest_discover_tests(padface_database_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)

# Inverse: the Ceres PAD estimator, its temporal filter and `padface estimate`.
add_executable(padface_inverse_tests
  inverse_estimator_test.cc
  inverse_cli_test.cc
  analyze_outputs_test.cc
)
target_link_libraries(padface_inverse_tests PRIVATE
  padface_core padface_synth padface_inverse padface_test_support)
target_compile_definitions(padface_inverse_tests PRIVATE PADFACE_BIN="$<TARGET_FILE:padface>")
add_dependencies(padface_inverse_tests padface)
gtest_discover_tests(padface_inverse_tests DISCOVERY_TIMEOUT 60)

# The category prior over time (CategoryFilter): pure maths, no binary.
add_executable(padface_category_filter_tests category_filter_test.cc)
target_link_libraries(padface_category_filter_tests PRIVATE
  padface_core padface_synth padface_inverse padface_test_support)
gtest_discover_tests(padface_category_filter_tests DISCOVERY_TIMEOUT 60)

# Tracking: capture, landmarks, head pose, neutral, PEPs (unit tests need no
# data; tracking_data_test.cc skips without ../shared/data).
add_executable(padface_tracking_tests
  pep_measure_stages_test.cc
  stranger_neutral_test.cc
  tracking_test.cc
  tracking_data_test.cc
  tracking_policy_test.cc
  lips_apart_test.cc
  eye_centre_test.cc
)
target_link_libraries(padface_tracking_tests PRIVATE
  padface_tracking padface_capture padface_synth padface_test_support
  opencv_imgproc opencv_imgcodecs opencv_videoio)
# MeasurePeps's stages are internal (tracking/src/pep_measure_stages.h).
target_include_directories(padface_tracking_tests PRIVATE ${PROJECT_SOURCE_DIR}/tracking/src)
gtest_discover_tests(padface_tracking_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)

# The shape model: cached vs dlib-loaded landmarks, the cache's life cycle,
# one model shared by trackers on several threads.
add_executable(padface_shape_model_tests shape_model_test.cc linear_warp_test.cc)
target_link_libraries(padface_shape_model_tests PRIVATE
  padface_tracking padface_capture padface_test_support opencv_imgproc opencv_imgcodecs)
gtest_discover_tests(padface_shape_model_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)

# `padface track` end to end (runs the built binary).
add_executable(padface_tracking_cli_tests tracking_cli_test.cc)
target_link_libraries(padface_tracking_cli_tests PRIVATE
  padface_test_support opencv_core opencv_imgcodecs opencv_videoio)
target_compile_definitions(padface_tracking_cli_tests PRIVATE
  PADFACE_BINARY="$<TARGET_FILE:padface>")
add_dependencies(padface_tracking_cli_tests padface)
gtest_discover_tests(padface_tracking_cli_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)

# Stills are stills and the neutral profile, through the binary (real photos;
# skips without ../shared/data).
add_executable(padface_stills_cli_tests stills_neutral_cli_test.cc)
target_link_libraries(padface_stills_cli_tests PRIVATE padface_core padface_test_support)
target_compile_definitions(padface_stills_cli_tests PRIVATE PADFACE_BIN="$<TARGET_FILE:padface>")
add_dependencies(padface_stills_cli_tests padface)
gtest_discover_tests(padface_stills_cli_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)

# Avatar geometry (no GL): mesh, FAP deformation, landmark projection.
add_executable(padface_synth_tests
  synth_avatar_test.cc
  avatar_builder_test.cc
  avatar_expression_test.cc
)
target_link_libraries(padface_synth_tests PRIVATE padface_synth padface_test_support)
# The builder's stages are internal (synth/src/avatar_builder.h).
target_include_directories(padface_synth_tests PRIVATE ${PROJECT_SOURCE_DIR}/synth/src)
gtest_discover_tests(padface_synth_tests DISCOVERY_TIMEOUT 60)

# Avatar rendering, headless (EGL surfaceless + Mesa llvmpipe): images,
# goldens (tests/golden/), export. Failures save images under golden_failures/.
add_executable(padface_render_tests
  render_test.cc
)
target_link_libraries(padface_render_tests PRIVATE padface_render padface_test_support
  opencv_imgcodecs)
target_compile_definitions(padface_render_tests PRIVATE
  PADFACE_TEST_OUTPUT_DIR="${CMAKE_CURRENT_BINARY_DIR}/golden_failures")
gtest_discover_tests(padface_render_tests DISCOVERY_TIMEOUT 60)

# The GLFW window provider needs a display: run under xvfb-run -a.
add_executable(padface_window_tests
  render_window_test.cc
)
target_link_libraries(padface_window_tests PRIVATE padface_render padface_test_support)
find_program(PADFACE_XVFB_RUN xvfb-run REQUIRED)
add_test(NAME RenderWindow.GlfwWindowShowsTheAvatar
         COMMAND ${PADFACE_XVFB_RUN} -a -s "-screen 0 640x480x24"
                 $<TARGET_FILE:padface_window_tests>)

# padface render from the command line: files written, exit codes.
set(_cli_dir ${CMAKE_CURRENT_BINARY_DIR}/cli_render)
file(MAKE_DIRECTORY ${_cli_dir})
add_test(NAME cli.render.png_with_pose
         COMMAND sh -c "$<TARGET_FILE:padface> render --emotion happy --yaw 20 --size 200x160 -o ${_cli_dir}/happy.png && test -s ${_cli_dir}/happy.png")
add_test(NAME cli.render.sheet
         COMMAND sh -c "$<TARGET_FILE:padface> render --sheet --size 120x130 -o ${_cli_dir}/sheet.png && test -s ${_cli_dir}/sheet.png")
add_test(NAME cli.render.trajectory_pad_and_pep
         COMMAND sh -c "printf 'time,P,A,D\\n0,0,0,0\\n0.4,0.55,0.24,0.28\\n' > ${_cli_dir}/pad.csv && printf 'time,3.1,1.1L,1.1R\\n0,0,0,0\\n0.3,0.8,1,1\\n' > ${_cli_dir}/pep.csv && $<TARGET_FILE:padface> render --trajectory ${_cli_dir}/pad.csv --size 160x120 --fps 10 -o ${_cli_dir}/pad.mp4 && $<TARGET_FILE:padface> render --trajectory ${_cli_dir}/pep.csv --size 160x120 --fps 10 -o ${_cli_dir}/pep.avi && test -s ${_cli_dir}/pad.mp4 && test -s ${_cli_dir}/pep.avi")
add_test(NAME cli.render.bad_input_exit_codes
         COMMAND sh -c "$<TARGET_FILE:padface> render --size 10x10 -o ${_cli_dir}/x.png; test $? -eq 2 || exit 1; $<TARGET_FILE:padface> render --pep 3.1=2 -o ${_cli_dir}/x.png; test $? -eq 2 || exit 1; $<TARGET_FILE:padface> render --trajectory ${_cli_dir}/missing.csv -o ${_cli_dir}/x.mp4; test $? -eq 1 || exit 1; printf 'time,Q\\n0,1\\n' > ${_cli_dir}/bad.csv; $<TARGET_FILE:padface> render --trajectory ${_cli_dir}/bad.csv -o ${_cli_dir}/x.mp4; test $? -eq 1 || exit 1; $<TARGET_FILE:padface> render --emotion happy; test $? -eq 2")

# issue 14: the categories sheet, --gain (good and bad), and --peps-of on an
# avatar render (its own neutral given), writing the sheet and the parts;
# the raw path from the PEPs (default) and the faithful one (--raw faps),
# bad --raw / --raw-gain.
add_test(NAME cli.render.categories_gain_peps_of
         COMMAND sh -c "set -e; P=$<TARGET_FILE:padface>; D=${_cli_dir}; $P render --categories --gain 1.2,mouth=1.1,1.3=2 -o $D/cats.png; test -s $D/cats.png; $P render -o $D/rest.png; $P render --emotion happy -o $D/happy.png; $P render --peps-of $D/happy.png --neutral $D/rest.png --parts -o $D/of.png > $D/of.txt; test -s $D/of.png; test -s $D/of.raw.png; test -s $D/of.clean.png; test -s $D/of.photo.png; grep -q 'estimated PAD +0' $D/of.txt; if grep -q 'raw avatar: landmark FAPs' $D/of.txt; then exit 1; fi; $P render --peps-of $D/happy.png --neutral $D/rest.png --raw faps --parts --landmarks -o $D/of2.png > $D/of2.txt; test -s $D/of2.photo.png; grep -q 'raw avatar: landmark FAPs, misfit' $D/of2.txt; rc=0; $P render --peps-of $D/happy.png --raw bogus -o $D/x.png 2> $D/err2.txt || rc=$?; test $rc -eq 2; grep -q 'expected faps or peps' $D/err2.txt; rc=0; $P render --peps-of $D/happy.png --raw-gain 0 -o $D/x.png || rc=$?; test $rc -eq 2; rc=0; $P render --gain 9 -o $D/x.png || rc=$?; test $rc -eq 2; rc=0; $P render --gain nose=1 -o $D/x.png 2> $D/err.txt || rc=$?; test $rc -eq 2; grep -q nose $D/err.txt; rc=0; $P render --peps-of $D/missing.png -o $D/x.png || rc=$?; test $rc -eq 1")

# The avatar and the tracker agree: drawn PEPs are read back from the
# avatar's projected landmarks.
add_executable(padface_consistency_tests consistency_test.cc)
target_link_libraries(padface_consistency_tests PRIVATE
  padface_synth padface_tracking padface_test_support)
gtest_discover_tests(padface_consistency_tests DISCOVERY_TIMEOUT 60)

# padface analyze on the CREMA-D clips (real data; skips without it).
add_test(NAME cli.analyze.crema_d
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/analyze_test.sh $<TARGET_FILE:padface> ${PADFACE_DATA_ROOT})
set_tests_properties(cli.analyze.crema_d PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600)

# padface analyze on a folder: bad files, --report index, resume and --force
# (the bundled recording; no external data).
add_test(NAME cli.analyze.batch
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/analyze_batch_test.sh $<TARGET_FILE:padface> ${PROJECT_SOURCE_DIR})
set_tests_properties(cli.analyze.batch PROPERTIES TIMEOUT 600)

# The live puppeteer and recording: mailbox, session keys and modes, the
# lossless recorder, `padface record`, and `padface live` in a window (it
# runs xvfb-run itself) and without a display. Data tests skip without data.
add_executable(padface_live_tests live_test.cc)
target_link_libraries(padface_live_tests PRIVATE
  padface_live padface_test_support opencv_imgcodecs opencv_videoio nlohmann_json::nlohmann_json)
target_compile_definitions(padface_live_tests PRIVATE
  PADFACE_BIN="$<TARGET_FILE:padface>" PADFACE_XVFB_RUN="${PADFACE_XVFB_RUN}")
add_dependencies(padface_live_tests padface)
gtest_discover_tests(padface_live_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)

# The live window with a fake camera unplugged mid-stream, a busy one, and a
# fake camera recorded with its identity (under xvfb-run).
add_executable(padface_live_window_tests fake_v4l2_device.cc live_window_test.cc)
target_link_libraries(padface_live_window_tests PRIVATE
  padface_live padface_test_support opencv_imgproc opencv_imgcodecs nlohmann_json::nlohmann_json)
add_test(NAME LiveWindow.FakeCamera
         COMMAND ${PADFACE_XVFB_RUN} -a -s "-screen 0 1280x720x24"
                 $<TARGET_FILE:padface_live_window_tests>)
set_tests_properties(LiveWindow.FakeCamera PROPERTIES TIMEOUT 120)

# Recordings: the sidecar reader (capture/recording.h) on small FFV1 clips
# written by the test.
add_executable(padface_reliability_tests reliability_test.cc)
target_link_libraries(padface_reliability_tests PRIVATE
  padface_capture padface_test_support opencv_core opencv_imgcodecs nlohmann_json::nlohmann_json)
gtest_discover_tests(padface_reliability_tests DISCOVERY_TIMEOUT 60)

# The README's Reliability table: every bad-input kind, its exit code and message.
add_test(NAME cli.bad_input
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/bad_input_test.sh $<TARGET_FILE:padface>
                 ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/reliability_table.md)
set_tests_properties(cli.bad_input PROPERTIES TIMEOUT 600)

# Interrupted video writers stay playable: kill mid-write, then decode.
add_executable(video_frames video_frames.cc)
target_link_libraries(video_frames PRIVATE opencv_core opencv_videoio)
add_test(NAME cli.interrupt
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/interrupt_test.sh $<TARGET_FILE:padface>
                 $<TARGET_FILE:video_frames> ${PROJECT_SOURCE_DIR})
math(EXPR padface_interrupt_timeout "600 * ${PADFACE_TIMEOUT_SCALE}")
set_tests_properties(cli.interrupt PROPERTIES TIMEOUT ${padface_interrupt_timeout})

# Write failures on a full file system (a tmpfs; needs root, else skipped).
add_test(NAME cli.full_disk
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/full_disk_test.sh $<TARGET_FILE:padface>
                 ${PROJECT_SOURCE_DIR})
set_tests_properties(cli.full_disk PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300 RUN_SERIAL TRUE)

add_executable(padface_recording_tests recording_test.cc)
target_link_libraries(padface_recording_tests PRIVATE
  padface_capture padface_test_support opencv_core opencv_videoio)
gtest_discover_tests(padface_recording_tests DISCOVERY_TIMEOUT 60)

# The generator of recordings/warped_astronaut.mp4 (run by hand, output committed).
add_executable(make_warped_clip make_warped_clip.cc)
target_link_libraries(make_warped_clip PRIVATE
  padface_tracking padface_capture padface_synth padface_core
  nlohmann_json::nlohmann_json fmt::fmt opencv_imgproc opencv_videoio)

# padface replay: determinism, --compare, --tol, --update-golden, sidecars,
# and a perturbed model that must fail the comparison.
add_test(NAME cli.replay
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/replay_test.sh $<TARGET_FILE:padface> ${PROJECT_SOURCE_DIR})
set_tests_properties(cli.replay PROPERTIES TIMEOUT 600)

# The regression suite: one test per clip of recordings/regression.json
# (ctest -L regression). Clips from the data root skip without it.
set(_manifest ${PROJECT_SOURCE_DIR}/recordings/regression.json)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${_manifest})
file(READ ${_manifest} _manifest_json)
string(JSON _clips LENGTH "${_manifest_json}" clips)
math(EXPR _last "${_clips} - 1")
foreach(_i RANGE ${_last})
  string(JSON _name GET "${_manifest_json}" clips ${_i} name)
  string(JSON _clip GET "${_manifest_json}" clips ${_i} clip)
  add_test(NAME regression.${_name}
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/regression_test.sh $<TARGET_FILE:padface>
                   ${_manifest} ${_name} ${_clip} ${PADFACE_DATA_ROOT})
  set_tests_properties(regression.${_name} PROPERTIES
    LABELS regression SKIP_RETURN_CODE 77 TIMEOUT 300)
endforeach()

# The runtime in-process: the frame pipeline through its sinks on a clip, the
# puppeteer engine with a fake source and test sinks (no GL), the batch
# runner with a stand-in work function, and the regression comparator's gtest front end (every manifest clip replayed
# in-process against its golden; label regression with the CLI's).
add_executable(padface_runtime_tests runtime_test.cc puppeteer_test.cc batch_test.cc neutral_read_test.cc
  staged_run_test.cc)
target_link_libraries(padface_runtime_tests PRIVATE padface_runtime padface_test_support
  opencv_imgcodecs)
gtest_discover_tests(padface_runtime_tests DISCOVERY_TIMEOUT 60
  PROPERTIES TIMEOUT 600 LABELS runtime)

# The faithful raw path of the avatar (landmark FAPs redrawn on the avatar;
# no GL).
add_executable(padface_faithful_tests faithful_retarget_test.cc)
target_link_libraries(padface_faithful_tests PRIVATE padface_runtime padface_test_support)
gtest_discover_tests(padface_faithful_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS avatar)

# padface_runtime_render in-process: the report's keyframes and thumbnails,
# and the report and --resynth sinks over the bundled avatar clip (EGL).
add_executable(padface_runtime_render_tests runtime_render_test.cc)
target_link_libraries(padface_runtime_render_tests PRIVATE
  padface_runtime_render padface_test_support opencv_imgcodecs opencv_videoio)
gtest_discover_tests(padface_runtime_render_tests DISCOVERY_TIMEOUT 60
  PROPERTIES TIMEOUT 300 LABELS runtime)

# VMC protocol output (runtime/vmc): the blendshape table, values, head signs,
# bundle sizes, and liblo's oscdump as a real receiver on loopback.
add_executable(padface_vmc_tests vmc_test.cc)
target_link_libraries(padface_vmc_tests PRIVATE padface_runtime padface_test_support)
gtest_discover_tests(padface_vmc_tests DISCOVERY_TIMEOUT 60
  PROPERTIES TIMEOUT 300 LABELS vmc)

# The avatar as glTF (padface export-avatar), read back with tinygltf.
add_executable(padface_gltf_tests gltf_test.cc)
target_link_libraries(padface_gltf_tests PRIVATE padface_gltf TinyGLTF::TinyGLTF GTest::gtest_main)
gtest_discover_tests(padface_gltf_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300 LABELS synth)
add_test(NAME cli.vmc
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/vmc_cli_test.sh $<TARGET_FILE:padface>
                 ${PROJECT_SOURCE_DIR} ${PADFACE_DATA_ROOT})
set_tests_properties(cli.vmc PROPERTIES TIMEOUT 600 LABELS vmc)

# The codec layer (FFmpeg, libpng, libjpeg, libtiff) against OpenCV's videoio
# and imgcodecs on every clip and image of the shared data; the writers.
add_executable(padface_codec_tests codec_test.cc)
target_link_libraries(padface_codec_tests PRIVATE
  padface_capture padface_test_support opencv_core opencv_imgproc opencv_imgcodecs opencv_videoio)
gtest_discover_tests(padface_codec_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
