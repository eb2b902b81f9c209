#!/usr/bin/env bash
# Every speed figure users feel (issue 18), before and after, in one run:
# light commands, start-up to the first analysed frame, shape-model load,
# batch throughput (six CREMA-D clips and one long clip, 1 and 2 jobs) against
# the per-frame floor, peak memory, the live window idle and under load, and
# tracking against its floor.
#
#   scripts/bench-speed.sh [OLD_BUILD_DIR | OLD_REVISION]
#
# The old side: a build directory of the revision to compare with (its
# apps/padface/padface and bench/), or a revision, exported to .bench-old/
# and built there (ccache makes that quick). Default: 0446bb5, main before
# the speed work of issue 18.
# The machine is shared and noisy: compare the old and new figures of one
# run (ratios), not figures of different runs. Wall times are the best of a
# few repetitions.
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD
DATA=${PADFACE_DATA:-$ROOT/../shared/data}
NEW=$ROOT/build
cmake --build "$NEW" -j2 --target padface padface_bench_track padface_bench_live >/dev/null

OLD=${1:-0446bb5}
if [ ! -d "$OLD" ]; then
  REV=$(git rev-parse --verify "$OLD^{commit}")
  SRC=$ROOT/.bench-old
  if [ "$(cat "$SRC/.rev" 2>/dev/null)" != "$REV" ]; then
    rm -rf "$SRC" && mkdir -p "$SRC"
    git archive "$REV" | tar -x -C "$SRC"
    echo "$REV" > "$SRC/.rev"
  fi
  [ -f "$SRC/build/build.ninja" ] ||
    cmake -S "$SRC" -B "$SRC/build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
      -DPADFACE_DATA_ROOT="$DATA" >/dev/null
  cmake --build "$SRC/build" -j2 --target padface padface_bench_track padface_bench_live >/dev/null
  OLD=$SRC/build
fi
OLD=$(cd "$OLD" && pwd)
echo "old: $OLD$( [ -f "$OLD/../.rev" ] && echo " ($(git log -1 --format=%h "$(cat "$OLD/../.rev")"))")"
echo "new: $NEW ($(git log -1 --format=%h)$(git diff --quiet || echo ', with uncommitted changes'))"
echo "machine: $(nproc) cores, load average $(cut -d' ' -f1-3 /proc/loadavg)"

TMP=$(mktemp -d /tmp/padface_bench_speed.XXXXXX)
BUSY=""
cleanup() {
  [ -n "$BUSY" ] && kill "$BUSY" 2>/dev/null || true
  rm -rf "$TMP"
}
trap cleanup EXIT

# best_wall N CMD...: the best wall time of N runs, seconds (output discarded).
best_wall() {
  local n=$1 best=""
  shift
  for _ in $(seq "$n"); do
    local t0=$EPOCHREALTIME
    "$@" >/dev/null 2>&1 || true
    best=$(awk -v a="$t0" -v b="$EPOCHREALTIME" -v m="$best" \
      'BEGIN { d = b - a; if (m != "" && m < d) d = m; printf "%.3f", d }')
  done
  echo "$best"
}
ratio() { awk -v a="$1" -v b="$2" 'BEGIN { printf "%.1f", a / b }'; }

echo
echo "== light commands: wall time, best of 5 (target: well under 0.1 s)"
printf '%-34s %9s %9s %8s\n' command old new old/new
for args in "emotion happy" "forward --emotion happy" "questionnaire --answers 1,1,1,1,1,1,1,1,1,1,1,1" \
            "--help" "bogus-command" "emotion --bogus" "analyze --bogus" "analyze --fps" \
            "render --help" "db build --help"; do
  # shellcheck disable=SC2086
  o=$(best_wall 5 "$OLD/apps/padface/padface" $args)
  # shellcheck disable=SC2086
  n=$(best_wall 5 "$NEW/apps/padface/padface" $args)
  printf '%-34s %8ss %8ss %7sx\n' "$args" "$o" "$n" "$(ratio "$o" "$n")"
done

echo
echo "== start-up to the first analysed frame, whole process: analyze of one JAFFE image, best of 3"
IMG=$(find "$DATA/jaffe" -name '*.tiff' -o -name '*.png' -o -name '*.jpg' 2>/dev/null | sort | head -1)
o=$(best_wall 3 "$OLD/apps/padface/padface" analyze -o "$TMP/still_old" --force "$IMG")
n=$(best_wall 3 "$NEW/apps/padface/padface" analyze -o "$TMP/still_new" --force "$IMG")
echo "$(basename "$IMG"): old ${o} s, new ${n} s ($(ratio "$o" "$n")x)"

echo
echo "== in-process start-up and model load (padface_bench_track, one core)"
CREMA=$DATA/videos/crema-d
"$OLD/bench/padface_bench_track" "$CREMA/1001_DFA_HAP_XX.flv" > "$TMP/track_old.txt" 2>&1
"$NEW/bench/padface_bench_track" "$CREMA/1001_DFA_HAP_XX.flv" > "$TMP/track_new.txt" 2>&1
for v in old new; do
  grep -E "^start-up|^loading" "$TMP/track_$v.txt" | sed "s/^/$v: /"
done

echo
echo "== batch throughput: analyze, wall time and peak memory (/usr/bin/time)"
frames() { python3 - "$@" <<'EOF'
import sys, glob
print(sum(max(0, sum(1 for _ in open(f)) - 1) for f in glob.glob(sys.argv[1] + "/*.pad.csv")))
EOF
}
batch() {  # batch NAME BINARY JOBS INPUTS...
  local name=$1 bin=$2 jobs=$3
  shift 3
  rm -rf "$TMP/out"
  /usr/bin/time -f "%e %M" -o "$TMP/time.txt" "$bin" analyze -j "$jobs" -o "$TMP/out" "$@" >/dev/null 2>&1
  read -r wall rss < "$TMP/time.txt"
  local n
  n=$(frames "$TMP/out")
  python3 -c "import sys; w=float(sys.argv[2]); n=int(sys.argv[3]); print(f'{sys.argv[1]:<28} {n:5d} frames {w:7.2f} s {n/w:7.1f} fps  peak {int(sys.argv[4])/1024:6.0f} MB')" \
    "$name" "$wall" "$n" "$rss"
  echo "$wall" > "$TMP/wall_${name// /_}"
}
SHORT=("$CREMA"/*.flv)
LONG=$DATA/videos/clips/WolfgangLanger_Pexels.mp4
for v in old new; do
  bin=$OLD/apps/padface/padface
  [ $v = new ] && bin=$NEW/apps/padface/padface
  for j in 1 2; do batch "$v six CREMA-D -j $j" "$bin" $j "${SHORT[@]}"; done
  for j in 1 2; do batch "$v long clip -j $j" "$bin" $j "$LONG"; done
done
w() { cat "$TMP/wall_${1// /_}"; }
floor_ms=$(sed -n 's/^  floor .* \([0-9.]*\) ms\/frame.*/\1/p' "$TMP/track_new.txt")
nshort=$(rm -rf "$TMP/out" && "$NEW/apps/padface/padface" analyze -o "$TMP/out" "${SHORT[@]}" >/dev/null 2>&1; frames "$TMP/out")
python3 - "$(w 'old six CREMA-D -j 2')" "$(w 'new six CREMA-D -j 2')" "$(w 'new six CREMA-D -j 1')" \
  "$(w 'new long clip -j 1')" "$(w 'new long clip -j 2')" "$floor_ms" "$nshort" <<'EOF'
import sys
old2, new2, new1, long1, long2, floor_ms, n = map(float, sys.argv[1:])
print(f"six CREMA-D clips -j 2: {old2 / new2:.1f}x faster than the old build (target >= 5x)")
print(f"six CREMA-D clips, new: -j 2 is {new1 / new2:.2f}x -j 1 (target >= 1.8x); long clip: "
      f"{long1 / long2:.2f}x (one input: jobs are per input)")
floor_s = floor_ms / 1000 * n
print(f"per-frame floor (decode + one shape prediction, bench_track on a CREMA-D clip, one core) "
      f"{floor_ms:.2f} ms x {int(n)} frames = {floor_s:.2f} s on one core; -j 2 wall {new2:.2f} s = "
      f"{new2 / floor_s:.2f}x the one-core floor, {new2 / (floor_s / 2):.2f}x the two-core floor "
      f"(target <= 1.3x)")
EOF

echo
echo "== tracking vs floor (padface_bench_track on a CREMA-D clip)"
for v in old new; do
  grep -E "^  (floor|tracker|track|floor_rs) |^ratios|^where" "$TMP/track_$v.txt" | sed "s/^/$v: /"
done

echo
echo "== live window at 640x480 (padface_bench_live, 10 s per row)"
CLIP=$DATA/videos/clips/WolfgangLanger_Pexels.mp4
"$NEW/bench/padface_bench_live" "$CLIP" 10 2>&1 | grep -E "^window|^no display" | sed 's/^/new: /'
# The old benchmark has no loaded row: its idle row runs with a busy core here.
bash -c 'while :; do :; done' &
BUSY=$!
"$OLD/bench/padface_bench_live" "$CLIP" 10 2>&1 | grep -E "^window \(GLFW" |
  sed 's/^window (GLFW, 3 threads, paced)/window under load (one core kept busy by another process)/; s/^/old: /'
kill "$BUSY"
BUSY=""
