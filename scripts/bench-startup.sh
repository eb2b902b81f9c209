#!/usr/bin/env bash
# Start-up cost of padface-full (issue 18): the shared libraries it loads and
# the wall time of whole processes, an old build beside the new one, in one
# run (old and new runs alternate): `padface-full --version`, `padface analyze` of one JAFFE image, of one
# CREMA-D clip, of the six CREMA-D clips with -j 1 and -j 2, and of one long
# clip (472 frames) with -j 1 and -j 2. Best of N
# (default 5) wall times; compare old with new within the run (the machine is
# shared and noisy).
#
#   scripts/bench-startup.sh OLD_BUILD_DIR [NEW_BUILD_DIR] [N]
#
# OLD_BUILD_DIR / NEW_BUILD_DIR: build trees holding apps/padface/padface and
# padface-full (NEW defaults to ./build). Neither is rebuilt.
set -euo pipefail
cd "$(dirname "$0")/.."
OLD=$(cd "${1:?usage: scripts/bench-startup.sh OLD_BUILD_DIR [NEW_BUILD_DIR] [N]}" && pwd)
NEW=$(cd "${2:-build}" && pwd)
N=${3:-5}
DATA=${PADFACE_DATA:-$PWD/../shared/data}
IMAGE=$DATA/jaffe/images/KA.HA1.29.tiff
CLIPS=("$DATA"/videos/crema-d/*.flv)
LONG=$DATA/videos/clips/WolfgangLanger_Pexels.mp4
[ -f "$IMAGE" ] && [ -f "$LONG" ] && [ ${#CLIPS[@]} -eq 6 ] || { echo "bench-startup: needs $DATA (JAFFE, 6 CREMA-D clips, videos/clips/WolfgangLanger_Pexels.mp4)" >&2; exit 1; }

TMP=$(mktemp -d /tmp/padface_bench_startup.XXXXXX)
trap 'rm -rf "$TMP"' EXIT

# wall CMD...: the wall time of one run, seconds (output discarded; a
# failing run aborts: a figure of a failed command means nothing).
wall() {
  rm -rf "$TMP/out"
  local t0=$EPOCHREALTIME
  "$@" >"$TMP/log" 2>&1 || { echo "bench-startup: failed: $*" >&2; cat "$TMP/log" >&2; exit 1; }
  awk -v a="$t0" -v b="$EPOCHREALTIME" 'BEGIN { printf "%.3f", b - a }'
}

echo "machine: $(nproc) cores, load average $(cut -d' ' -f1-3 /proc/loadavg); best of $N"
printf '%-44s %10s %10s %8s\n' "figure" "old" "new" "old/new"
row() {  # row LABEL OLD NEW
  printf '%-44s %10s %10s %8s\n' "$1" "$2" "$3" "$(awk -v a="$2" -v b="$3" 'BEGIN { printf "%.2fx", a / b }')"
}
needed() { readelf -d "$1/apps/padface/padface-full" | grep -c NEEDED; }
loaded() { ldd "$1/apps/padface/padface-full" | wc -l; }
row "padface-full NEEDED entries" "$(needed "$OLD")" "$(needed "$NEW")"
row "shared libraries loaded (ldd lines)" "$(loaded "$OLD")" "$(loaded "$NEW")"
# Old and new alternate within each repetition, so that a burst of load
# from elsewhere hits both; the best of N is kept per figure.
declare -A BEST
FIGURES=(VERSION IMAGE CLIP J1 J2 L1 L2)
for _ in $(seq "$N"); do
  for side in OLD NEW; do
    dir=${!side}
    for f in "${FIGURES[@]}"; do
      case $f in
        VERSION) t=$(wall "$dir/apps/padface/padface-full" --version) ;;
        IMAGE) t=$(wall "$dir/apps/padface/padface" analyze "$IMAGE" -o "$TMP/out") ;;
        CLIP) t=$(wall "$dir/apps/padface/padface" analyze "${CLIPS[0]}" -o "$TMP/out") ;;
        J1) t=$(wall "$dir/apps/padface/padface" analyze "${CLIPS[@]}" -j 1 -o "$TMP/out") ;;
        J2) t=$(wall "$dir/apps/padface/padface" analyze "${CLIPS[@]}" -j 2 -o "$TMP/out") ;;
        L1) t=$(wall "$dir/apps/padface/padface" analyze "$LONG" -j 1 -o "$TMP/out") ;;
        L2) t=$(wall "$dir/apps/padface/padface" analyze "$LONG" -j 2 -o "$TMP/out") ;;
      esac
      [ -n "$t" ] || exit 1
      key=${side}_$f
      BEST[$key]=$(awk -v t="$t" -v m="${BEST[$key]:-}" 'BEGIN { print (m == "" || t < m) ? t : m }')
    done
  done
done
OLD_VERSION=${BEST[OLD_VERSION]} NEW_VERSION=${BEST[NEW_VERSION]}
OLD_IMAGE=${BEST[OLD_IMAGE]} NEW_IMAGE=${BEST[NEW_IMAGE]}
OLD_CLIP=${BEST[OLD_CLIP]} NEW_CLIP=${BEST[NEW_CLIP]}
OLD_J1=${BEST[OLD_J1]} NEW_J1=${BEST[NEW_J1]}
OLD_J2=${BEST[OLD_J2]} NEW_J2=${BEST[NEW_J2]}
OLD_L1=${BEST[OLD_L1]} NEW_L1=${BEST[NEW_L1]}
OLD_L2=${BEST[OLD_L2]} NEW_L2=${BEST[NEW_L2]}
row "padface-full --version, s" "$OLD_VERSION" "$NEW_VERSION"
row "analyze one JAFFE image, s" "$OLD_IMAGE" "$NEW_IMAGE"
row "analyze one CREMA-D clip, s" "$OLD_CLIP" "$NEW_CLIP"
row "analyze six CREMA-D clips -j 1, s" "$OLD_J1" "$NEW_J1"
row "analyze six CREMA-D clips -j 2, s" "$OLD_J2" "$NEW_J2"
awk -v o1="$OLD_J1" -v o2="$OLD_J2" -v n1="$NEW_J1" -v n2="$NEW_J2" \
  'BEGIN { printf "%-44s %9.2fx %9.2fx\n", "six clips: -j 1 / -j 2 speed-up", o1 / o2, n1 / n2 }'
row "analyze one long clip (472 frames) -j 1, s" "$OLD_L1" "$NEW_L1"
row "analyze one long clip (472 frames) -j 2, s" "$OLD_L2" "$NEW_L2"
awk -v o1="$OLD_L1" -v o2="$OLD_L2" -v n1="$NEW_L1" -v n2="$NEW_L2" \
  'BEGIN { printf "%-44s %9.2fx %9.2fx\n", "long clip: -j 1 / -j 2 speed-up", o1 / o2, n1 / n2 }'
