#!/usr/bin/env bash
# padface analyze on a folder (bundled recording, no external data): the
# folder expands to its video files, one bad file is reported and does not
# stop the others, --report writes pages and an index, an interrupted input
# is redone on the next run while a finished one is skipped unless --force.
# Usage: analyze_batch_test.sh PADFACE SOURCE_ROOT
set -u
PADFACE="$1"
SRC="$2"
TMP="$(mktemp -d)"
trap 'rm -rf "$TMP"' EXIT
passed=0; failed=0
ok() { passed=$((passed + 1)); }
bad() { echo "FAIL: $*"; failed=$((failed + 1)); }
IN="$TMP/in"; OUT="$TMP/out"
mkdir -p "$IN"
cp "$SRC/recordings/avatar_pad_track.mp4" "$IN/a_clip.mp4"
head -c 20000 /dev/urandom >"$IN/b_broken.mp4"   # not a video
echo "not a video" >"$IN/notes.txt"              # not a video file: ignored

"$PADFACE" analyze "$IN" -o "$OUT" --report >"$TMP/s1.txt" 2>"$TMP/l1.txt"
rc=$?
cat "$TMP/s1.txt" "$TMP/l1.txt"
[ "$rc" -eq 1 ] && ok || bad "one bad file: exit $rc, want 1"
grep -q "b_broken.mp4" "$TMP/l1.txt" && ok || bad "the bad file is not reported"
grep -q "notes" "$TMP/s1.txt" && bad "notes.txt was treated as an input" || ok
[ -s "$OUT/a_clip.pad.csv" ] && ok || bad "a_clip.pad.csv missing"
[ -f "$OUT/a_clip.done" ] && ok || bad "a_clip.done missing"
[ -f "$OUT/b_broken.done" ] && bad "b_broken.done written for a failed input" || ok
[ -s "$OUT/a_clip.html" ] && ok || bad "a_clip.html missing"
[ -s "$OUT/index.html" ] && ok || bad "index.html missing"
grep -q 'href="a_clip.html"' "$OUT/index.html" && ok || bad "index does not link a_clip.html"
grep -q "b_broken.mp4" "$OUT/index.html" && grep -q "error" "$OUT/index.html" && ok ||
  bad "index does not show the bad file's error"
rows=$(($(wc -l <"$OUT/a_clip.pad.csv") - 1))
[ "$rows" -ge 100 ] && ok || bad "a_clip: only $rows rows"

# Re-run: the finished input is skipped (its CSV untouched), the bad one retried.
before=$(stat -c %Y.%s "$OUT/a_clip.pad.csv"); sum_before=$(md5sum <"$OUT/a_clip.pad.csv")
sleep 1
"$PADFACE" analyze "$IN" -o "$OUT" --report >"$TMP/s2.txt" 2>"$TMP/l2.txt"
rc=$?
[ "$rc" -eq 1 ] && ok || bad "re-run: exit $rc, want 1 (the bad file again)"
grep -q "a_clip.mp4: already done, skipped" "$TMP/l2.txt" && ok || bad "re-run did not skip a_clip"
[ "$(stat -c %Y.%s "$OUT/a_clip.pad.csv")" = "$before" ] && ok || bad "re-run rewrote a_clip.pad.csv"
grep -q "skipped" "$OUT/index.html" && ok || bad "index does not show the skip"

# Other settings redo it too (the .done marker records them).
"$PADFACE" analyze "$IN/a_clip.mp4" -o "$OUT" --drift 0.3 >/dev/null 2>"$TMP/l6.txt"
grep -q "skipped" "$TMP/l6.txt" && bad "a run with another --drift skipped a_clip" || ok
before=$(stat -c %Y.%s "$OUT/a_clip.pad.csv")
sleep 1

# --force redoes it, with the same rows (the analysis is deterministic).
"$PADFACE" analyze "$IN/a_clip.mp4" -o "$OUT" --force >"$TMP/s3.txt" 2>"$TMP/l3.txt"
rc=$?
[ "$rc" -eq 0 ] && ok || bad "--force: exit $rc"
[ "$(stat -c %Y.%s "$OUT/a_clip.pad.csv")" != "$before" ] && ok || bad "--force did not redo a_clip"
[ "$(md5sum <"$OUT/a_clip.pad.csv")" = "$sum_before" ] && ok || bad "--force: different rows"

# Interrupted: no .done, so the next run redoes the input to completion.
"$PADFACE" analyze "$IN/a_clip.mp4" -o "$TMP/int" >/dev/null 2>&1 &
pid=$!
for _ in $(seq 50); do
  [ -s "$TMP/int/a_clip.pad.csv" ] && [ "$(wc -l <"$TMP/int/a_clip.pad.csv")" -gt 2 ] && break
  sleep 0.1
done
kill -INT "$pid"; wait "$pid"; rc=$?
if [ -f "$TMP/int/a_clip.done" ]; then
  echo "note: finished before the interrupt; the resume check is not exercised"
else
  [ "$rc" -eq 1 ] && ok || bad "interrupted: exit $rc, want 1"
  partial=$(($(wc -l <"$TMP/int/a_clip.pad.csv") - 1))
  "$PADFACE" analyze "$IN/a_clip.mp4" -o "$TMP/int" >/dev/null 2>"$TMP/l4.txt"
  rc=$?
  [ "$rc" -eq 0 ] && ok || bad "resume: exit $rc"
  grep -q "skipped" "$TMP/l4.txt" && bad "resume skipped the interrupted input" || ok
  [ "$(($(wc -l <"$TMP/int/a_clip.pad.csv") - 1))" -eq "$rows" ] && ok ||
    bad "resume: $(($(wc -l <"$TMP/int/a_clip.pad.csv") - 1)) rows, want $rows (interrupted at $partial)"
  [ -f "$TMP/int/a_clip.done" ] && ok || bad "resume: no .done"
fi
# Two inputs with one stem would overwrite each other's outputs: usage error.
mkdir -p "$TMP/other"; cp "$IN/a_clip.mp4" "$TMP/other/a_clip.mp4"
"$PADFACE" analyze "$IN/a_clip.mp4" "$TMP/other/a_clip.mp4" -o "$TMP/dup" >/dev/null 2>"$TMP/l7.txt"
rc=$?
[ "$rc" -eq 2 ] && grep -q "a_clip" "$TMP/l7.txt" && ok || bad "two inputs with one stem: exit $rc, want 2"

# --resynth: one input only (usage error 2 otherwise); the video holds every
# frame, and padface finds the face in it again (its left panel is the input).
"$PADFACE" analyze "$IN/a_clip.mp4" "$IN/b_broken.mp4" -o "$TMP/rs" --resynth "$TMP/rs.mp4" >/dev/null 2>&1
rc=$?
[ "$rc" -eq 2 ] && ok || bad "--resynth with two inputs: exit $rc, want 2"
"$PADFACE" analyze "$IN/a_clip.mp4" -o "$TMP/rs" --resynth "$TMP/rs/resynth.mp4" >/dev/null 2>&1 && ok ||
  bad "--resynth: exit $?"
[ -s "$TMP/rs/resynth.mp4" ] && ok || bad "--resynth: no video"
"$PADFACE" analyze "$TMP/rs/resynth.mp4" -o "$TMP/rs" >"$TMP/s5.txt" 2>/dev/null && ok || bad "re-analysis of the resynth video failed"
frames=$(awk '$1 == "resynth.mp4" { print $2 }' "$TMP/s5.txt")
tracked=$(awk '$1 == "resynth.mp4" { print $3 }' "$TMP/s5.txt")
[ "$frames" = "$rows" ] && ok || bad "--resynth: $frames frames, want $rows"
[ "${tracked:-0}" -ge $((rows * 9 / 10)) ] && ok || bad "--resynth: face found in only $tracked of $frames frames"
echo "analyze batch: $passed passed, $failed failed"
[ "$failed" -eq 0 ]
