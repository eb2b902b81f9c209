cmake_minimum_required(VERSION 3.25)
project(padface VERSION 0.1.0 LANGUAGES CXX)

# Optimised by default, tests too: dlib is ~50x slower unoptimised.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_FLAGS_RELWITHDEBINFO "-O2 -g1 -DNDEBUG" CACHE STRING "" FORCE)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
# Every static library also links into the Python module (python/), a shared object.
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

find_program(PADFACE_CCACHE ccache)
if(PADFACE_CCACHE)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${PADFACE_CCACHE})
endif()

# Where the real data of ../shared/data lives (JAFFE, clips, landmarks).
# Tests read it from there; the PADFACE_DATA environment variable overrides.
set(PADFACE_DATA_ROOT "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH
    "Root of the shared real data (JAFFE, videos, landmarks)")

# A build under AddressSanitizer (scripts/sanitize.sh): every step runs about
# 3x slower, so the tests with a wall-clock budget get a longer one, and the
# Python tests preload the ASan runtime (python/CMakeLists.txt).
if(CMAKE_CXX_FLAGS MATCHES "-fsanitize=[^ ]*address")
  set(PADFACE_SANITIZED ON)
  set(PADFACE_TIMEOUT_SCALE 3)
else()
  set(PADFACE_SANITIZED OFF)
  set(PADFACE_TIMEOUT_SCALE 1)
endif()

add_library(padface_warnings INTERFACE)
target_compile_options(padface_warnings INTERFACE -Wall -Wextra -Wpedantic
                       -Wshadow -Wnon-virtual-dtor -Wno-sign-compare)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(fmt REQUIRED)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs videoio calib3d)
find_package(dlib REQUIRED)
find_package(Ceres 2.1 REQUIRED)
find_package(TinyGLTF REQUIRED)  # padface export-avatar (synth/gltf)

add_subdirectory(core)
add_subdirectory(synth)
add_subdirectory(inverse)
add_subdirectory(capture)
add_subdirectory(tracking)
add_subdirectory(report)
add_subdirectory(database)
add_subdirectory(runtime)
include(capture/v4l2.cmake)
add_subdirectory(apps/padface)
add_subdirectory(bench)

include(CTest)
if(BUILD_TESTING)
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
add_subdirectory(fuzz)
add_subdirectory(python)
