# padface_runtime: the product's per-frame loop between the stages and the
# apps, with no command-line dependency: the frame pipeline (tracking ->
# PEPs -> PAD), frame sinks and the one loop over a source (CSV, JSON Lines,
# .fap), the regression comparator and manifest, the replay of a clip, the
# puppeteer engine of `live` (threads, mailboxes, reconnect, typed requests,
# live sinks) and the batch runner of `analyze` (inputs, resume, jobs).
# A second front end (a Python module, an OSC sender) links this, not apps/.
add_library(padface_runtime STATIC
  src/batch.cc
  src/frame_pipeline.cc
  src/frame_sink.cc
  src/live_input.cc
  src/puppet_state.cc
  src/puppeteer.cc
  src/regression.cc
)
target_include_directories(padface_runtime PUBLIC include)
target_link_libraries(padface_runtime
  PUBLIC padface_core padface_capture padface_tracking padface_inverse padface_synth
         nlohmann_json::nlohmann_json
  PRIVATE fmt::fmt)
