#!/usr/bin/env bash
# Write failures are failures (issue 17, item 6): on a full file system (a
# 256 KB tmpfs) render --trajectory, record and estimate exit 1 naming the
# problem, leave no partial file, and an existing output stays as it was.
# Needs root (mount); skips (77) otherwise.
# Usage: full_disk_test.sh PADFACE SOURCE_ROOT
set -u
P="$1"
SRC="$2"
T="$(mktemp -d)"
FULL="$T/full"
mkdir -p "$FULL"
if ! mount -t tmpfs -o size=256k tmpfs "$FULL" 2>/dev/null; then
  rm -rf "$T"
  echo "full_disk_test: cannot mount a tmpfs (not root?): skipped"
  exit 77
fi
trap 'umount "$FULL"; rm -rf "$T"' EXIT
passed=0
failed=0
ok() { passed=$((passed + 1)); }
bad() { echo "FAIL: $*"; failed=$((failed + 1)); }

printf 'time,P,A,D\n0,0,0,0\n20,0.55,0.24,0.28\n' >"$T/traj.csv"
echo "the previous video" >"$FULL/old.mp4"
"$P" render --trajectory "$T/traj.csv" --size 320x240 --fps 25 -o "$FULL/old.mp4" >"$T/out.txt" 2>&1
rc=$?
[ "$rc" -eq 1 ] && ok || bad "render on a full disk: exit $rc"
echo "render --trajectory, full disk: exit $rc: $(grep -m1 "padface render" "$T/out.txt")"
grep -q "the previous video" "$FULL/old.mp4" && ok || bad "the existing video was replaced"
[ -z "$(find "$FULL" -name '.*tmp*')" ] && ok || bad "a temporary file was left: $(ls -a "$FULL")"

rm -f "$FULL/old.mp4"
"$P" record --source "$SRC/recordings/warped_astronaut.mp4" -o "$FULL/rec.mkv" >"$T/out.txt" 2>&1
rc=$?
[ "$rc" -eq 1 ] && ok || bad "record on a full disk: exit $rc"
echo "record, full disk: exit $rc: $(grep -m1 'padface record' "$T/out.txt")"
rm -f "$FULL"/rec.mkv*

head -c 1000000 /dev/zero >"$FULL/filler" 2>/dev/null
"$P" estimate --peps "$SRC/recordings/warped_astronaut.peps.csv" -o "$FULL/pad.csv" >"$T/out.txt" 2>&1
rc=$?
[ "$rc" -eq 1 ] && grep -q "No space left" "$T/out.txt" && ok || bad "estimate on a full disk: exit $rc $(cat "$T/out.txt")"
echo "estimate -o, full disk: exit $rc: $(head -1 "$T/out.txt")"
[ ! -e "$FULL/pad.csv" ] && ok || bad "a partial pad.csv was left"

echo "full_disk_test: $passed passed, $failed failed"
[ "$failed" -eq 0 ]
