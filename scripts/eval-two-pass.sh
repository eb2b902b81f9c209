#!/usr/bin/env bash
# The two-pass reads of `padface analyze` (issue 13, thirteenth and
# fourteenth rounds) against the causal read: the bundled recordings
# (recordings/*.mp4), the six CREMA-D clips (actor 1001, no neutral) and,
# with ffmpeg, the joined clips of scripts/make-joined-clips.sh (the actor's
# NEU clip before and after each expressive clip; made in OUT_DIR/joined,
# never committed) analysed
#   one_pass        --one-pass: the causal stranger neutral (live and replay
#                   read so too; the default before the fourteenth round)
#   two_pass        the default since the fourteenth round: the causal
#                   neutral run over the whole clip first; a clip with both
#                   calm face and expression measured against its calm
#                   frames' neutral, any other read as one_pass
#   clip_posterior  --clip-posterior (the thirteenth round's --two-pass): the
#                   learned model's posterior given every frame
#   old_two_pass    with PADFACE_OLD_BIN (a padface built before the
#                   thirteenth round): its --two-pass
# then per run the CREMA-D table of scripts/eval-unseen.sh section 3 (mean
# PAD per clip over the tracked frames, NEU mean P, HAP highest, nearest
# category right), scripts/temporal_figures.py (jitter, the avatar track
# against its drawn PAD, its sigma coverage) and scripts/joined_figures.py
# (each joined clip's expressive part: mean PAD, nearest category).
# Usage: scripts/eval-two-pass.sh [OUT_DIR]   (default out/eval-two-pass)
# Needs build/ (scripts/build.sh) and the data root (../shared/data or PADFACE_DATA).
set -euo pipefail
cd "$(dirname "$0")/.."
P=${PADFACE_BIN:-build/apps/padface/padface}
OLD=${PADFACE_OLD_BIN:-}
DATA=${PADFACE_DATA:-../shared/data}
OUT=${1:-out/eval-two-pass}
[ -x "$P" ] || { echo "eval-two-pass: no $P (run scripts/build.sh)" >&2; exit 1; }
[ -d "$DATA/videos/crema-d" ] || { echo "eval-two-pass: no $DATA/videos/crema-d" >&2; exit 1; }
mkdir -p "$OUT"
configs=(one_pass two_pass clip_posterior)
joined=()
if command -v ffmpeg >/dev/null && command -v ffprobe >/dev/null; then
  [ -f "$OUT/joined/parts.csv" ] || scripts/make-joined-clips.sh "$OUT/joined"
  joined=("$OUT/joined")
else
  echo "eval-two-pass: no ffmpeg: the joined clips are left out (apt-get install ffmpeg)" >&2
fi
run() {
  local name=$1 bin=$2
  shift 2
  "$bin" analyze recordings/*.mp4 "$DATA/videos/crema-d" "${joined[@]}" -o "$OUT/$name" --force "$@" \
    >"$OUT/$name.log" 2>&1 || { cat "$OUT/$name.log" >&2; exit 1; }
}
run one_pass "$P" --one-pass
run two_pass "$P"
run clip_posterior "$P" --clip-posterior
if [ -n "$OLD" ]; then
  run old_two_pass "$OLD" --two-pass
  configs+=(old_two_pass)
fi
python3 - "$OUT" "${configs[@]}" <<'PY'
import csv, sys
CAT = {"ANG": (-0.59, 0.08, 0.47), "DIS": (-0.59, -0.01, 0.40), "FEAR": (-0.08, 0.18, -0.39),
       "HAP": (0.63, 0.40, 0.29), "NEU": (0.03, -0.04, -0.07), "SAD": (-0.28, -0.12, -0.37),
       "SUR": (0.41, 0.55, 0.19)}  # DESIGN.md, category PAD (paper Table 6)
def nearest(p):
    return min(CAT, key=lambda c: sum((a - b) ** 2 for a, b in zip(p, CAT[c])))
def rows(path):
    with open(path) as fh:
        return [r for r in csv.DictReader(fh) if r["state"] != "lost" and r["P"] != ""]
out = sys.argv[1]
emos = ["ANG", "DIS", "FEA", "HAP", "NEU", "SAD"]
truth = {"ANG": "ANG", "DIS": "DIS", "FEA": "FEAR", "HAP": "HAP", "NEU": "NEU", "SAD": "SAD"}
print("## CREMA-D actor 1001 without neutral (mean PAD over the tracked frames of each clip)\n")
print("| run | " + " | ".join(emos) + " | NEU mean P | HAP highest P | nearest category right |")
print("|---|---|---|---|---|---|---|---|---|---|")
for run in sys.argv[2:]:
    means = {}
    for emo in emos:
        r = rows(f"{out}/{run}/1001_DFA_{emo}_XX.pad.csv")
        means[emo] = tuple(sum(float(x[k]) for x in r) / len(r) for k in "PAD")
    right = sum(nearest(means[e]) == truth[e] for e in means)
    hap_best = max(means, key=lambda e: means[e][0]) == "HAP"
    cells = " | ".join(f"{means[e][0]:+.2f},{means[e][1]:+.2f},{means[e][2]:+.2f} ({nearest(means[e])})" for e in emos)
    print(f"| {run} | {cells} | {means['NEU'][0]:+.3f} | {'yes' if hap_best else 'no'} | {right} / 6 |")
print()
PY
python3 scripts/temporal_figures.py "$OUT" recordings/avatar_pad_track.csv "${configs[@]}"
if [ ${#joined[@]} -gt 0 ]; then
  python3 scripts/joined_figures.py "$OUT" "$OUT/joined/parts.csv" "${configs[@]}"
fi
