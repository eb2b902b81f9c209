#!/usr/bin/env bash
# The main job at this stage: the forward path of the emotion model, end to
# end, for the paper's six basic emotion words (Table 8 / Figure 8):
# PAD -> 18 PEPs -> MPEG-4 FAPs, with the nearest emotion word of each.
# (Later stages grow this into the webcam puppeteer with a bundled recording.)
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/build.sh >/dev/null
PADFACE=build/apps/padface/padface
for word in happy surprise sad scared angry disgusting; do
  echo "=== $word: PAD $("$PADFACE" emotion "$word")"
  "$PADFACE" forward --emotion "$word"
  echo
done
