# padface_database: the pseudo expression database (paper section 4) from a
# labelled image collection: labels, landmarks, neutral faces, PEPs, FAPs.
add_library(padface_database
  src/database.cc
  src/db_tools.cc
  src/face_shapes.cc
)
target_include_directories(padface_database PUBLIC include)
target_link_libraries(padface_database
  PUBLIC padface_core padface_inverse padface_tracking
  PRIVATE padface_warnings padface_capture fmt::fmt opencv_imgproc)
