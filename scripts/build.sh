#!/usr/bin/env bash
# Installs dependencies (if missing), configures and builds padface in build/.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
if [ ! -f build/build.ninja ]; then
  # ccache (installed by install-deps.sh) makes a rebuild of a clean clone quick.
  cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    $(command -v ccache >/dev/null && echo -DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
fi
cmake --build build --parallel "$(nproc)"
