#!/usr/bin/env bash
# The speed of a change in one run: padface_bench_inverse and
# padface_bench_track of an older build (OLD_DIR holding copies of both
# binaries, e.g. copied from build/bench before the change) and of this
# build, one after the other, so both see the same machine load.
#   scripts/bench-compare.sh OLD_DIR
set -euo pipefail
cd "$(dirname "$0")/.."
old=${1:?usage: scripts/bench-compare.sh OLD_DIR (copies of the old padface_bench_* binaries)}
for b in padface_bench_inverse padface_bench_track; do
  [ -x "$old/$b" ] || { echo "bench-compare: $old/$b: no such binary" >&2; exit 1; }
  echo "=== OLD $b"; "$old/$b"
  echo "=== NEW $b"; "build/bench/$b"
done
