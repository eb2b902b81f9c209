#!/usr/bin/env bash
# The closed loop of the avatar (issue 14): the bundled recording
# recordings/avatar_pad_track.mp4 is the avatar rendered along the PAD track
# of recordings/avatar_pad_track.csv (at the default expressiveness gain);
# this reads it back (dlib landmarks -> PEPs -> PAD) with the avatar's own
# neutral given, and prints per segment of the track the mean estimated P,
# A, D next to the drawn ones, and whether each is within 0.15.
#   scripts/closed-loop.sh [OUT]     (default out/closed_loop; needs build/)
# Exit 0 when every segment of the bundled recording is within 0.15 in P, A
# and D, 1 otherwise.
# The avatar's neutral is a neutral clip made as the recording was (`render
# --trajectory` of a held zero PAD, 15 fps, LOOP_SIZE, default 480x360: the
# same renderer, encoder and frame size), given as `--neutral neutral.mp4`,
# so that its frames are tracked as the recording's are (seventh round: the
# PNG read as a still put the chin 3% of the eye distance higher, and the
# same face through the mp4 encoder has its brows read differently: the
# neutral segment read 1.2L +0.42, 1.3R +0.30, 4.1 -0.23 against it).
# LOOP_NEUTRAL=png reads against a PNG (`render --size`) instead, as the
# earlier rounds did (read as a still).
# The PAD is estimated as `analyze` does by default (the category filter,
# since round 4 of issue 13); PADFACE_LOOP_FLAGS replaces the analyze flags
# (e.g. "--no-temporal" for the per-frame category prior, "--prior neutral
# --no-temporal" for the weak prior per frame, the earlier rounds' setting).
# The loop is also run on the track re-rendered at --gain 1 (~15 s;
# LOOP_GAIN1=0 skips it); printed, not part of the exit status. --gain 1 sets
# the global gain only: the profile's group and PEP factors stay (brows 1.3,
# the slant 1.3 2.6, eyes 0.7, 3.1 and the jaw 0.56, 3.3 0.35; twelfth round),
# so it is not Eq. 3's amplitude; LOOP_GAIN1_TEXT replaces its --gain text
# (e.g. 1,brow=1,eye=1,mouth=1,jaw=1,gaze=1,1.3=1,3.1=1,3.3=1 for every PEP
# at Eq. 3's amplitude). Since the twelfth round its neutral clip is drawn
# with the same gain (the avatar's own neutral at that profile: the neutral
# PAD's small PEPs are drawn with the gain too, 1.3 +0.33 at the default
# profile, +0.17 at --gain 1).
# Each recording is also read with the avatar's expressiveness given as well
# as its neutral (twelfth round; printed, not part of the exit status): the
# tracked PEPs divided by the gain the profile gives each PEP
# (build/bench/padface_loop_peps --gains), then `padface estimate
# --temporal` (the same category filter and offsets as analyze, which it
# reproduces exactly on the undivided columns), as a calibration of a
# person's expressiveness would. scripts/loop-peps.sh breaks the loop down
# PEP by PEP.
# Since session 15 `render --trajectory` draws a PAD track with Eq. 3 of the
# PAD interpolated between the keys (it interpolated the keys' PEPs, and Eq. 3
# is quadratic, so the ramps drew faces of no PAD on the line; the twelfth
# round's LOOP_PAD_LINE experiment, padface_loop_peps --pep-track, is now what
# the recording is).
set -euo pipefail
cd "$(dirname "$0")/.."
OUT="${1:-out/closed_loop}"
PADFACE="${PADFACE:-build/apps/padface/padface}"
read -r -a FLAGS <<< "${PADFACE_LOOP_FLAGS-}"
mkdir -p "$OUT"
SIZE="${LOOP_SIZE:-480x360}"
if [ "${LOOP_NEUTRAL:-clip}" = png ]; then
  NEUTRAL="$OUT/avatar_neutral.png"
  "$PADFACE" render --size "$SIZE" -o "$NEUTRAL" >/dev/null
else
  NEUTRAL="$OUT/avatar_neutral.mp4"
  printf 'time,P,A,D\n0.0,0,0,0\n2.0,0,0,0\n' > "$OUT/avatar_neutral.csv"
  "$PADFACE" render --trajectory "$OUT/avatar_neutral.csv" --fps 15 --size "$SIZE" -o "$NEUTRAL" >/dev/null
fi
GAIN1_TEXT="${LOOP_GAIN1_TEXT:-1}"
BENCH="${LOOP_PEPS_BENCH:-build/bench/padface_loop_peps}"

# calibrated PAD_CSV OUT_CSV [GAIN TEXT]: the PEP columns of PAD_CSV divided by
# each PEP's gain (clamped to [-1, 1], as the tracker clamps), read by
# `padface estimate --temporal` into OUT_CSV.
calibrated() {
  local gains
  gains=$("$BENCH" --gains ${3:+--gain "$3"}) || return 1
  awk -F, -v OFS=, -v gains="$gains" '
    BEGIN { n = split(gains, g, "\n"); for (i = 2; i <= n; i++) { split(g[i], f, ","); gain[f[1]] = f[2] } }
    NR == 1 { for (i = 1; i <= NF; i++) if ($i in gain) div[i] = gain[$i]; print; next }
    { for (i in div) if ($i != "") { v = $i / div[i]; $i = v > 1 ? 1 : v < -1 ? -1 : v } print }' \
    "$1" > "$2.in.csv"
  "$PADFACE" estimate --peps "$2.in.csv" --ignore-extra-columns --temporal -o "$2" >/dev/null 2>&1
}

segments() {
# Segments: the hold of each key pose of the track (seconds); the sad pose is
# a single key at 8 s between ramps.
awk -F, -v tol=0.15 '
  BEGIN {
    n = split("neutral:0.0:1.0:0.00:0.00:0.00 happy:2.0:3.0:0.55:0.24:0.28 " \
              "angry:4.0:5.0:-0.40:0.22:0.12 surprise:6.0:7.0:0.34:0.34:0.04 " \
              "sad:7.9:8.1:-0.18:0.03:-0.14", seg, " ")
    for (i = 1; i <= n; i++) { split(seg[i], f, ":"); name[i] = f[1]; t0[i] = f[2]; t1[i] = f[3];
                               dp[i] = f[4]; da[i] = f[5]; dd[i] = f[6] }
  }
  NR == 1 { for (i = 1; i <= NF; i++) col[$i] = i; next }
  { t = $(col["timestamp"]);
    for (i = 1; i <= n; i++) if (t >= t0[i] - 1e-6 && t <= t1[i] + 1e-6) {
      sp[i] += $(col["P"]); sa[i] += $(col["A"]); sd[i] += $(col["D"]); c[i]++ } }
  END {
    printf "  %-9s %-7s %-22s %-22s %s\n", "segment", "time s", "drawn P A D", "read back P A D", "max |error|"
    ok = 1
    for (i = 1; i <= n; i++) {
      if (!c[i]) { printf "  %-9s no frames\n", name[i]; ok = 0; continue }
      p = sp[i] / c[i]; a = sa[i] / c[i]; d = sd[i] / c[i]
      e = p - dp[i]; e = e < 0 ? -e : e; m = e
      e = a - da[i]; e = e < 0 ? -e : e; if (e > m) m = e
      e = d - dd[i]; e = e < 0 ? -e : e; if (e > m) m = e
      if (m > tol) ok = 0
      printf "  %-9s %3.1f-%-3.1f %+5.2f %+5.2f %+5.2f      %+5.2f %+5.2f %+5.2f      %.3f%s\n", name[i], t0[i], t1[i],
             dp[i], da[i], dd[i], p, a, d, m, (m > tol) ? "  (over 0.15)" : ""
    }
    printf "  every segment within %.2f of the drawn PAD: %s\n", tol, ok ? "yes" : "no"
    exit ok ? 0 : 1
  }' "$1"
}
"$PADFACE" analyze recordings/avatar_pad_track.mp4 --neutral "$NEUTRAL" --force \
  "${FLAGS[@]}" -o "$OUT" >/dev/null 2>&1 ||
  { echo "$0: padface analyze failed" >&2; exit 1; }
echo "  the bundled recording (default gain), the neutral given: $(basename "$NEUTRAL")"
status=0
segments "$OUT/avatar_pad_track.pad.csv" || status=1
if [ -x "$BENCH" ] && calibrated "$OUT/avatar_pad_track.pad.csv" "$OUT/avatar_pad_track.calibrated.csv"; then
  echo "  the same, the avatar's expressiveness given too (PEPs / gain; not in the exit status)"
  segments "$OUT/avatar_pad_track.calibrated.csv" || true
else
  echo "  (the read with the avatar's expressiveness given needs $BENCH)"
fi
if [ "${LOOP_GAIN1:-1}" != 0 ]; then
  mkdir -p "$OUT/gain1"
  NEUTRAL1="$NEUTRAL"
  if [ "${LOOP_NEUTRAL:-clip}" != png ]; then
    NEUTRAL1="$OUT/gain1/avatar_neutral_gain1.mp4"
    "$PADFACE" render --trajectory "$OUT/avatar_neutral.csv" --fps 15 --size "$SIZE" --gain "$GAIN1_TEXT" \
      -o "$NEUTRAL1" >/dev/null
  fi
  "$PADFACE" render --trajectory recordings/avatar_pad_track.csv --fps 15 --size "$SIZE" --gain "$GAIN1_TEXT" \
    -o "$OUT/gain1/avatar_pad_track_gain1.mp4" >/dev/null
  "$PADFACE" analyze "$OUT/gain1/avatar_pad_track_gain1.mp4" --neutral "$NEUTRAL1" --force \
    "${FLAGS[@]}" -o "$OUT/gain1" >/dev/null 2>&1 ||
    { echo "$0: padface analyze (gain $GAIN1_TEXT) failed" >&2; exit 1; }
  echo "  the track re-rendered at --gain $GAIN1_TEXT, its neutral too (not in the exit status)"
  segments "$OUT/gain1/avatar_pad_track_gain1.pad.csv" || true
  if [ -x "$BENCH" ] &&
     calibrated "$OUT/gain1/avatar_pad_track_gain1.pad.csv" "$OUT/gain1/avatar_pad_track_gain1.calibrated.csv" "$GAIN1_TEXT"; then
    echo "  the same, the avatar's expressiveness given too (PEPs / gain; not in the exit status)"
    segments "$OUT/gain1/avatar_pad_track_gain1.calibrated.csv" || true
  fi
fi
exit "$status"
