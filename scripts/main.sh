#!/usr/bin/env bash
# The main job at this stage (no live puppeteer yet): the whole pipeline, end
# to end, on the bundled recording recordings/avatar_pad_track.mp4 (the
# avatar rendered along a known PAD track, recordings/avatar_pad_track.csv):
#   frames -> dlib landmarks -> PEPs -> PAD with sigmas (padface analyze),
# then the forward path PAD -> PEP -> FAP -> avatar as the paper's Figure 8
# contact sheet (padface render --sheet). Outputs go to out/main/.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/build.sh >/dev/null
PADFACE=build/apps/padface/padface
OUT=out/main
mkdir -p "$OUT"
echo "== padface analyze recordings/avatar_pad_track.mp4 (PAD track drawn on the avatar, read back)"
"$PADFACE" analyze recordings/avatar_pad_track.mp4 -o "$OUT"
echo
echo "== mean estimated P per second vs the drawn track"
awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == "P") p = i }
         NR > 1 { s = int($2); sum[s] += $p; n[s]++ }
         END { for (k = 0; k < 10; k++) if (n[k]) printf "  t=%ds  estimated P %+.2f\n", k, sum[k] / n[k] }' \
  "$OUT/avatar_pad_track.pad.csv"
echo "  drawn: neutral 0-1 s, happy (P +0.55) 2-3 s, angry (-0.40) 4-5 s, surprise (+0.34) 6-7 s, sad (-0.18) 8 s"
echo
echo "== padface render --sheet (the paper's Figure 8)"
"$PADFACE" render --sheet -o "$OUT/sheet.png"
echo
echo "outputs: $OUT/avatar_pad_track.pad.csv, $OUT/sheet.png"
