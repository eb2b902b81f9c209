# Benchmarks print figures; they are not tests (the machines are shared and
# noisy). Run them with scripts/bench.sh. Compare figures as ratios measured
# in one run.
find_package(benchmark REQUIRED)

add_executable(padface_bench_forward bench_forward.cc)
target_link_libraries(padface_bench_forward PRIVATE
  padface_core padface_synth benchmark::benchmark)

add_executable(padface_bench_inverse bench_inverse.cc)
target_link_libraries(padface_bench_inverse PRIVATE padface_core padface_synth padface_inverse)

# Tracking throughput vs the naive baseline and the floor, start-up, memory.
add_executable(padface_bench_track bench_track.cc)
target_link_libraries(padface_bench_track PRIVATE
  padface_tracking padface_capture padface_live opencv_imgproc opencv_videoio)
target_compile_definitions(padface_bench_track PRIVATE
  PADFACE_BENCH_DATA_ROOT="${PADFACE_DATA_ROOT}")

add_executable(padface_bench_render bench_render.cc)
target_link_libraries(padface_bench_render PRIVATE
  padface_core padface_synth padface_render benchmark::benchmark)

# Does dlib find the avatar? (the only target that includes dlib)
add_executable(padface_bench_render_dlib bench_render_dlib.cc)
target_link_libraries(padface_bench_render_dlib PRIVATE
  padface_core padface_synth padface_render dlib::dlib)

# The live loop: fps and frame-arrival-to-avatar-drawn latency at 640x480
# (re-runs itself under xvfb-run without a display).
add_executable(padface_bench_live bench_live.cc)
target_link_libraries(padface_bench_live PRIVATE padface_live opencv_imgproc opencv_videoio)
target_compile_definitions(padface_bench_live PRIVATE
  PADFACE_BENCH_DATA_ROOT="${PADFACE_DATA_ROOT}")

# Soak: a recording through the full pipeline in a loop; RSS, descriptors and
# per-frame time per interval (scripts/soak.sh).
add_executable(padface_soak soak.cc)
target_link_libraries(padface_soak PRIVATE padface_live padface_capture)

# Live soak: the live loop on a fake camera unplugged every 30 s (scripts/soak.sh).
add_executable(padface_soak_live soak_live.cc ${PROJECT_SOURCE_DIR}/tests/fake_v4l2_device.cc)
target_include_directories(padface_soak_live PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(padface_soak_live PRIVATE padface_live padface_camera opencv_imgproc
                      opencv_imgcodecs)

# VMC output sustained over loopback (a liblo receiver in the process).
find_package(PkgConfig REQUIRED)
pkg_check_modules(BENCH_LIBLO REQUIRED IMPORTED_TARGET liblo)
add_executable(padface_bench_vmc bench_vmc.cc)
target_link_libraries(padface_bench_vmc PRIVATE padface_runtime PkgConfig::BENCH_LIBLO)
target_compile_definitions(padface_bench_vmc PRIVATE PADFACE_BENCH_SOURCE_ROOT="${PROJECT_SOURCE_DIR}")

# Does dlib see the avatar's mouth where it is drawn? (issue 14, sixth round)
add_executable(padface_mouth_landmarks mouth_landmarks.cc)
target_link_libraries(padface_mouth_landmarks PRIVATE
  padface_runtime_render padface_tracking padface_synth padface_render opencv_imgproc)

# Where do the closed loop's neutral-segment offsets come from? (issue 14, seventh round)
add_executable(padface_neutral_modes neutral_modes.cc)
target_link_libraries(padface_neutral_modes PRIVATE
  padface_runtime_render padface_tracking padface_synth padface_render padface_capture opencv_imgproc)

# The closed loop PEP by PEP: drawn, geometric, dlib and tracked (issue 14,
# twelfth round; scripts/loop-peps.sh).
add_executable(padface_loop_peps loop_peps.cc)
target_link_libraries(padface_loop_peps PRIVATE
  padface_tracking padface_synth padface_render opencv_imgproc)
