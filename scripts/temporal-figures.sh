#!/usr/bin/env bash
# The PAD priors on video (issue 13 item 4): `padface analyze` of the bundled
# recordings (recordings/*.mp4) and the CREMA-D clips under three settings,
# then jitter (median |second difference| of PAD) and accuracy
# (scripts/temporal_figures.py):
#   weak      the prior toward neutral with its temporal prior (--prior neutral;
#             the video default before issue 13's fourth round)
#   frame     the category prior per frame (--prior categories --no-temporal)
#   filter    the category filter (the video default since the fourth round:
#             --prior categories, temporal on, --category-hold 0.5
#             --category-tau 1)
#   filter03  the category filter with the third round's constants (hold
#             0.3 s, PAD time constant 0.1 s)
#   filter2s  the category filter with a 2 s hold and a 1 s PAD time constant
# Usage: scripts/temporal-figures.sh [OUT_DIR]   (default out/temporal-figures)
# Needs build/ (scripts/build.sh) and the data root (../shared/data or PADFACE_DATA).
# TEMPORAL_FIGURES_FLAGS: extra options for every run (e.g.
# --neutral-noise-full-covariance, issue 13's seventeenth round).
set -euo pipefail
cd "$(dirname "$0")/.."
PADFACE=${PADFACE_BIN:-build/apps/padface/padface}
DATA=${PADFACE_DATA:-../shared/data}
OUT=${1:-out/temporal-figures}
read -r -a X <<<"${TEMPORAL_FIGURES_FLAGS:-}"
[ -x "$PADFACE" ] || { echo "temporal-figures: no $PADFACE (run scripts/build.sh)" >&2; exit 1; }
[ -d "$DATA/videos/crema-d" ] || { echo "temporal-figures: no $DATA/videos/crema-d" >&2; exit 1; }
run() {
  local name=$1
  shift
  "$PADFACE" analyze recordings/*.mp4 "$DATA/videos/crema-d" -o "$OUT/$name" --force "$@" "${X[@]}" \
    >"$OUT/$name.log" 2>&1 || { cat "$OUT/$name.log" >&2; exit 1; }
}
mkdir -p "$OUT"
run weak --prior neutral
run frame --prior categories --no-temporal
run filter --prior categories
run filter03 --prior categories --category-hold 0.3 --category-tau 0.1
run filter2s --prior categories --category-hold 2 --category-tau 1
python3 scripts/temporal_figures.py "$OUT" recordings/avatar_pad_track.csv weak frame filter filter03 filter2s
