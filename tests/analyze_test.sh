#!/usr/bin/env bash
# padface analyze end to end on the CREMA-D clips (real data): one CSV per
# clip with every frame, PAD and sigmas, and the HAP clip with the highest
# mean P. Exit 77 (skip) without the data unless PADFACE_REQUIRE_DATA=1.
# Usage: analyze_test.sh PADFACE DATA_ROOT
set -u
PADFACE="$1"
DATA="${PADFACE_DATA:-$2}"
DIR="$DATA/videos/crema-d"
if [ ! -d "$DIR" ]; then
  if [ "${PADFACE_REQUIRE_DATA:-0}" = 1 ]; then echo "FAIL: required data missing: $DIR"; exit 1; fi
  echo "SKIP: $DIR not found (set PADFACE_DATA)"; exit 77
fi
TMP="$(mktemp -d)"
trap 'rm -rf "$TMP"' EXIT
passed=0; failed=0
ok() { passed=$((passed + 1)); }
bad() { echo "FAIL: $*"; failed=$((failed + 1)); }
"$PADFACE" analyze "$DIR"/*.flv -o "$TMP" --jsonl --fap --report >"$TMP/summary.txt" 2>"$TMP/log.txt" && ok || bad "analyze exit $?"
cat "$TMP/summary.txt"
for emo in ANG DIS FEA HAP NEU SAD; do
  f="$TMP/1001_DFA_${emo}_XX.pad.csv"
  [ -s "$f" ] && ok || { bad "$f missing"; continue; }
  rows=$(($(wc -l <"$f") - 1))
  [ "$rows" -ge 50 ] && ok || bad "$emo: only $rows rows"
  head -1 "$f" | grep -q "P,A,D,sigma_P,sigma_A,sigma_D,residual,nearest_word" && ok || bad "$emo: header"
  [ "$(wc -l <"$TMP/1001_DFA_${emo}_XX.pad.jsonl")" -eq "$rows" ] && ok || bad "$emo: jsonl rows"
  [ "$(grep -v '^#' "$TMP/1001_DFA_${emo}_XX.fap" | head -1 | awk '{ print $4 }')" = "$rows" ] && ok || bad "$emo: fap frames"
  h="$TMP/1001_DFA_${emo}_XX.html"
  grep -q "<svg" "$h" && grep -q 'src="1001_DFA_'"$emo"'_XX.kf1.avatar.jpg"' "$h" && ok || bad "$emo: report"
  [ -s "$TMP/1001_DFA_${emo}_XX.kf1.face.jpg" ] && ok || bad "$emo: keyframe image"
done
[ "$(grep -c 'href="1001_DFA_' "$TMP/index.html")" -eq 6 ] && ok || bad "index.html does not link the 6 pages"
best=$(awk 'NR > 1 && $1 ~ /^1001/ { if ($4 > m || m == "") { m = $4; b = $1 } } END { print b }' "$TMP/summary.txt")
[ "$best" = "1001_DFA_HAP_XX.flv" ] && ok || bad "highest mean P is $best, not HAP"
# The category prior on video (the category filter) is the default since
# issue 13's fourth round: the run above used it. The weak prior stays an
# option (--prior neutral): accepted, HAP still the highest mean P, and the
# default is steadier than it on the same clips (median |second difference|
# of PAD).
"$PADFACE" analyze "$DIR"/*.flv -o "$TMP/weak" --prior neutral >"$TMP/weak.txt" 2>&1 && ok || bad "analyze --prior neutral exit $?"
best=$(awk 'NR > 1 && $1 ~ /^1001/ { if ($4 > m || m == "") { m = $4; b = $1 } } END { print b }' "$TMP/weak.txt")
[ "$best" = "1001_DFA_HAP_XX.flv" ] && ok || bad "weak prior: highest mean P is $best, not HAP"
python3 - "$TMP/weak" "$TMP" <<'PY' && ok || bad "category filter (default) not steadier than the weak temporal prior"
import csv, glob, os, statistics, sys
def jitter(d):
    out = []
    for f in sorted(glob.glob(os.path.join(d, "*.pad.csv"))):
        r = [tuple(float(x[k]) for k in "PAD") for x in csv.DictReader(open(f)) if x["residual"]]
        out += [abs(r[i][k] - 2 * r[i - 1][k] + r[i - 2][k]) for i in range(2, len(r)) for k in range(3)]
    return statistics.median(out)
weak, cat = jitter(sys.argv[1]), jitter(sys.argv[2])
print(f"median |second difference| of PAD: weak temporal {weak:.4f}, category filter {cat:.4f}")
sys.exit(0 if cat < weak else 1)
PY
# The clip posterior (--clip-posterior, issue 13's thirteenth round: the
# clip neutral is the learned model's posterior given every frame): every
# row reads against the clip's estimated neutral, HAP still the highest mean P.
"$PADFACE" analyze "$DIR"/*.flv -o "$TMP/two" --clip-posterior >"$TMP/two.txt" 2>&1 && ok || bad "analyze --clip-posterior exit $?"
best=$(awk 'NR > 1 && $1 ~ /^1001/ { if ($4 > m || m == "") { m = $4; b = $1 } } END { print b }' "$TMP/two.txt")
[ "$best" = "1001_DFA_HAP_XX.flv" ] && ok || bad "--clip-posterior: highest mean P is $best, not HAP"
for f in "$TMP"/two/1001_DFA_*_XX.pad.csv; do
  awk -F, 'NR > 1 && $NF != "estimated" { bad = 1 } END { exit bad }' "$f" && ok || bad "$f: a row not against the estimated neutral"
done
# The default two-pass read (issue 13, fourteenth round) of a clip that
# holds one look (each CREMA-D clip: calm face only, or an expression
# without calm face) is the causal one-pass read, byte for byte.
"$PADFACE" analyze "$DIR"/*.flv -o "$TMP/one" --one-pass >"$TMP/one.txt" 2>&1 && ok || bad "analyze --one-pass exit $?"
for f in "$TMP"/one/1001_DFA_*_XX.pad.csv; do
  cmp -s "$f" "$TMP/$(basename "$f")" && ok || bad "$f: --one-pass differs from the default on a clip of one look"
done
"$PADFACE" analyze "$DIR"/1001_DFA_HAP_XX.flv -o "$TMP/both" --one-pass --clip-posterior >/dev/null 2>&1
[ $? -eq 2 ] && ok || bad "--one-pass with --clip-posterior must be a usage error (exit 2)"
"$PADFACE" analyze "$TMP/none.mp4" -o "$TMP" >/dev/null 2>&1
[ $? -eq 1 ] && ok || bad "missing input must exit 1"
echo "analyze: $passed passed, $failed failed"
[ "$failed" -eq 0 ]
