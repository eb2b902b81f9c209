# Options for CMake's --graphviz (scripts/dep-graph.sh): the padface library
# targets and the apps that link them, without the external packages.
set(GRAPHVIZ_GRAPH_NAME "padface libraries")
set(GRAPHVIZ_EXTERNAL_LIBS FALSE)
set(GRAPHVIZ_EXECUTABLES TRUE)
set(GRAPHVIZ_INTERFACE_LIBS FALSE)
set(GRAPHVIZ_GENERATE_PER_TARGET FALSE)
set(GRAPHVIZ_GENERATE_DEPENDERS FALSE)
# Tests, benchmarks, fuzzers and tools would hide the libraries' layering.
set(GRAPHVIZ_IGNORE_TARGETS "padface_.*_tests;padface_bench_.*;padface_fuzz_.*;padface_soak.*;padface_test_support;padface_warnings;make_warped_clip;video_frames;.*_test;padface_.*_fuzz.*")
