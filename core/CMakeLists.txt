# padface_core: value types (Pad, Peps, Faps, Fapu), emotion words, the PAD
# questionnaire and the versioned model files. Depends on nlohmann-json only.

# The shipped default models are compiled in, so the binary works from any
# directory; CMake re-configures when they change.
set(_pep_fap ${PROJECT_SOURCE_DIR}/models/pep_fap.json)
set(_pad_pep ${PROJECT_SOURCE_DIR}/models/pad_pep.json)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${_pep_fap} ${_pad_pep})
file(READ ${_pep_fap} PADFACE_PEP_FAP_JSON)
file(READ ${_pad_pep} PADFACE_PAD_PEP_JSON)
configure_file(src/embedded_models.h.in
               ${CMAKE_CURRENT_BINARY_DIR}/generated/padface_embedded_models.h @ONLY)

add_library(padface_core
  src/csv.cc
  src/emotion_words.cc
  src/fapu.cc
  src/fap_file.cc
  src/faps.cc
  src/frame_columns.cc
  src/io.cc
  src/model_files.cc
  src/pad.cc
  src/peps.cc
  src/questionnaire.cc
  src/text.cc
)
target_include_directories(padface_core
  PUBLIC include
  PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(padface_core
  PUBLIC padface_warnings
  PRIVATE nlohmann_json::nlohmann_json)
target_compile_definitions(padface_core PUBLIC
  PADFACE_VERSION="${PROJECT_VERSION}")
