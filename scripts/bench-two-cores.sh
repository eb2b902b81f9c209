#!/usr/bin/env bash
# The machine's own 2-core ceiling (issue 18): what two concurrent CPU-bound
# processes get against one, for a trivial integer spin loop (the control:
# no memory traffic, one thread) and for padface's own work (a one-clip
# `padface-full analyze -j 1` loop; the decode-ahead thread makes one such
# process use a little more than one core). Each workload is run alone and
# then two copies at once, alternating, N times; `perf stat` gives each
# process's task-clock (CPU) beside its wall time. Read:
#   - pair throughput = 2 x wall(alone) / wall(pair): 2.00x if the second
#     core scales, the ceiling any `-j 2` / `-j 1` is judged against;
#   - CPU per unit of work = task-clock(pair) / task-clock(alone): above 1
#     when two busy cores slow each other down (shared caches, memory, the
#     host's scheduling of the VM's two vCPUs; the kernel's steal ticks
#     during the run are printed at the end);
#   - on-CPU share = task-clock / wall of each process.
#
#   scripts/bench-two-cores.sh [BUILD_DIR] [N]
#
# BUILD_DIR defaults to ./build, N (repetitions, medians) to 5. Needs perf
# (Debian: linux-perf) and a C compiler. Other processes on the machine
# distort every figure: the load average is printed at the start and end.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_ARG=${1:-build}
N=${2:-5}
[[ $N =~ ^[1-9][0-9]*$ ]] || { echo "bench-two-cores: N (repetitions) must be a positive integer, not '$N'" >&2; exit 2; }
# A relative BUILD_DIR is the caller's, not the repository root's.
case $BUILD_ARG in /*) ;; *) BUILD_ARG="$OLDPWD/$BUILD_ARG" ;; esac
[ -d "$BUILD_ARG" ] || { echo "bench-two-cores: no build folder $BUILD_ARG" >&2; exit 1; }
BUILD=$(cd "$BUILD_ARG" && pwd)
DATA=${PADFACE_DATA:-$PWD/../shared/data}
CLIP=$DATA/videos/crema-d/1001_DFA_HAP_XX.flv
FULL=$BUILD/apps/padface/padface-full
[ -f "$CLIP" ] || { echo "bench-two-cores: needs $CLIP" >&2; exit 1; }
[ -x "$FULL" ] || { echo "bench-two-cores: no $FULL (build padface-full)" >&2; exit 1; }
command -v perf >/dev/null || { echo "bench-two-cores: needs perf (apt-get install linux-perf)" >&2; exit 1; }
CC=${CC:-cc}
TMP=$(mktemp -d /tmp/padface_two_cores.XXXXXX)
BG=""  # the background copy of a pair, killed and waited for before $TMP goes
trap '[ -n "$BG" ] && { kill "$BG" 2>/dev/null; wait "$BG" 2>/dev/null; }; rm -rf "$TMP"' EXIT

# The control: a xorshift chain in registers, no memory traffic.
cat >"$TMP/spin.c" <<'C'
#include <stdio.h>
#include <stdlib.h>
int main(int argc, char** argv) {
  unsigned long long x = 88172645463325252ULL, n = strtoull(argv[1], 0, 10), s = 0;
  for (unsigned long long i = 0; i < n; ++i) { x ^= x << 13; x ^= x >> 7; x ^= x << 17; s += x; }
  printf("%llu\n", s);
  return 0;
}
C
"$CC" -O2 -o "$TMP/spin" "$TMP/spin.c"
# The analyze loop: one CREMA-D clip, four whole processes in a row.
cat >"$TMP/analyze.sh" <<SH
#!/usr/bin/env bash
set -e
for k in 1 2 3 4; do
  rm -rf "\$1"
  "$FULL" analyze "$CLIP" -j 1 -o "\$1" >/dev/null
done
SH
chmod +x "$TMP/analyze.sh"

# one TAG CMD...: perf stat of CMD into $TMP/TAG.stat (task-clock in ms and
# wall in s, CSV) plus its wall from the shell's clock into $TMP/TAG.wall.
one() {
  local tag=$1; shift
  local t0=$EPOCHREALTIME
  perf stat -x, -e task-clock -o "$TMP/$tag.stat" -- "$@" >/dev/null 2>"$TMP/$tag.err" ||
    { echo "bench-two-cores: failed: $*" >&2; cat "$TMP/$tag.err" >&2; exit 1; }
  awk -v a="$t0" -v b="$EPOCHREALTIME" 'BEGIN { printf "%.4f\n", b - a }' >"$TMP/$tag.wall"
}
cpu_ms() { awk -F, '$3 ~ /^task-clock/ { printf "%.1f\n", $1 }' "$TMP/$1.stat"; }
median() { sort -g | awk '{ a[NR] = $1 } END { print (NR % 2) ? a[(NR + 1) / 2] : (a[NR / 2] + a[NR / 2 + 1]) / 2 }'; }

echo "machine: $(nproc) cores ($(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //')), load average $(cut -d' ' -f1-3 /proc/loadavg); $N alternating repetitions, medians"
steal0=$(awk '/^cpu /{ print $9 }' /proc/stat)
printf '%-34s %9s %9s %9s %9s %10s %10s %9s\n' workload "wall 1" "wall 2" "CPU 1" "CPU 2" "pair thr." "CPU/work" "on-CPU 2"
run_workload() {  # run_workload NAME CMD...
  local name=$1; shift
  local w1=() w2=() c1=() c2=() on=()
  for ((r = 0; r < N; ++r)); do
    one a "$@" "$TMP/out_a"
    w1+=("$(cat "$TMP/a.wall")"); c1+=("$(cpu_ms a)")
    one p "$@" "$TMP/out_p" &
    BG=$!
    one q "$@" "$TMP/out_q"
    wait "$BG" || exit 1
    BG=""
    for t in p q; do
      w2+=("$(cat "$TMP/$t.wall")"); c2+=("$(cpu_ms $t)")
      on+=("$(awk -v c="$(cpu_ms $t)" -v w="$(cat "$TMP/$t.wall")" 'BEGIN { printf "%.3f", c / 1000 / w }')")
    done
  done
  local mw1 mw2 mc1 mc2 mon
  mw1=$(printf '%s\n' "${w1[@]}" | median); mw2=$(printf '%s\n' "${w2[@]}" | median)
  mc1=$(printf '%s\n' "${c1[@]}" | median); mc2=$(printf '%s\n' "${c2[@]}" | median)
  mon=$(printf '%s\n' "${on[@]}" | median)
  awk -v n="$name" -v w1="$mw1" -v w2="$mw2" -v c1="$mc1" -v c2="$mc2" -v on="$mon" 'BEGIN {
    printf "%-34s %8.3fs %8.3fs %7.0fms %7.0fms %9.2fx %9.2fx %9.2f\n", n, w1, w2, c1, c2, 2 * w1 / w2, c2 / c1, on }'
}
run_workload "integer spin loop (control)" "$TMP/spin" 1500000000
run_workload "analyze one CREMA-D clip x4" "$TMP/analyze.sh"
steal1=$(awk '/^cpu /{ print $9 }' /proc/stat)
echo "wall 1 / CPU 1: one process alone; wall 2 / CPU 2: each of two at once (medians of the 2N); pair thr. = 2 x wall 1 / wall 2; CPU/work = CPU 2 / CPU 1"
echo "steal reported by the kernel during the run: $((steal1 - steal0)) ticks; load average at the end $(cut -d' ' -f1-3 /proc/loadavg)"
