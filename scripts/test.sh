#!/usr/bin/env bash
# Builds everything and runs all tests (unit, data and regression) with CTest.
# Set PADFACE_REQUIRE_DATA=1 to make tests that need ../shared/data fail,
# not skip, when it is missing (CI does).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/build.sh
ctest --test-dir build --output-on-failure --parallel "$(nproc)" "$@"
