# The Python module (`import padface`): pybind11 (Debian pybind11-dev) over
# the runtime library, built into build/python/padface next to the
# pure-Python package (padface/__init__.py, padface/dask.py), so that
# PYTHONPATH=build/python imports it from the build tree; `cmake --install`
# puts it in the interpreter's site-packages. The tests are pytest, run by
# CTest (python.*).
# Debian's interpreter (its numpy, pandas, distributed, pytest) unless told
# otherwise; another CPython 3 on PATH (pyenv) lacks them.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python3 3.9 COMPONENTS Interpreter Development.Module)
set(PYBIND11_FINDPYTHON ON)
find_package(pybind11 2.6 CONFIG QUIET)
if(NOT Python3_FOUND OR NOT pybind11_FOUND)
  message(STATUS "padface: no Python module (needs python3-dev and pybind11-dev)")
  return()
endif()

set(PADFACE_PYTHON_DIR ${CMAKE_BINARY_DIR}/python CACHE INTERNAL "")
pybind11_add_module(_padface MODULE src/module.cc)
target_link_libraries(_padface PRIVATE padface_warnings padface_runtime padface_synth padface_render
                      padface_capture padface_tracking padface_core fmt::fmt opencv_core opencv_imgproc)
set_target_properties(_padface PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${PADFACE_PYTHON_DIR}/padface)
foreach(f __init__.py dask.py)
  configure_file(padface/${f} ${PADFACE_PYTHON_DIR}/padface/${f} COPYONLY)
endforeach()

# Relative to the install prefix: /usr/local/lib/python3.X/dist-packages is
# on Debian's interpreter's path (override for another layout).
set(PADFACE_PYTHON_INSTALL_DIR
    "lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages" CACHE STRING
    "where cmake --install puts the padface Python package, relative to the prefix")
set(PADFACE_PYTHON_SITE ${PADFACE_PYTHON_INSTALL_DIR})
install(TARGETS _padface LIBRARY DESTINATION ${PADFACE_PYTHON_SITE}/padface)
install(FILES padface/__init__.py padface/dask.py DESTINATION ${PADFACE_PYTHON_SITE}/padface)

if(BUILD_TESTING)
  add_test(NAME python.module
           COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider
                   ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_module.py)
  add_test(NAME python.dask
           COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider
                   ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_dask.py)
  # A sanitized build (scripts/sanitize.sh) puts an instrumented extension in
  # an uninstrumented interpreter: the ASan runtime must be loaded first
  # (LD_PRELOAD), and libstdc++ with it, or ASan's __cxa_throw interceptor
  # finds no real __cxa_throw (libstdc++ is not loaded yet when it looks) and
  # the first C++ exception raised into Python aborts without a report.
  set(padface_python_preload "")
  # (GCC's libasan; a clang build has its own runtime: not preloaded, with a
  # warning.)
  if(PADFACE_SANITIZED AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    foreach(lib libasan.so libstdc++.so)
      execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=${lib}
                      OUTPUT_VARIABLE path OUTPUT_STRIP_TRAILING_WHITESPACE)
      if(NOT IS_ABSOLUTE "${path}" OR NOT EXISTS "${path}")
        message(WARNING "padface: sanitized build, but ${lib} not found (${path}): the Python tests will not preload it")
        set(padface_python_preload "")
        break()
      endif()
      string(APPEND padface_python_preload " ${path}")
    endforeach()
    string(STRIP "${padface_python_preload}" padface_python_preload)
    if(padface_python_preload)
      set(padface_python_preload ";LD_PRELOAD=${padface_python_preload}")
    endif()
  elseif(PADFACE_SANITIZED)
    message(WARNING "padface: sanitized build with ${CMAKE_CXX_COMPILER_ID}: the Python tests do not preload its runtime")
  endif()
  set_tests_properties(python.module python.dask PROPERTIES
    ENVIRONMENT "PYTHONPATH=${PADFACE_PYTHON_DIR};PADFACE_BIN=$<TARGET_FILE:padface>;PADFACE_DATA_ROOT=${PADFACE_DATA_ROOT}${padface_python_preload}"
    SKIP_RETURN_CODE 77 LABELS "python")
  math(EXPR padface_module_timeout "600 * ${PADFACE_TIMEOUT_SCALE}")
  math(EXPR padface_dask_timeout "900 * ${PADFACE_TIMEOUT_SCALE}")
  set_tests_properties(python.module PROPERTIES TIMEOUT ${padface_module_timeout})
  set_tests_properties(python.dask PROPERTIES TIMEOUT ${padface_dask_timeout} RUN_SERIAL TRUE)
endif()
