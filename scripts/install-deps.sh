#!/usr/bin/env bash
# Installs every build and run-time dependency of padface from Debian 12's archive.
# (No libspdlog-dev, libgles-dev or libgbm-dev: no target links them. libglm-dev
# stays for the GL maths issue 15 moves to GLM; nothing includes it yet.)
# Idempotent: when every package is already present it returns in about a second.
set -euo pipefail

PACKAGES=(
  build-essential cmake ninja-build pkg-config ccache git
  libopencv-dev opencv-data
  libavformat-dev libavcodec-dev libswscale-dev libavutil-dev  # capture/: video files (FFmpeg)
  libpng-dev libjpeg-dev libtiff-dev  # capture/: still images
  libdlib-dev libdlib-data libblas-dev liblapack-dev
  libceres-dev libeigen3-dev
  libglfw3-dev libglm-dev
  libv4l-dev v4l-utils
  libegl-dev libegl1-mesa-dev libegl-mesa0 libgl-dev libgl1-mesa-dri
  libopengl-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  nlohmann-json3-dev libcli11-dev libfmt-dev
  xvfb xauth
  python3-skimage
  clang libclang-rt-14-dev
  graphviz  # scripts/dep-graph.sh (docs/graph)
  python3-dev pybind11-dev python3-numpy python3-pandas python3-pytest python3-opencv  # import padface (python/)
  python3-distributed  # padface.dask: batch on a Dask cluster
  liblo-dev liblo-tools  # VMC / OSC output; oscdump receives it in the tests
  libtinygltf-dev  # padface export-avatar (glTF)
)

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
echo "install-deps: installing ${#missing[@]} missing packages: ${missing[*]}"
$SUDO apt-get update -qq
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
