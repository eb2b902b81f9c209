#!/usr/bin/env bash
# Bad input across the padface commands (issue 17): each case runs one
# command on one kind of bad input and checks its exit code, that its message
# holds the expected words, and where a file was at stake that the file is
# unchanged. Prints the README's Reliability table (kind | command | exit |
# message); fails when any case differs. No external data.
# Usage: bad_input_test.sh PADFACE SOURCE_ROOT [TABLE_OUT.md]
set -u
PADFACE="$1"
SRC="$2"
TABLE_OUT="${3:-}"
T="$(mktemp -d)"
trap 'rm -rf "$T"' EXIT
cd "$T" || exit 1
passed=0
failed=0
TABLE="| # | bad input | command | exit | message (first line) |
|---|---|---|---|---|"
n=0

# check KIND EXPECTED_RC WORDS -- COMMAND...: runs COMMAND (a string, in sh).
check() {
  local kind="$1" want="$2" words="$3"
  shift 3
  local cmd="$*"
  n=$((n + 1))
  (eval "$cmd") >"$T/out.txt" 2>"$T/err.txt"
  local rc=$?
  # The message shown: the first line holding the expected words, else the
  # first line of stderr, else of stdout.
  local msg=""
  [ -n "$words" ] && msg="$(cat "$T/err.txt" "$T/out.txt" | grep -m1 -iF -- "$words")"
  [ -n "$msg" ] || msg="$(grep -m1 -v '^\s*$' "$T/err.txt")"
  [ -n "$msg" ] || msg="$(grep -m1 -v '^\s*$' "$T/out.txt")"
  msg="$(echo "$msg" | sed 's/^ *//; s/[|]/\\|/g' | cut -c1-200)"
  local shown="${cmd//$T\//}"
  shown="${shown//$PADFACE/padface}"
  shown="${shown//$SRC\//}"
  shown="${shown//$T/TMP}"
  shown="$(echo "$shown" | sed 's/[|]/\\|/g' | cut -c1-110)"
  msg="${msg//$T\//}"
  msg="${msg//$T/TMP}"
  msg="${msg//$SRC\//}"
  TABLE="$TABLE
| $n | $kind | \`$shown\` | $rc | $msg |"
  if [ "$rc" != "$want" ]; then
    echo "FAIL [$n] $kind: exit $rc, expected $want: $cmd"
    cat "$T/err.txt" | head -5
    failed=$((failed + 1))
    return
  fi
  if [ -n "$words" ] && ! grep -qiF -- "$words" "$T/out.txt" "$T/err.txt"; then
    echo "FAIL [$n] $kind: message lacks '$words': $cmd"
    cat "$T/err.txt" "$T/out.txt" | head -5
    failed=$((failed + 1))
    return
  fi
  passed=$((passed + 1))
}
# same FILE COPY: the file at stake is unchanged.
same() {
  if cmp -s "$1" "$2"; then passed=$((passed + 1)); else
    echo "FAIL [$n]: $1 changed"
    failed=$((failed + 1))
  fi
}

P="$PADFACE"
CLIP="$T/clip.mp4"
cp "$SRC/recordings/warped_astronaut.mp4" "$CLIP"
cp "$SRC/recordings/warped_astronaut.mp4.json" "$CLIP.json"
cp "$CLIP" "$T/clip.orig"
PEPS="$T/peps.csv"
cp "$SRC/recordings/warped_astronaut.peps.csv" "$PEPS"
GOLDEN="$SRC/recordings/golden/warped_astronaut.csv"
MODEL="$SRC/models/pad_pep.json"

# --- 1. the regression check and NaN ---------------------------------------
awk -F, -v OFS=, 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == "P") c = i }
  NR == 2 { $c = "nan" } NR > 2 { $c = $c + 0.9 } { print }' "$GOLDEN" >"$T/nan_golden.csv"
check "NaN in a golden hides later drift" 1 "pad: drift inf" \
  "$P" replay "$CLIP" --compare "$T/nan_golden.csv"
awk -F, -v OFS=, 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == "P") c = i }
  NR == 2 { $c = "nan" } { print }' "$GOLDEN" >"$T/nan_only.csv"
check "one NaN cell in a golden" 1 "FAIL: pad" "$P" replay "$CLIP" --compare "$T/nan_only.csv"
check "--tol nan" 2 "tolerance must be a number" "$P" replay "$CLIP" --compare "$GOLDEN" --tol pad=nan
check "--tol negative" 2 "tolerance must be a number" "$P" replay "$CLIP" --compare "$GOLDEN" --tol pep=-1

# --- 2. an output naming the input -----------------------------------------
check "track: --overlay names the input" 2 "is the input" "$P" track "$CLIP" --overlay "$CLIP"
same "$CLIP" "$T/clip.orig"
check "track: -o names the input" 2 "is the input" "$P" track "$CLIP" -o "$CLIP"
same "$CLIP" "$T/clip.orig"
check "analyze: --resynth names the input" 2 "is the input" "$P" analyze "$CLIP" --resynth "$CLIP" -o "$T/an"
same "$CLIP" "$T/clip.orig"
check "live: -o names the --source" 2 "is the input" "$P" live --headless --source "$CLIP" -o "$CLIP"
same "$CLIP" "$T/clip.orig"
cp "$CLIP" "$T/rec.mkv"
cp "$T/rec.mkv" "$T/rec.orig"
check "record: -o names the --source" 2 "is the input" "$P" record --source "$T/rec.mkv" -o "$T/rec.mkv"
same "$T/rec.mkv" "$T/rec.orig"
check "record: -o names the --source's sidecar" 2 "is the input" "$P" record --source "$CLIP" -o "$CLIP.json"
check "replay: --csv names the clip" 1 "is the input" "$P" replay "$CLIP" --csv "$CLIP"
same "$CLIP" "$T/clip.orig"
echo "precious" >"$T/precious.mp4"
cp "$T/precious.mp4" "$T/precious.orig"
check "record: -o an existing .mp4 (FFV1 needs .mkv)" 1 "name it .mkv" "$P" record --source "$CLIP" -o "$T/precious.mp4"
same "$T/precious.mp4" "$T/precious.orig"
check "estimate: -o names --peps" 2 "is the input" "$P" estimate --peps "$PEPS" -o "$PEPS"
check "render --peps-of: -o names the photo" 2 "is the input" "$P" render --peps-of "$CLIP" -o "$CLIP"
same "$CLIP" "$T/clip.orig"
cp "$CLIP" "$T/face.photo.png"
check "render --peps-of: -o names a --neutral" 2 "is the input" "$P" render --peps-of "$T/face.photo.png" --neutral "$CLIP" -o "$CLIP"
same "$CLIP" "$T/clip.orig"
check "render --peps-of --parts: a part names the photo" 2 "is the input" "$P" render --peps-of "$T/face.photo.png" --parts -o "$T/face.png"
same "$T/face.photo.png" "$T/clip.orig"
mkdir -p "$T/photos" && "$P" render --emotion happy -o "$T/photos/a.png" >/dev/null && cp "$T/photos/a.png" "$T/photos/b.png"
check "render --peps-of a folder (which photo?)" 1 "is a folder of images: name one image" "$P" render --peps-of "$T/photos" -o "$T/folder.png"
[ ! -e "$T/folder.png" ] && passed=$((passed + 1)) || { echo "FAIL: render --peps-of a folder wrote a sheet"; failed=$((failed + 1)); }
cp "$T/photos/a.png" "$T/photo.orig"
check "calibrate: -o names the --source image" 2 "is the input" "$P" calibrate --source "$T/photos/a.png" -o "$T/photos/a.png"
same "$T/photos/a.png" "$T/photo.orig"
cp "$PEPS" "$T/peps.orig"
check "db evaluate: --estimates names the database" 2 "is the input" "$P" db evaluate "$PEPS" --estimates "$PEPS"
same "$PEPS" "$T/peps.orig"
check "fit: -o names the rows CSV (through a symlink)" 2 "is the input" "ln -sf peps.csv $T/peps_link.csv; $P fit $T/peps_link.csv -o $PEPS"
same "$PEPS" "$T/peps.orig"
check "train: -o names the database" 2 "is the input" "$P" train "$PEPS" -o "$PEPS"
same "$PEPS" "$T/peps.orig"
check "train: --report names the database" 2 "is the input" "$P" train "$PEPS" -o "$T/m.json" --report "$PEPS"
same "$PEPS" "$T/peps.orig"

# --- 3. non-regular outputs ------------------------------------------------
check "estimate -o /dev/null (a device)" 0 "" "$P" estimate --peps "$PEPS" -o /dev/null
[ -c /dev/null ] && passed=$((passed + 1)) || { echo "FAIL: /dev/null replaced"; failed=$((failed + 1)); }
check "render -o /dev/null (a device)" 0 "wrote /dev/null" "$P" render --emotion happy --size 64x64 -o /dev/null
[ -c /dev/null ] && passed=$((passed + 1)) || { echo "FAIL: /dev/null replaced"; failed=$((failed + 1)); }
echo old >"$T/target.csv"
ln -s target.csv "$T/link.csv"
check "estimate -o a symlink" 0 "" "$P" estimate --peps "$PEPS" -o "$T/link.csv"
[ -L "$T/link.csv" ] && grep -q "^frame," "$T/target.csv" && passed=$((passed + 1)) ||
  { echo "FAIL: symlink replaced"; failed=$((failed + 1)); }
check "estimate to a full stdout" 1 "stdout: write failed" "$P estimate --peps $PEPS > /dev/full"
check "emotion --list to a full stdout" 1 "stdout: write failed" "$P emotion --list --vocab all > /dev/full"
check "estimate -o /dev/full" 1 "No space left" "$P" estimate --peps "$PEPS" -o /dev/full

# --- 5. crashes ------------------------------------------------------------
sed 's/"fps": 25.0/"fps": 1e400/' "$CLIP.json" >"$T/big.json"
cp "$CLIP" "$T/bigside.mp4"
cp "$T/big.json" "$T/bigside.mp4.json"
check "sidecar number 1e400" 1 "not valid JSON" "$P" replay "$T/bigside.mp4"
printf '{"clips": [{"name": "x", "clip": "c.mp4", "golden": "g.csv", "tolerances": {"pad": 1e400}}]}' >"$T/manifest.json"
check "regression manifest number 1e400" 1 "not valid JSON" "$P" replay --manifest "$T/manifest.json"
python3 -c "print('{\"schema\": ' + '[' * 100000 + '}')" >"$T/deep.json"
check "model file: 100000 nested [ in schema" 1 "nested deeper than" "$P" estimate --peps "$PEPS" --pad-pep "$T/deep.json"
check "fit --min-residual-sd nan" 2 "not a finite number" "$P" fit "$PEPS" --min-residual-sd nan -o "$T/m.json"
check "db calibrate --quantile nan" 2 "not a finite number" "$P" db calibrate "$PEPS" --quantile nan -o "$T/t.json"
check "db build --label-gain nan" 2 "not a finite number" "$P" db build --list "$PEPS" --label-gain nan -o "$T/db.csv"
printf 'image,subject,expression\nface.png,s1,HAP\n' >"$T/list1.csv"
check "db build --neutral-noise-full-covariance without --stranger" 2 "needs --stranger" "$P" db build --list "$T/list1.csv" --neutral-noise-full-covariance -o "$T/db.csv"
printf 'frame,1.1L,nshare_1.1L\n0,0.2,0.5\n' >"$T/nshare.csv"
check "estimate: a correlated-noise column without --ignore-extra-columns" 1 "correlated-noise column" "$P" estimate --peps "$T/nshare.csv"
check "analyze --neutral-noise-full-covariance --neutral-noise-sd 0" 2 "needs --neutral-noise-sd > 0" "$P" analyze "$CLIP" --neutral-noise-full-covariance --neutral-noise-sd 0 -o "$T/an"
check "replay --neutral-noise-full-covariance --neutral-noise-sd 0" 2 "needs --neutral-noise-sd > 0" "$P" replay "$CLIP" --neutral-noise-full-covariance --neutral-noise-sd 0 -o "$T/rp"
check "analyze --mixture-evidence --prior neutral" 2 "needs --prior categories" "$P" analyze "$CLIP" --mixture-evidence --prior neutral -o "$T/an"
check "analyze -j 100000" 2 "jobs" "$P" analyze "$CLIP" -j 100000 -o "$T/an"
python3 - "$T/huge.png" <<'EOF'
import struct, sys, zlib
# A 48 KB PNG whose header claims 20000 x 20000 pixels.
def chunk(kind, data):
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))
ihdr = struct.pack(">IIBBBBB", 20000, 20000, 8, 2, 0, 0, 0)
body = zlib.compress(b"\0" * 400000)[:48000]
open(sys.argv[1], "wb").write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", body) + chunk(b"IEND", b""))
EOF
check "PNG header claiming 20000x20000" 1 "over the limit" "$P" track "$T/huge.png"

# --- 7. silently wrong output ----------------------------------------------
printf '\xef\xbb\xbftime,P,A,D\n0,0,0,0\n0.2,0.5,0.2,0.3\n' >"$T/bom.csv"
check "UTF-8 BOM before the header (trajectory)" 0 "wrote" "$P" render --trajectory "$T/bom.csv" --size 64x64 --fps 10 -o "$T/bom.mp4"
{ printf '\xef\xbb\xbf'; cat "$PEPS"; } >"$T/bom_peps.csv"
check "UTF-8 BOM before the header (estimate)" 0 "50 rows" "$P" estimate --peps "$T/bom_peps.csv" -o "$T/bom_pad.csv"
tr '\n' '\r' <"$PEPS" >"$T/cr.csv"
check "CR-only line endings" 0 "50 rows" "$P" estimate --peps "$T/cr.csv" -o "$T/cr_pad.csv"
sed 's/\r*$/\r/' "$PEPS" >"$T/crlf.csv"
check "CRLF line endings" 0 "50 rows" "$P" estimate --peps "$T/crlf.csv" -o "$T/crlf_pad.csv"
sed '1s/1.1L/1.1 L/' "$PEPS" >"$T/misspelt.csv"
check "misspelt PEP header '1.1 L'" 1 "is not a per-frame column" "$P" estimate --peps "$T/misspelt.csv"
python3 - "$MODEL" "$T/tiny_sd.json" <<'EOF'
import json, sys
m = json.load(open(sys.argv[1])); m["peps"]["3.2"]["residual_sd"] = 1e-300
json.dump(m, open(sys.argv[2], "w"))
EOF
check "model residual_sd 1e-300" 1 "residual_sd: must be in" "$P" estimate --peps "$PEPS" --pad-pep "$T/tiny_sd.json"
python3 - "$CLIP.json" "$T/ts.mp4.json" <<'EOF'
import json, sys
s = json.load(open(sys.argv[1])); s["timestamps_s"][-1] = 1e300
json.dump(s, open(sys.argv[2], "w"))
EOF
cp "$CLIP" "$T/ts.mp4"
check "sidecar timestamp 1e300" 1 "must be in [-1e+07, 1e+07] seconds" "$P" replay "$T/ts.mp4"
check "estimate --fps nan" 2 "not a finite number" "$P" estimate --peps "$PEPS" --fps nan
check "estimate --fps -1" 2 "must be a number > 0, got -1" "$P" estimate --peps "$PEPS" --fps -1
check "analyze --category-tau -1 (no DBL_MAX in full)" 2 "--category-tau: must be a number >= 0, got -1" "$P" analyze "$CLIP" --category-tau -1 -o "$T/tau"
check "neutral train --variance-kept 0.2" 2 "--variance-kept: must be in [0.5, 1], got 0.2" "$P" neutral train "$PEPS" --variance-kept 0.2 -o "$T/vk.json"
check "render --yaw nan" 2 "not a finite number" "$P" render --emotion happy --yaw nan -o "$T/y.png"
check "render --pitch 1000" 2 "--pitch: must be a finite number in [-90, 90]" "$P" render --emotion happy --pitch 1000 -o "$T/y.png"
printf 'time,P,A,D\n0,0,0,0\n1e308,0.5,0.2,0.3\n' >"$T/long.csv"
check "trajectory from 0 to 1e308 s" 1 "more than the limit" "$P" render --trajectory "$T/long.csv" -o "$T/long.mp4"
printf 'time,P,A,D\n0,0,0,0\n100000,0.5,0.2,0.3\n' >"$T/long2.csv"
check "trajectory from 0 to 100000 s" 1 "more than the limit" "$P" render --trajectory "$T/long2.csv" -o "$T/long2.mp4"
python3 - "$CLIP.json" "$T/n.mp4.json" <<'EOF'
import json, sys
s = json.load(open(sys.argv[1])); s["frame_count"] = 2**32 + 50
json.dump(s, open(sys.argv[2], "w"))
EOF
cp "$CLIP" "$T/n.mp4"
check "sidecar frame_count 2^32+50" 1 "'frame_count' must be in" "$P" replay "$T/n.mp4"
python3 - "$MODEL" "$T/order.json" <<'EOF'
import json, sys
m = json.load(open(sys.argv[1])); m["order"] = 2**32 + 2
json.dump(m, open(sys.argv[2], "w"))
EOF
check "model order 2^32+2" 1 "order: expected 1 (linear) or 2" "$P" estimate --peps "$PEPS" --pad-pep "$T/order.json"
python3 - "$CLIP.json" "$T/size.mp4.json" <<'EOF'
import json, sys
s = json.load(open(sys.argv[1])); s["source"]["width"] = 640; s["source"]["height"] = 480
json.dump(s, open(sys.argv[2], "w"))
EOF
cp "$CLIP" "$T/size.mp4"
check "sidecar size disagreeing with the clip" 1 "640x480" "$P" replay "$T/size.mp4"
python3 -c "
codes = '1.1L 1.1R 1.2L 1.2R 1.3L 1.3R 2.1L 2.1R 2.2L 2.2R 2.3L 2.3R 3.1 3.2 3.3 3.4 4.1 4.2'.split()
print('P,A,D,' + ','.join(codes)); print('1e300,0,0,' + ','.join(['0'] * 18))" >"$T/absurd.csv"
check "absurd PAD in fit rows" 1 "must lie in [-1, 1]" "$P" fit "$T/absurd.csv" -o "$T/m.json"

# --- 9. unclear messages ---------------------------------------------------
check "a folder given as a model file" 1 "is a folder" "$P" estimate --peps "$PEPS" --pad-pep "$T"
printf 'frame,3.1\n0,"0.5\n1,0.2\n' >"$T/quote.csv"
check "quoted field never closed" 1 "never closed" "$P" estimate --peps "$T/quote.csv"
printf 'frame,3.1\n0,1e-400\n' >"$T/tiny.csv"
check "number 1e-400" 1 "too small in magnitude" "$P" estimate --peps "$T/tiny.csv"
check "output file name over 255 bytes" 1 "file name too long" "$P" estimate --peps "$PEPS" -o "$T/$(printf 'a%.0s' $(seq 300)).csv"
check "output in a missing folder" 1 "No such file or directory" "$P" estimate --peps "$PEPS" -o "$T/no/such/dir/x.csv"
printf 'image,subject,expression\nmissing.png,s1,HAP\n' >"$T/list.csv"
check "db build --list naming a missing image" 1 "list.csv:2" "$P" db build --list "$T/list.csv" -o "$T/db.csv"

# --- already right before; kept right --------------------------------------
check "missing input video" 1 "no such file" "$P" track "$T/missing.mp4"
: >"$T/empty.mp4"
check "empty input video" 1 "empty" "$P" track "$T/empty.mp4"
head -c 20000 "$CLIP" >"$T/trunc.mp4"
check "truncated video" 1 "padface replay" "$P" replay "$T/trunc.mp4" --csv "$T/trunc.csv"
echo '{"schema": "padface.pad_pep", ' >"$T/broken.json"
check "malformed model JSON" 1 "not valid JSON" "$P" estimate --peps "$PEPS" --pad-pep "$T/broken.json"
check "PAD out of the unit box" 2 "" "$P" render --pad 2,0,0 -o "$T/p.png"
check "emotion 'nan,0,0'" 2 "not a finite number" "$P" emotion nan,0,0
printf 'frame,3.1\n0,abc\n' >"$T/text.csv"
check "text in a PEP cell" 1 "column '3.1'" "$P" estimate --peps "$T/text.csv"

# --- 4. two writers, stale resume ------------------------------------------
mkdir -p "$T/lock"
check "a second analyze into a locked folder" 1 "another padface process" \
  "flock $T/lock/.padface.lock $P analyze $CLIP -o $T/lock"
mkdir -p "$T/resume"
"$P" analyze "$CLIP" -o "$T/resume" >/dev/null 2>&1
head -1 "$T/resume/clip.pad.csv" >"$T/h.csv" && cp "$T/h.csv" "$T/resume/clip.pad.csv"
check "resume after the CSV was cut to its header" 0 "done, 50 frames" "$P" analyze "$CLIP" -o "$T/resume"

echo "$TABLE"
[ -n "$TABLE_OUT" ] && echo "$TABLE" >"$TABLE_OUT"
echo "bad_input_test: $n kinds, $passed checks passed, $failed failed"
[ "$failed" -eq 0 ]
