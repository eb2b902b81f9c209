# Fuzz targets, one per parser (LLVMFuzzerTestOneInput in each file).
#
# Default build: each is linked with standalone_main.cc (seed replay plus
# seeded random mutations, no coverage guidance) and CTest runs it for a few
# seconds. With -DPADFACE_LIBFUZZER=ON (clang; scripts/fuzz.sh) they are
# libFuzzer binaries instead, with ASan + UBSan.
option(PADFACE_LIBFUZZER "link the fuzz targets with libFuzzer (needs clang)" OFF)
set(PADFACE_FUZZ_SECONDS 5 CACHE STRING "seconds per fuzz target in CTest")

set(_root ${PROJECT_SOURCE_DIR})
# target -> libraries; seeds are the repository's own files.
set(_fuzz_model_files_libs padface_core)
set(_fuzz_model_files_seeds ${_root}/models/pad_pep.json ${_root}/models/pep_fap.json
    ${_root}/models/pep_fap_hand.json)
set(_fuzz_neutral_prior_libs padface_tracking)
set(_fuzz_neutral_prior_seeds ${_root}/models/neutral_face.json)
set(_fuzz_sidecar_libs padface_capture)
set(_fuzz_sidecar_seeds ${_root}/recordings/warped_astronaut.mp4.json)
set(_fuzz_csv_libs padface_inverse padface_core)
set(_fuzz_csv_seeds ${_root}/recordings/warped_astronaut.peps.csv
    ${_root}/recordings/avatar_pad_track.csv ${_root}/recordings/golden/warped_astronaut.csv)
set(_fuzz_fap_libs padface_core)
set(_fuzz_fap_seeds ${CMAKE_CURRENT_SOURCE_DIR}/seeds/fap)
set(_fuzz_cli_values_libs padface_core)
set(_fuzz_cli_values_seeds ${CMAKE_CURRENT_SOURCE_DIR}/seeds/cli_values)
set(_fuzz_regression_libs padface_runtime)
set(_fuzz_regression_seeds ${CMAKE_CURRENT_SOURCE_DIR}/seeds/regression)
set(_fuzz_frame_source_libs padface_capture)
set(_fuzz_frame_source_seeds ${_root}/recordings/warped_astronaut.mp4
    ${_root}/tests/golden/neutral.png ${_root}/docs/images/avatar_profile.png
    ${CMAKE_CURRENT_SOURCE_DIR}/seeds/frame_source)

set(_fuzz_profiles_libs padface_runtime padface_tracking)
set(_fuzz_profiles_seeds ${CMAKE_CURRENT_SOURCE_DIR}/seeds/profiles ${_root}/models/stranger_neutral.json
    ${_root}/models/vmc_blendshapes.json)
set(_fuzz_options_libs padface_runtime padface_database padface_synth padface_core)
set(_fuzz_options_seeds ${CMAKE_CURRENT_SOURCE_DIR}/seeds/options)

foreach(_t model_files neutral_prior sidecar csv fap cli_values regression frame_source profiles
        options)
  set(_name padface_fuzz_${_t})
  add_executable(${_name} fuzz_${_t}.cc)
  target_link_libraries(${_name} PRIVATE ${_fuzz_${_t}_libs})
  if(PADFACE_LIBFUZZER)
    target_link_options(${_name} PRIVATE -fsanitize=fuzzer)
  else()
    target_sources(${_name} PRIVATE standalone_main.cc)
  endif()
  # The seed list, for scripts/fuzz.sh.
  string(REPLACE ";" "\n" _seed_lines "${_fuzz_${_t}_seeds}")
  file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/${_name}.seeds "${_seed_lines}\n")
  if(BUILD_TESTING AND NOT PADFACE_LIBFUZZER)
    add_test(NAME fuzz.${_t} COMMAND ${_name} --seconds ${PADFACE_FUZZ_SECONDS} ${_fuzz_${_t}_seeds})
    set_tests_properties(fuzz.${_t} PROPERTIES LABELS fuzz TIMEOUT 120)
  endif()
endforeach()
