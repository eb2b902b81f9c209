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
