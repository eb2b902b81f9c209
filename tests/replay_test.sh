#!/usr/bin/env bash
# padface replay end to end on the project-made warped-photo recording
# (recordings/warped_astronaut.mp4 with its sidecar): determinism, --compare
# pass and failure, frame-count mismatch, --tol errors, a malformed sidecar,
# --update-golden's summary, and a perturbed model or tracking option that
# must fail the comparison. No external data.
# Usage: replay_test.sh PADFACE SOURCE_ROOT
set -u
PADFACE="$1"
SRC="$2"
CLIP="$SRC/recordings/warped_astronaut.mp4"
GOLDEN="$SRC/recordings/golden/warped_astronaut.csv"
TMP="$(mktemp -d)"
trap 'rm -rf "$TMP"' EXIT
passed=0; failed=0
ok() { passed=$((passed + 1)); }
bad() { echo "FAIL: $*"; failed=$((failed + 1)); }
run() { "$PADFACE" replay "$@" >"$TMP/out.txt" 2>&1; rc=$?; }
has() { grep -q -- "$1" "$TMP/out.txt"; }

# Determinism: two replays, byte-identical CSVs (and the analyze format).
run "$CLIP" --csv "$TMP/a.csv" && ok || bad "replay exit $rc"
run "$CLIP" --csv "$TMP/b.csv" && ok || bad "second replay exit $rc"
cmp -s "$TMP/a.csv" "$TMP/b.csv" && ok || bad "two replays differ: $(cmp "$TMP/a.csv" "$TMP/b.csv")"
[ "$(($(wc -l <"$TMP/a.csv") - 1))" -eq 50 ] && ok || bad "expected 50 rows"
head -1 "$TMP/a.csv" | grep -q "^frame,timestamp,state,confidence,.*,P,A,D,sigma_P,sigma_A,sigma_D,residual,nearest_word" && ok || bad "header"
has "recorded (sidecar)" && ok || bad "sidecar timestamps not used"
run "$CLIP" -o "$TMP/dir" && [ -s "$TMP/dir/warped_astronaut.pad.csv" ] && ok || bad "-o DIR"
cmp -s "$TMP/a.csv" "$TMP/dir/warped_astronaut.pad.csv" && ok || bad "-o and --csv differ"

# The committed golden passes.
run "$CLIP" --compare "$GOLDEN" && has "PASS" && ok || { bad "committed golden: exit $rc"; cat "$TMP/out.txt"; }

# --update-golden: a new golden, then unchanged.
run "$CLIP" --compare "$TMP/g.csv" --update-golden && has "written: 50 frames (new)" && ok || { bad "new golden"; cat "$TMP/out.txt"; }
run "$CLIP" --compare "$TMP/g.csv" --update-golden && has "unchanged" && ok || bad "unchanged golden"
cmp -s "$TMP/g.csv" "$GOLDEN" && ok || bad "fresh golden differs from the committed one"

# Past tolerance: P of frame 20 moved by 0.3 in a copy of the golden.
awk -F, -v OFS=, 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == "P") c = i } NR == 22 { $c = $c + 0.3 } { print }' \
  "$TMP/g.csv" >"$TMP/moved.csv"
run "$CLIP" --compare "$TMP/moved.csv"
[ "$rc" -eq 1 ] && ok || bad "drift past tolerance: exit $rc, expected 1"
has "FAIL: pad: drift 0.3.* at frame 20 (P) exceeds tolerance 0.05" && ok || { bad "message must name pad, frame 20, P"; cat "$TMP/out.txt"; }
run "$CLIP" --compare "$TMP/moved.csv" --tol pad=0.5 && ok || bad "--tol pad=0.5 must pass, exit $rc"

# --update-golden over the moved golden: the diff summary.
cp "$TMP/moved.csv" "$TMP/upd.csv"
run "$CLIP" --compare "$TMP/upd.csv" --update-golden && ok || bad "update exit $rc"
has "rewritten: 1 of 50 frames changed" && has "pad .*0.3.* 20 *P" && ok || { bad "update summary"; cat "$TMP/out.txt"; }
cmp -s "$TMP/upd.csv" "$GOLDEN" && ok || bad "updated golden differs"

# Frame count mismatch.
head -n -1 "$TMP/g.csv" >"$TMP/short.csv"
run "$CLIP" --compare "$TMP/short.csv"
[ "$rc" -eq 1 ] && has "frame count mismatch: the golden has 49 frames, the replay 50" && ok || { bad "frame count mismatch: exit $rc"; cat "$TMP/out.txt"; }
run "$CLIP" --compare "$TMP/none.csv"
[ "$rc" -eq 1 ] && has "no such golden" && has "50 frames (.* with a face) in" && ok || { bad "missing golden: exit $rc (or the replay's line missing before the error)"; cat "$TMP/out.txt"; }

# Malformed tolerances: usage errors.
for t in pep=abc foo=1 pep pad=-1 "pep=0.1,"; do
  run "$CLIP" --compare "$GOLDEN" --tol "$t"
  [ "$rc" -eq 2 ] && has "\-\-tol" && ok || bad "--tol '$t': exit $rc, expected 2"
done
run --compare "$GOLDEN"
[ "$rc" -eq 2 ] && ok || bad "no clip: exit $rc, expected 2"

# A malformed sidecar is a clear error naming the file and the field.
cp "$CLIP" "$TMP/rec.mp4"
sed 's/"version": 1/"version": 7/' "$CLIP.json" >"$TMP/rec.mp4.json"
run "$TMP/rec.mp4"
[ "$rc" -eq 1 ] && has "rec.mp4.json: field 'version' is 7" && ok || { bad "bad sidecar version: exit $rc"; cat "$TMP/out.txt"; }
jq '.frame_count = 51 | .timestamps_s += [9.9] | .source_frame_index += [50]' "$CLIP.json" >"$TMP/rec.mp4.json"
run "$TMP/rec.mp4"
[ "$rc" -eq 1 ] && has "decoded 50 frames but .*rec.mp4.json field 'frame_count' says 51" && ok || { bad "sidecar frame count: exit $rc"; cat "$TMP/out.txt"; }
# Recorded timestamps reach the CSV: stretch time by 2.
jq '.timestamps_s |= map(. * 2)' "$CLIP.json" >"$TMP/rec.mp4.json"
run "$TMP/rec.mp4" --csv "$TMP/slow.csv" && [ "$(awk -F, 'NR == 51 { print $2 }' "$TMP/slow.csv")" = "3.920000" ] && ok || bad "recorded timestamps not in the CSV"
# A plain video (no sidecar) replays on its container timestamps.
rm "$TMP/rec.mp4.json"
run "$TMP/rec.mp4" --csv "$TMP/plain.csv" && has "container" && ok || bad "plain video: exit $rc"

# A deliberately changed model or tracking parameter fails the suite. Under
# the default category prior (the category filter) a shift of 0.2 in every
# PEP's constant moves this clip's PAD by only 0.04 (the category's spread
# holds it), so the shift is 0.5 there (PAD drift 0.17); under the weak
# prior 0.2 moves it 0.39.
jq '.peps |= map_values(.d += 0.5)' "$SRC/models/pad_pep.json" >"$TMP/perturbed_pad_pep.json"
run "$CLIP" --compare "$GOLDEN" --pad-pep "$TMP/perturbed_pad_pep.json"
[ "$rc" -eq 1 ] && has "FAIL: pad: drift" && ok || { bad "perturbed model must fail on pad: exit $rc"; cat "$TMP/out.txt"; }
jq '.peps |= map_values(.d += 0.2)' "$SRC/models/pad_pep.json" >"$TMP/perturbed_pad_pep.json"
"$PADFACE" replay "$CLIP" --prior neutral --csv "$TMP/weak_golden.csv" >/dev/null 2>&1 || bad "replay --prior neutral --csv: exit $?"
run "$CLIP" --prior neutral --compare "$TMP/weak_golden.csv" --pad-pep "$TMP/perturbed_pad_pep.json"
[ "$rc" -eq 1 ] && has "FAIL: pad: drift" && ok || { bad "perturbed model (weak prior) must fail on pad: exit $rc"; cat "$TMP/out.txt"; }
run "$CLIP" --compare "$GOLDEN" --no-pep-filter
[ "$rc" -eq 1 ] && has "FAIL: pep: drift" && ok || { bad "tracking option must fail on pep: exit $rc"; cat "$TMP/out.txt"; }

# The manifest: an unknown entry is a usage error.
run --manifest "$SRC/recordings/regression.json" --entry nosuchclip
[ "$rc" -eq 2 ] && has "no clip named 'nosuchclip'" && ok || bad "unknown entry: exit $rc"

echo "replay: $passed passed, $failed failed"
[ "$failed" -eq 0 ]
