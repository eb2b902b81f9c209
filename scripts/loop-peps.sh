#!/usr/bin/env bash
# The closed loop of the avatar PEP by PEP (issue 14, twelfth round): for each
# held segment of the PAD track, the PEPs the forward model draws (Eq. 3 at
# the drawn PAD times the gain the profile gives each PEP), the PEPs the
# tracker's measurement reads on the avatar's exact landmarks (every FAP it
# draws, no dlib), dlib on the rendered frame (no encoder), and what the loop
# reads on the mp4 (`analyze`'s PEP columns, the avatar's neutral clip given);
# then the PAD each of those PEP rows gives (`padface estimate --temporal`,
# the category filter as `analyze` uses it, on 2 s of the row held at 15 fps,
# the mean of the second second; the tracked segment's confidences on every
# row, the category PEP offsets on: the neutral is given).
#   scripts/loop-peps.sh [OUT]          (default out/loop_peps; needs build/
#                                        with padface and padface_loop_peps)
# LOOP_PEPS_GAIN: the gain the track is drawn with (a `--gain` text; unset:
# the bundled recording, drawn with the template file's profile, is read
# as it is; set: the track is re-rendered with it, as closed-loop.sh does
# for --gain 1). E.g. LOOP_PEPS_GAIN=1 (the global gain 1, the group and PEP
# factors kept), LOOP_PEPS_GAIN=1,brow=1,eye=1,mouth=1,jaw=1,gaze=1,1.3=1,3.1=1,3.3=1
# (every PEP at Eq. 3's own amplitude).
# Columns: E3 (Eq. 3, gain 1), gain (ExpressionGain::Of), drawn (gain x
# (E3 - E3 at PAD 0)), prim (the exact landmarks without the secondaries:
# the FAP -> mesh scale), geom, dlib, track; the PAD table adds track / gain
# (the tracked PEPs with the avatar's per-PEP gain divided out: its
# expressiveness known to the reader, as a calibration would know it); geom-drawn is the avatar drawing a
# PEP bigger or smaller than the templates say, dlib-geom dlib's reading of
# the drawn face, track-dlib the encoder and the video track.
set -euo pipefail
cd "$(dirname "$0")/.."
OUT="${1:-out/loop_peps}"
PADFACE="${PADFACE:-build/apps/padface/padface}"
BENCH="${LOOP_PEPS_BENCH:-build/bench/padface_loop_peps}"
SIZE="${LOOP_SIZE:-480x360}"
GAIN="${LOOP_PEPS_GAIN-}"
mkdir -p "$OUT"
printf 'time,P,A,D\n0.0,0,0,0\n2.0,0,0,0\n' > "$OUT/avatar_neutral.csv"
gain_args=()
[ -n "$GAIN" ] && gain_args=(--gain "$GAIN")
# The neutral clip as scripts/closed-loop.sh makes it (with the same gain:
# the neutral PAD's small PEPs are drawn with it too).
"$PADFACE" render --trajectory "$OUT/avatar_neutral.csv" --fps 15 --size "$SIZE" "${gain_args[@]}" \
  -o "$OUT/avatar_neutral.mp4" >/dev/null
REC=recordings/avatar_pad_track.mp4
if [ -n "$GAIN" ]; then
  REC="$OUT/avatar_pad_track.mp4"
  "$PADFACE" render --trajectory recordings/avatar_pad_track.csv --fps 15 --size "$SIZE" \
    "${gain_args[@]}" -o "$REC" >/dev/null
fi
"$PADFACE" analyze "$REC" --neutral "$OUT/avatar_neutral.mp4" --force -o "$OUT" >/dev/null 2>&1 ||
  { echo "$0: padface analyze failed" >&2; exit 1; }
CSV="$OUT/$(basename "$REC" .mp4).pad.csv"
"$BENCH" --size "$SIZE" "${gain_args[@]}" --csv "$CSV" --dlib --rows "$OUT/rows.csv"

# The PAD of each row: 30 copies at 15 fps through the category filter.
echo
echo "PAD of each PEP row (estimate --temporal, the category filter; steady state, 2nd second):"
printf '  %-9s %-17s %-17s %-17s %-17s %-17s %-17s %-17s %s\n' segment "drawn PAD" "E3" "drawn (gain)" geom dlib track "track / gain" "loop (analyze)"
names=(neutral happy angry surprise sad)
t0=(0.0 2.0 4.0 6.0 7.9); t1=(1.0 3.0 5.0 7.0 8.1)
pads=("+0.00 +0.00 +0.00" "+0.55 +0.24 +0.28" "-0.40 +0.22 +0.12" "+0.34 +0.34 +0.04" "-0.18 +0.03 -0.14")
header=$(head -1 "$OUT/rows.csv")
for s in 0 1 2 3 4; do
  line="  $(printf '%-9s %-17s' "${names[$s]}" "${pads[$s]}")"
  for c in 0 1 2 3 4 5; do
    row=$(awk -F, -v f=$((10 * s + c)) 'NR > 1 && $1 == f' "$OUT/rows.csv")
    if [ -z "$row" ]; then line+=" $(printf '%-17s' --)"; continue; fi
    {
      echo "$header"
      for i in $(seq 0 29); do echo "$i,${row#*,}"; done
    } > "$OUT/row.csv"
    pad=$("$PADFACE" estimate --peps "$OUT/row.csv" --temporal --fps 15 |
      awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) c[$i] = i; next }
               NR > 16 { p += $(c["P"]); a += $(c["A"]); d += $(c["D"]); n++ }
               END { printf "%+.2f %+.2f %+.2f", p / n, a / n, d / n }')
    line+=" $(printf '%-17s' "$pad")"
  done
  loop=$(awk -F, -v t0="${t0[$s]}" -v t1="${t1[$s]}" '
    NR == 1 { for (i = 1; i <= NF; i++) c[$i] = i; next }
    { t = $(c["timestamp"]); if (t >= t0 - 1e-6 && t <= t1 + 1e-6) {
        p += $(c["P"]); a += $(c["A"]); d += $(c["D"]); n++ } }
    END { if (n) printf "%+.2f %+.2f %+.2f", p / n, a / n, d / n; else printf "--" }' "$CSV")
  echo "$line $loop"
done
rm -f "$OUT/row.csv"
