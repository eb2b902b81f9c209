#!/usr/bin/env bash
# The closed loop of the avatar (issue 14): the bundled recording
# recordings/avatar_pad_track.mp4 is the avatar rendered along the PAD track
# of recordings/avatar_pad_track.csv; this reads it back (dlib landmarks ->
# PEPs -> PAD) with the avatar's own resting neutral as the neutral image,
# and prints per segment of the track the mean estimated P, A, D next to the
# drawn ones, and whether each is within 0.15.
#   scripts/closed-loop.sh [OUT]     (default out/closed_loop; needs build/)
# Exit 0 when every segment is within 0.15 in P, A and D, 1 otherwise.
# The PAD is estimated as `analyze` does by default (the category filter,
# since round 4 of issue 13); PADFACE_LOOP_FLAGS replaces the analyze flags
# (e.g. "--no-temporal" for the per-frame category prior, "--prior neutral
# --no-temporal" for the weak prior per frame, the earlier rounds' setting). The neutral is rendered at the recording's frame
# size (LOOP_SIZE, default 480x360 as in the recording's recipe, README
# "Closed loop"): at another size dlib places the landmarks of the same face
# a little differently and the whole track reads shifted (at 640x480 the
# neutral segment read P -0.18).
set -euo pipefail
cd "$(dirname "$0")/.."
OUT="${1:-out/closed_loop}"
PADFACE="${PADFACE:-build/apps/padface/padface}"
read -r -a FLAGS <<< "${PADFACE_LOOP_FLAGS-}"
mkdir -p "$OUT"
"$PADFACE" render --size "${LOOP_SIZE:-480x360}" -o "$OUT/avatar_neutral.png" >/dev/null
"$PADFACE" analyze recordings/avatar_pad_track.mp4 --neutral "$OUT/avatar_neutral.png" --force \
  "${FLAGS[@]}" -o "$OUT" >/dev/null 2>&1 ||
  { echo "$0: padface analyze failed" >&2; exit 1; }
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
      printf "  %-9s %3.1f-%-3.1f %+5.2f %+5.2f %+5.2f      %+5.2f %+5.2f %+5.2f      %.2f%s\n", name[i], t0[i], t1[i],
             dp[i], da[i], dd[i], p, a, d, m, (m > tol) ? "  (over 0.15)" : ""
    }
    printf "  every segment within %.2f of the drawn PAD: %s\n", tol, ok ? "yes" : "no"
    exit ok ? 0 : 1
  }' "$OUT/avatar_pad_track.pad.csv"
