#!/usr/bin/env bash
# Where a batch leaves a core idle (issue 18): a timeline of one `padface-full
# analyze` of the six CREMA-D clips, per thread, from the process's exec to
# its exit. The events come from analyze itself (PADFACE_TIMELINE=1: the
# models loaded, each input taken, its first frame, its end); the threads'
# time on a core and time runnable but waiting for one (another process had
# it) from the scheduler's trace (`perf record -e sched:*`, the same clock).
#
#   scripts/timeline-batch.sh [BUILD_DIR] [JOBS]
#
# BUILD_DIR defaults to ./build, JOBS to 2. Needs perf (Debian: linux-perf)
# and root (a system-wide trace), python3.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=$(cd "${1:-build}" && pwd)
JOBS=${2:-2}
DATA=${PADFACE_DATA:-$PWD/../shared/data}
CLIPS=("$DATA"/videos/crema-d/*.flv)
[ ${#CLIPS[@]} -eq 6 ] || { echo "timeline-batch: needs $DATA/videos/crema-d (6 clips)" >&2; exit 1; }
command -v perf >/dev/null || { echo "timeline-batch: needs perf (apt-get install linux-perf)" >&2; exit 1; }
TMP=$(mktemp -d /tmp/padface_timeline.XXXXXX)
trap '[ -n "${KEEP_TIMELINE:-}" ] || rm -rf "$TMP"' EXIT
echo "machine: $(nproc) cores, load average $(cut -d' ' -f1-3 /proc/loadavg); -j $JOBS"
PADFACE_TIMELINE=1 perf record -q -k mono -a -e sched:sched_switch -e sched:sched_wakeup \
  -e sched:sched_wakeup_new -e sched:sched_process_exec -e sched:sched_process_exit \
  -o "$TMP/sched.data" -- "$BUILD/apps/padface/padface-full" analyze "${CLIPS[@]}" -j "$JOBS" \
  -o "$TMP/out" >"$TMP/stdout" 2>"$TMP/log" || { cat "$TMP/log" >&2; exit 1; }
perf script -i "$TMP/sched.data" -F pid,tid,time,event,trace 2>"$TMP/perf-script.err" >"$TMP/trace.txt" || { cat "$TMP/perf-script.err" >&2; echo "timeline-batch: perf script failed" >&2; exit 1; }
python3 - "$TMP/trace.txt" "$TMP/log" "$BUILD/apps/padface/padface-full" <<'PY'
import re, sys, os, collections
trace, log, binary = sys.argv[1], sys.argv[2], sys.argv[3]
# --- analyze's own events (ms, CLOCK_MONOTONIC)
events = []  # (ms, thread, event, input)
pid = None
for line in open(log):
    if line.startswith("timeline "):
        f = line.split()
        if f[3] == "main": pid = int(f[5])
        events.append((float(f[1]), int(f[2]), f[3], os.path.basename(f[4]) if f[3] != "main" and len(f) > 4 else ""))
# --- the scheduler: which tids are ours, when each runs and waits
line_re = re.compile(r"\s*(\d+)/(-?\d+)\s+([\d.]+):\s+sched:(\w+):\s*(.*)")
rows = []
for line in open(trace):
    m = line_re.match(line)
    if not m: continue
    p, tid, t, ev, rest = int(m[1]), int(m[2]), float(m[3]) * 1000, m[4], m[5]
    rows.append((t, p, tid, ev, rest))
if pid is None: sys.exit("timeline-batch: analyze logged no timeline (PADFACE_TIMELINE)")
ours = {pid}
for t, p, tid, ev, rest in rows:
    if p == pid: ours.add(tid)
    if ev == "sched_wakeup_new":
        m = re.search(r"pid=(\d+)", rest)
        if m and p == pid: ours.add(int(m[1]))
t_exec = min(t for t, p, tid, ev, rest in rows if ev == "sched_process_exec" and p == pid)
exits = [t for t, p, tid, ev, rest in rows if ev == "sched_process_exit" and tid == pid]
t_exit = max(exits) if exits else max(t for t, p, tid, ev, rest in rows if tid in ours)
run = collections.defaultdict(list)   # tid -> [(start, end)] on a core
wait = collections.defaultdict(list)  # tid -> [(start, end)] runnable, not on a core
on_since, ready_since = {}, {}
def ready(tid, t):
    if tid in ours and tid not in on_since and tid not in ready_since: ready_since[tid] = t
def start(tid, t):
    if tid not in ours: return
    if tid in ready_since: wait[tid].append((ready_since.pop(tid), t))
    on_since[tid] = t
def stop(tid, t, runnable):
    if tid not in ours: return
    if tid in on_since: run[tid].append((on_since.pop(tid), t))
    if runnable: ready_since[tid] = t
for t, p, tid, ev, rest in rows:
    if ev == "sched_switch":
        m = re.search(r"prev_pid=(\d+).*prev_state=(\S+).*next_pid=(\d+)", rest)
        prev, state, nxt = int(m[1]), m[2], int(m[3])
        stop(prev, t, state.startswith("R"))
        start(nxt, t)
    elif ev in ("sched_wakeup", "sched_wakeup_new"):
        m = re.search(r"pid=(\d+)", rest)
        ready(int(m[1]), t)
for tid, s in on_since.items(): run[tid].append((s, t_exit))
def overlap(intervals, a, b):
    return sum(max(0.0, min(e, b) - max(s, a)) for s, e in intervals)
# --- events per analyze thread, relative to exec
print(f"process {pid}: exec -> exit {t_exit - t_exec:.0f} ms wall; threads {len(ours)}")
print(f"CPU {sum(overlap(v, t_exec, t_exit) for v in run.values()):.0f} ms, runnable but waiting for a core {sum(overlap(v, t_exec, t_exit) for v in wait.values()):.0f} ms (behind other processes or our own threads, e.g. a thread pool yielding)")
names = {0: "main"}
# the jobs' threads numbered 1.. in the order they took their first input
jobs_threads = []
for ms, th, e, inp in events:
    if th != pid and th not in jobs_threads: jobs_threads.append(th)
num = {pid: 0}
for k, th in enumerate(jobs_threads): num[th] = k + 1
print("\nevents (ms after exec; thread 0 = main, 1.. = the jobs):")
for ms, th, ev, inp in events:
    print(f"  {ms - t_exec:8.1f}  thread {num[th]}  {ev:15s} {inp}")
# --- phases: the process's cores in use and waiting, per phase
ev = {}
for ms, th, e, inp in events: ev.setdefault(e, ms)
takes = [ms for ms, th, e, inp in events if e.startswith("take")]
ends = [ms for ms, th, e, inp in events if e.startswith("end")]
last_end = {th: max(ms for ms, t2, e, inp in events if t2 == th and e.startswith("end")) for th in jobs_threads}
first_firsts = [min(ms for ms, t2, e, inp in events if t2 == th and e == "first-frame") for th in jobs_threads]
phases = [("exec -> main() of analyze (loader, static init, CLI)", t_exec, ev["main"]),
          ("main -> models loaded (templates, PAD model)", ev["main"], ev["models-loaded"]),
          ("models loaded -> batch start", ev["models-loaded"], ev["batch-start"]),
          ("batch start -> every job's first frame (set-up)", ev["batch-start"], max(first_firsts)),
          ("every job at work", max(first_firsts), min(last_end.values())),
          ("tail: a job has finished, another still works", min(last_end.values()), max(last_end.values())),
          ("batch end -> exit (joins, summary, exit)", max(last_end.values()), t_exit)]
print("\nphases: wall, the process's CPU (cores in use = CPU / wall) and its threads' wait for a core")
print(f"  {'phase':52s} {'wall ms':>8s} {'CPU ms':>7s} {'cores':>6s} {'wait ms':>8s}")
for name, a, b in phases:
    w = max(0.0, b - a)
    c = sum(overlap(v, a, b) for v in run.values())
    q = sum(overlap(v, a, b) for v in wait.values())
    print(f"  {name:52s} {w:8.1f} {c:7.1f} {c / w if w > 0 else 0:6.2f} {q:8.1f}")
# --- per input: its job thread's CPU in its set-up (taken -> first frame) and its frames
print("\nper input, its job's thread (ms): set-up (taken -> first frame) wall / CPU, frames wall / CPU")
for th in jobs_threads:
    mine = [(ms, e, inp) for ms, t2, e, inp in events if t2 == th]
    for i, (ms, e, inp) in enumerate(mine):
        if not e.startswith("take"): continue
        first = next(m for m, e2, i2 in mine[i:] if e2 == "first-frame" and i2 == inp)
        end = next(m for m, e2, i2 in mine[i:] if e2.startswith("end") and i2 == inp)
        r = run[th]
        print(f"  thread {num[th]} {inp:22s} {first - ms:7.1f} / {overlap(r, ms, first):6.1f}   "
              f"{end - first:7.1f} / {overlap(r, first, end):6.1f}")
print("\nper thread: CPU and wait (ms), first and last time on a core (ms after exec)")
role = {pid: "main"}
for th in jobs_threads: role[th] = f"job {num[th]}"
a_end = max(last_end.values())
for tid in sorted(run, key=lambda k: -overlap(run[k], t_exec, t_exit)):
    c = overlap(run[tid], t_exec, t_exit)
    if c < 1: continue
    print(f"  tid {tid:7d} {role.get(tid, 'other'):6s} CPU {c:7.1f}  wait {overlap(wait[tid], t_exec, t_exit):7.1f}  "
          f"on a core {run[tid][0][0] - t_exec:7.1f} .. {run[tid][-1][1] - t_exec:7.1f} ms; "
          f"after the last input's end {overlap(run[tid], a_end, t_exit):5.1f} ms CPU")
PY
