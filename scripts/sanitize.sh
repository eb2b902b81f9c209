#!/usr/bin/env bash
# The whole test suite under AddressSanitizer + UndefinedBehaviorSanitizer
# (GCC), in build-asan/. Any report fails its test (halt_on_error). Leak
# checking is off: Mesa's llvmpipe and FFmpeg keep process-lifetime
# allocations that LeakSanitizer would report. Outside CI (slow: the dlib
# shape predictor runs about 3x slower).
# Eigen: under ASan, Eigen stops assuming glibc's malloc is 16-byte aligned
# (it checks __SANITIZE_ADDRESS__) and switches to its own aligned malloc,
# which stores an offset before each block. Debian's libceres is built without
# ASan and frees / allocates Eigen matrices with plain malloc, so a matrix
# that crosses the boundary (ceres::GradientChecker's probe results) is freed
# the wrong way: a false heap-buffer-overflow that a normal build cannot have.
# ASan's malloc is 16-byte aligned on x86-64, so EIGEN_MALLOC_ALREADY_ALIGNED=1
# is true here and keeps both sides on one allocator.
# Usage: scripts/sanitize.sh [CTEST_ARGS...]   e.g. -R 'Reliab|cli\.' to pick tests
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
B=build-asan
cmake -S . -B "$B" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_CXX_FLAGS="-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer -DEIGEN_MALLOC_ALREADY_ALIGNED=1" >/dev/null
cmake --build "$B" -j2 ${PADFACE_SANITIZE_TARGETS:+--target $PADFACE_SANITIZE_TARGETS}
export ASAN_OPTIONS="detect_leaks=0:abort_on_error=1:allocator_may_return_null=1"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
start=$(date +%s)
set +e
ctest --test-dir "$B" -j2 --output-on-failure "$@" 2>&1 | tee "$B/sanitize.log"
rc=${PIPESTATUS[0]}
set -e
echo "sanitize.sh: ctest exit $rc in $(( $(date +%s) - start )) s;" \
  "sanitizer reports: $(grep -c -E 'ERROR: AddressSanitizer|runtime error:' "$B/sanitize.log")"
exit "$rc"
