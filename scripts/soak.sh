#!/usr/bin/env bash
# Soak, outside CI. Two parts:
#  1. a recording replayed in a loop through the full per-frame pipeline
#     (build/bench/padface_soak) for PIPELINE_SECONDS (default 3600),
#     printing every EVERY seconds (default 60) the resident memory, open
#     descriptors and mean / max per-frame time, then the change from the
#     second report (after warm-up) to the last;
#  2. the live loop on a fake camera streaming in real time and unplugged
#     every 30 s (build/bench/padface_soak_live) for LIVE_SECONDS (default
#     1800), its memory and descriptors sampled every EVERY seconds.
# Usage: scripts/soak.sh [PIPELINE_SECONDS] [LIVE_SECONDS] [EVERY] [CLIP]
#   (0 skips a part)
set -euo pipefail
cd "$(dirname "$0")/.."
PSECS="${1:-3600}"
LSECS="${2:-1800}"
EVERY="${3:-60}"
CLIP="${4:-recordings/warped_astronaut.mp4}"
cmake --build build -j2 --target padface_soak padface_soak_live >/dev/null
T="$(mktemp -d)"
trap 'rm -rf "$T"' EXIT

verdict() {  # LOG: columns elapsed frames rss fds [mean_ms]
  awk 'NR == 1 { next }
       { n++; rss[n] = $3; fds[n] = $4; ms[n] = $5 }
       END {
         if (n < 3) { print "  too few reports for a verdict"; exit }
         printf "  %d reports; RSS %.1f -> %.1f MB (%+.1f MB after the first interval); descriptors %d -> %d", n, rss[2], rss[n], rss[n] - rss[2], fds[2], fds[n]
         if (ms[2] > 0) printf "; mean per-frame time %.2f -> %.2f ms (%+.0f%%)", ms[2], ms[n], 100 * (ms[n] - ms[2]) / ms[2]
         printf "\n"
       }' "$1"
}

if [ "$PSECS" != 0 ]; then
  echo "== pipeline soak: $CLIP in a loop, $PSECS s"
  build/bench/padface_soak "$CLIP" --seconds "$PSECS" --every "$EVERY" | tee "$T/pipeline.log"
  verdict "$T/pipeline.log"
fi

if [ "$LSECS" != 0 ]; then
  echo "== live soak: fake camera, real time, unplugged every 30 s, $LSECS s"
  # The window path (the headless path ends at an unplug instead of waiting).
  xvfb-run -a -s "-screen 0 1280x720x24" build/bench/padface_soak_live --seconds "$LSECS" \
    -o "$T/live.mp4" >"$T/live_result.txt" 2>&1 &
  pid=$!
  start=$(date +%s)
  printf '%8s %8s %9s %5s\n' elapsed frames rss_mb fds | tee "$T/live.log"
  while kill -0 "$pid" 2>/dev/null; do
    sleep "$EVERY"
    kill -0 "$pid" 2>/dev/null || break
    lp=$(pgrep -n -f "padface_soak_live --seconds" || echo "$pid")
    rss=$(awk '/^VmRSS:/ { print $2 / 1024 }' "/proc/$lp/status" 2>/dev/null || echo 0)
    fds=$(ls "/proc/$lp/fd" 2>/dev/null | wc -l)
    printf '%7ds %8s %9.1f %5d\n' $(( $(date +%s) - start )) - "$rss" "$fds" | tee -a "$T/live.log"
  done
  wait "$pid" || true
  cat "$T/live_result.txt"
  verdict "$T/live.log"
fi
