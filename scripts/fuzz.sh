#!/usr/bin/env bash
# libFuzzer runs of every fuzz target in fuzz/ (clang from Debian, with ASan +
# UBSan), each for a set time from a seed corpus of the repository's own
# files. Prints per target: executions, coverage (edges) after the seeds and
# at the end, and crashes (crash-* files kept in build-fuzz/artifacts/).
# Outside CI: CTest runs the same targets briefly without libFuzzer.
# Usage: scripts/fuzz.sh [SECONDS_PER_TARGET (default 60)] [TARGET ...]
#   TARGET: model_files neutral_prior sidecar csv fap cli_values regression frame_source
#           profiles options
set -euo pipefail
cd "$(dirname "$0")/.."
SECS="${1:-60}"
shift || true
TARGETS=("$@")
[ ${#TARGETS[@]} -gt 0 ] || TARGETS=(model_files neutral_prior sidecar csv fap cli_values regression frame_source profiles
                             options)
B=build-fuzz
command -v clang++ >/dev/null || { echo "fuzz.sh: needs clang (scripts/install-deps.sh)"; exit 1; }
if [ ! -f "$B/build.ninja" ]; then
  CC=clang CXX=clang++ cmake -S . -B "$B" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DBUILD_TESTING=OFF -DPADFACE_LIBFUZZER=ON \
    -DCMAKE_CXX_FLAGS="-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined"
fi
cmake --build "$B" -j2 --target $(printf 'padface_fuzz_%s ' "${TARGETS[@]}")
export ASAN_OPTIONS="detect_leaks=0:allocator_may_return_null=1"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
printf '| target | seconds | executions | exec/s | coverage after seeds | coverage at end | new | crashes |\n'
printf '|---|---|---|---|---|---|---|---|\n'
for t in "${TARGETS[@]}"; do
  bin="$B/fuzz/padface_fuzz_$t"
  corpus="$B/corpus/$t"
  art="$B/artifacts/$t"
  mkdir -p "$corpus" "$art"
  while read -r seed; do
    [ -z "$seed" ] && continue
    if [ -d "$seed" ]; then cp -n "$seed"/* "$corpus"/ 2>/dev/null || true; else cp -n "$seed" "$corpus"/; fi
  done <"$B/fuzz/padface_fuzz_$t.seeds"
  log="$B/fuzz_$t.log"
  set +e
  "$bin" -max_total_time="$SECS" -timeout=20 -rss_limit_mb=3072 -max_len=262144 \
    -print_final_stats=1 -artifact_prefix="$art/" "$corpus" >"$log" 2>&1
  set -e
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -1)
  cov0=$(grep -m1 -E 'INITED cov: [0-9]+' "$log" | sed -E 's/.*INITED cov: ([0-9]+).*/\1/')
  cov1=$(grep -E '#[0-9]+.*cov: [0-9]+' "$log" | tail -1 | sed -E 's/.*cov: ([0-9]+).*/\1/')
  crashes=$(find "$art" -name 'crash-*' -o -name 'leak-*' -o -name 'timeout-*' -o -name 'oom-*' | wc -l)
  printf '| %s | %s | %s | %s | %s | %s | %s | %s |\n' "$t" "$SECS" "${execs:-?}" "${rate:-?}" \
    "${cov0:-?}" "${cov1:-?}" "$(( ${cov1:-0} - ${cov0:-0} ))" "$crashes"
done
