#!/usr/bin/env bash
# The main job: the webcam puppeteer.
#   camera (/dev/video*) and a display -> padface live --camera (the window)
#   a display, no camera               -> padface live --source on the bundled
#                                         recording recordings/avatar_pad_track.mp4
#   no display                         -> the side-by-side video (input |
#                                         landmarks | avatar) of the bundled
#                                         recording, out/main/live.mp4
# Then, as before, the pipeline end to end on the bundled recording (the
# avatar rendered along a known PAD track, recordings/avatar_pad_track.csv):
#   frames -> dlib landmarks -> PEPs -> PAD with sigmas (padface analyze),
# and the forward path PAD -> PEP -> FAP -> avatar as the paper's Figure 8
# contact sheet (padface render --sheet). Outputs go to out/main/.
# PADFACE_MAIN_SECONDS=S stops the live window after S seconds.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/build.sh >/dev/null
PADFACE=build/apps/padface/padface
OUT=out/main
mkdir -p "$OUT"
SECONDS_FLAG=()
[ -n "${PADFACE_MAIN_SECONDS:-}" ] && SECONDS_FLAG=(--seconds "$PADFACE_MAIN_SECONDS")
camera=""
for d in /dev/video*; do [ -e "$d" ] && { camera="$d"; break; }; done
if [ -n "${DISPLAY:-}${WAYLAND_DISPLAY:-}" ] && [ -n "$camera" ]; then
  echo "== padface live --camera $camera (keys: n neutral, m mode, f mirror, r record, q quit)"
  "$PADFACE" live --camera "$camera" "${SECONDS_FLAG[@]}"
elif [ -n "${DISPLAY:-}${WAYLAND_DISPLAY:-}" ]; then
  echo "== no camera: padface live --source recordings/avatar_pad_track.mp4 (q quits)"
  "$PADFACE" live --source recordings/avatar_pad_track.mp4 --loop "${SECONDS_FLAG[@]}"
else
  echo "== no display: the side-by-side video (input | landmarks | avatar) of the bundled recording"
  "$PADFACE" live --source recordings/avatar_pad_track.mp4 -o "$OUT/live.mp4"
  echo "   it went to $OUT/live.mp4"
fi
echo
echo "== padface analyze recordings/avatar_pad_track.mp4 (PAD track drawn on the avatar, read back)"
"$PADFACE" analyze recordings/avatar_pad_track.mp4 -o "$OUT"
echo
echo "== mean estimated P per second vs the drawn track (stranger neutral)"
awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == "P") p = i }
         NR > 1 { s = int($2); sum[s] += $p; n[s]++ }
         END { for (k = 0; k < 10; k++) if (n[k]) printf "  t=%ds  estimated P %+.2f\n", k, sum[k] / n[k] }' \
  "$OUT/avatar_pad_track.pad.csv"
echo "  drawn: neutral 0-1 s, happy (P +0.55) 2-3 s, angry (-0.40) 4-5 s, surprise (+0.34) 6-7 s, sad (-0.18) 8 s"
echo
echo "== the closed loop: the recording read back with the avatar's own neutral (scripts/closed-loop.sh)"
scripts/closed-loop.sh "$OUT/closed_loop" || true
echo
echo "== padface render --sheet (the paper's Figure 8) and --categories (the 7 JAFFE categories)"
"$PADFACE" render --sheet -o "$OUT/sheet.png"
"$PADFACE" render --categories -o "$OUT/categories.png"
echo
if [ -z "${DISPLAY:-}${WAYLAND_DISPLAY:-}" ]; then
  echo "outputs: $OUT/live.mp4 (the puppeteer without a display), $OUT/avatar_pad_track.pad.csv, $OUT/sheet.png, $OUT/categories.png"
else
  echo "outputs: $OUT/avatar_pad_track.pad.csv, $OUT/sheet.png, $OUT/categories.png"
fi
