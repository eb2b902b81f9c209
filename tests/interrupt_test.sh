#!/usr/bin/env bash
# Interrupted video writers stay playable (issue 17, item 8): SIGINT or
# SIGTERM in the middle of render --trajectory, track --overlay and analyze
# --resynth finishes the current frame and closes the container; the file
# then decodes, holding the frames the command reported. A SIGKILL leaves an
# existing output untouched. After an interrupt, analyze does not open the
# inputs it had not started, nor mark them done.
# Usage: interrupt_test.sh PADFACE VIDEO_FRAMES SOURCE_ROOT
set -u
P="$1"
FRAMES="$2"
SRC="$3"
T="$(mktemp -d)"
trap 'rm -rf "$T"' EXIT
passed=0
failed=0
ok() { passed=$((passed + 1)); }
bad() { echo "FAIL: $*"; failed=$((failed + 1)); }

# Waits until FILE (or a temporary file beside it) exists and grows, then
# sends SIG to PID.
interrupt_when_writing() {
  local pid="$1" sig="$2" dir="$3"
  for _ in $(seq 1 300); do
    if [ -n "$(find "$dir" -name '.*tmp*' -size +8k 2>/dev/null)" ]; then break; fi
    sleep 0.1
  done
  sleep 0.5
  kill -"$sig" "$pid"
}

# A long PAD trajectory: 60 s.
printf 'time,P,A,D\n0,0,0,0\n30,0.55,0.24,0.28\n60,-0.5,0.3,0.2\n' >"$T/long.csv"

for sig in INT TERM; do
  mkdir -p "$T/r$sig"
  "$P" render --trajectory "$T/long.csv" --size 160x120 --fps 25 -o "$T/r$sig/long.mp4" \
    >"$T/out.txt" 2>&1 &
  pid=$!
  interrupt_when_writing "$pid" "$sig" "$T/r$sig"
  wait "$pid"
  rc=$?
  [ "$rc" -eq 1 ] && ok || bad "render SIG$sig: exit $rc"
  grep -q "interrupted" "$T/out.txt" && ok || bad "render SIG$sig: no message: $(cat "$T/out.txt")"
  n=$("$FRAMES" "$T/r$sig/long.mp4") && ok || bad "render SIG$sig: the video does not decode"
  want=$(sed -n 's/.*with the first \([0-9]*\) of.*/\1/p' "$T/out.txt")
  [ -n "$n" ] && [ "$n" = "$want" ] && [ "$n" -lt 1501 ] && ok ||
    bad "render SIG$sig: decoded $n frames, reported $want"
  [ -z "$(find "$T/r$sig" -name '.*tmp*')" ] && ok || bad "render SIG$sig: temporary file left"
  echo "render --trajectory, SIG$sig: exit $rc, $n of 1501 frames decode"
done

# SIGKILL: no chance to close; the existing file is untouched.
mkdir -p "$T/kill"
echo "the previous video" >"$T/kill/long.mp4"
"$P" render --trajectory "$T/long.csv" --size 160x120 --fps 25 -o "$T/kill/long.mp4" >/dev/null 2>&1 &
pid=$!
interrupt_when_writing "$pid" KILL "$T/kill"
wait "$pid" 2>/dev/null
grep -q "the previous video" "$T/kill/long.mp4" && ok || bad "SIGKILL: the existing output was replaced"
echo "render --trajectory, SIGKILL: the existing output is untouched"

# A 60 s avatar clip (10 fps) as input for track and analyze.
"$P" render --trajectory "$T/long.csv" --size 320x240 --fps 10 -o "$T/in.mp4" >/dev/null 2>&1 ||
  bad "render the input clip"
inframes=$("$FRAMES" "$T/in.mp4") || bad "input clip"
echo "input clip: $inframes frames"

mkdir -p "$T/track"
"$P" track "$T/in.mp4" -o "$T/track/t.csv" --overlay "$T/track/o.mp4" --no-progress >"$T/out.txt" 2>&1 &
pid=$!
interrupt_when_writing "$pid" INT "$T/track"
wait "$pid"
rc=$?
[ "$rc" -eq 1 ] && grep -q "interrupted after" "$T/out.txt" && ok || bad "track SIGINT: exit $rc $(cat "$T/out.txt")"
n=$("$FRAMES" "$T/track/o.mp4") && ok || bad "track: the overlay does not decode"
rows=$(($(wc -l <"$T/track/t.csv") - 1))
[ "$n" = "$rows" ] && ok || bad "track: $n overlay frames, $rows CSV rows"
echo "track --overlay, SIGINT: exit $rc, $n frames decode, $rows CSV rows"

mkdir -p "$T/an"
cp "$T/in.mp4" "$T/second.mp4"
"$P" analyze "$T/in.mp4" --resynth "$T/an/re.mp4" -o "$T/an" >"$T/out.txt" 2>&1 &
pid=$!
interrupt_when_writing "$pid" TERM "$T/an"
wait "$pid"
rc=$?
[ "$rc" -eq 1 ] && ok || bad "analyze SIGTERM: exit $rc"
n=$("$FRAMES" "$T/an/re.mp4") && ok || bad "analyze: the resynth video does not decode"
[ ! -e "$T/an/in.done" ] && ok || bad "analyze: an interrupted input marked done"
echo "analyze --resynth, SIGTERM: exit $rc, $n frames decode"

# Two inputs, one job: the second is never opened after the interrupt.
mkdir -p "$T/an2"
"$P" analyze "$T/in.mp4" "$T/second.mp4" -j 1 -o "$T/an2" >"$T/out.txt" 2>&1 &
pid=$!
# The interrupt while the first input is read: at its first progress line
# (10% of 601 frames; the other 540 take about a second). A fixed sleep
# after its CSV appeared raced with a faster batch (session 16: the first
# input had finished, so the stop came in the second).
for _ in $(seq 1 600); do grep -q "in.mp4: 10%" "$T/out.txt" 2>/dev/null && break; sleep 0.05; done
kill -INT "$pid"
wait "$pid"
rc=$?
[ "$rc" -eq 1 ] && ok || bad "analyze two inputs: exit $rc"
grep -q "second.mp4: done" "$T/out.txt" && bad "the input not started was reported done: $(cat "$T/out.txt")" || ok
[ ! -e "$T/an2/second.pad.csv" ] && ok || bad "the input not started was opened"
grep -q "not started (interrupted)" "$T/out.txt" && ok || bad "no 'not started': $(cat "$T/out.txt")"
echo "analyze, two inputs, SIGINT: exit $rc; the second not opened"

echo "interrupt_test: $passed passed, $failed failed"
[ "$failed" -eq 0 ]
