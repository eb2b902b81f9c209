# padface_report: self-contained HTML/SVG reports (no scripts, no network).
add_library(padface_report
  src/analysis_page.cc
  src/svg_plot.cc
)
target_include_directories(padface_report PUBLIC include)
target_link_libraries(padface_report PUBLIC padface_warnings PRIVATE fmt::fmt)
