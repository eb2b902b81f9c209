#!/usr/bin/env bash
# The VMC flags of replay, analyze and live against a real receiver (liblo's
# oscdump on a loopback port), and analyze --shard. Sends to 127.0.0.1 only.
# Usage: vmc_cli_test.sh PADFACE SOURCE_ROOT DATA_ROOT
set -euo pipefail
padface="$1"; src="$2"; data="${PADFACE_DATA:-$3}"
tmp="$(mktemp -d)"
dump_pid=""
trap '[ -n "$dump_pid" ] && kill "$dump_pid" 2>/dev/null; rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
command -v oscdump > /dev/null || fail "oscdump (liblo-tools) is missing"

start_dump() {  # a free port: oscdump exits at once when it is taken
  for attempt in 1 2 3 4 5 6 7 8; do
    port=$((40000 + (RANDOM % 20000)))
    oscdump -L "$port" > "$tmp/dump.txt" 2> /dev/null &
    dump_pid=$!
    sleep 0.3
    if kill -0 "$dump_pid" 2> /dev/null; then return 0; fi
  done
  fail "oscdump did not start"
}
stop_dump() { sleep 0.3; kill "$dump_pid"; wait "$dump_pid" 2> /dev/null || true; dump_pid=""; }
count() { grep -c " $1 " "$tmp/dump.txt" || true; }

clip="$src/recordings/warped_astronaut.mp4"
# replay: every frame, paced at the recording's time stamps.
start_dump
t0=$(date +%s.%N)
"$padface" replay "$clip" --csv "$tmp/a.csv" --vmc "127.0.0.1:$port" > /dev/null
t1=$(date +%s.%N)
stop_dump
frames=$(($(wc -l < "$tmp/a.csv") - 1))
[ "$(count /VMC/Ext/Blend/Apply)" = "$frames" ] || fail "replay: $(count /VMC/Ext/Blend/Apply) Apply for $frames frames"
[ "$(count /VMC/Ext/Blend/Val)" = "$((16 * frames))" ] || fail "replay: $(count /VMC/Ext/Blend/Val) values"
last=$(tail -1 "$tmp/a.csv" | cut -d, -f2)
awk -v a="$t0" -v b="$t1" -v d="$last" 'BEGIN { exit !(b - a >= d * 0.95) }' || fail "replay was not paced: $t0 .. $t1 for $last s"
grep -q '/VMC/Ext/Blend/Val sf "Joy"' "$tmp/dump.txt" || fail "replay: no Joy"
echo "replay --vmc: $frames frames, paced over ${last} s"

# analyze: the same frames, arkit names (two bundles a frame, 52 values).
start_dump
"$padface" analyze "$clip" -o "$tmp/out" --vmc "$port" --vmc-names arkit > /dev/null 2>&1
stop_dump
[ "$(count /VMC/Ext/Blend/Apply)" = "$frames" ] || fail "analyze: $(count /VMC/Ext/Blend/Apply) Apply for $frames frames"
[ "$(count /VMC/Ext/Blend/Val)" = "$((52 * frames))" ] || fail "analyze: $(count /VMC/Ext/Blend/Val) values"
grep -q '"mouthSmileLeft"' "$tmp/dump.txt" || fail "analyze: no ARKit names"
cmp -s "$tmp/a.csv" "$tmp/out/warped_astronaut.pad.csv" || fail "analyze --vmc changed the CSV"
echo "analyze --vmc --vmc-names arkit: $frames frames"

# live without a display: the side-by-side video and the VMC frames.
start_dump
"$padface" live --source "$clip" --headless -o "$tmp/live.mp4" --vmc "127.0.0.1:$port" --vmc-names vrm1 > /dev/null 2>&1
stop_dump
[ "$(count /VMC/Ext/Blend/Apply)" -ge 10 ] || fail "live: $(count /VMC/Ext/Blend/Apply) frames"
grep -q '"happy"' "$tmp/dump.txt" || fail "live: no VRM 1.0 names"
echo "live --vmc --vmc-names vrm1: $(count /VMC/Ext/Blend/Apply) frames"

# Bad flags: usage errors naming the flag.
for bad in "--vmc 127.0.0.1:0" "--vmc host:" "--vmc-names vrm2 --vmc 1234" "--shard 3/2" "--shard 0/2" "--shard x"; do
  set +e
  msg=$("$padface" analyze "$clip" -o "$tmp/bad" $bad 2>&1)
  rc=$?
  set -e
  [ "$rc" = 2 ] || fail "analyze $bad: exit $rc ($msg)"
  flag="${bad%% *}"
  echo "$msg" | grep -q -- "$flag" || fail "analyze $bad: the message does not name $flag: $msg"
done
echo "bad --vmc / --shard values: exit 2, naming the flag"

# --shard: two shares of the six CREMA-D clips cover them once.
crema="$data/videos/crema-d"
if [ -d "$crema" ]; then
  "$padface" analyze "$crema" -o "$tmp/s1" --shard 1/2 -j 1 > /dev/null 2>&1
  "$padface" analyze "$crema" -o "$tmp/s2" --shard 2/2 -j 1 > /dev/null 2>&1
  a=$(ls "$tmp/s1" | grep -c '\.pad\.csv$'); b=$(ls "$tmp/s2" | grep -c '\.pad\.csv$')
  [ "$a" = 3 ] && [ "$b" = 3 ] || fail "--shard: $a + $b outputs"
  [ -z "$(comm -12 <(ls "$tmp/s1" | grep pad.csv) <(ls "$tmp/s2" | grep pad.csv))" ] || fail "--shard: overlap"
  [ "$(ls "$tmp/s1" "$tmp/s2" | grep -c pad.csv)" = 6 ] || fail "--shard: not all six"
  ls "$tmp/s1" | grep -q 1001_DFA_ANG_XX.pad.csv || fail "--shard 1/2 should hold the first input (ANG)"
  echo "--shard 1/2 + 2/2: 3 + 3 of the six clips, disjoint"
elif [ "${PADFACE_REQUIRE_DATA:-0}" = 1 ]; then
  fail "$crema is missing"
else
  echo "SKIP --shard: $crema is missing"
fi
echo "PASS"
