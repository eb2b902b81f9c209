#!/usr/bin/env bash
# Where a batch of short clips spends its CPU time (issue 18): `perf record`
# (DWARF call graphs) of `padface-full analyze` on the six CREMA-D clips,
# then each sample charged to the innermost pipeline stage on its stack
# (start-up, per input, per frame; table below). Percentages are of all
# samples of the process (every thread: the decode-ahead thread too).
#
#   scripts/profile-batch.sh [BUILD_DIR] [JOBS] [FREQ]
#
# BUILD_DIR defaults to ./build, JOBS to 1, FREQ (samples/s) to 1000.
# Needs perf (Debian: linux-perf) and python3.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=$(cd "${1:-build}" && pwd)
JOBS=${2:-1}
FREQ=${3:-1000}
DATA=${PADFACE_DATA:-$PWD/../shared/data}
CLIPS=("$DATA"/videos/crema-d/*.flv)
[ ${#CLIPS[@]} -eq 6 ] || { echo "profile-batch: needs $DATA/videos/crema-d (6 clips)" >&2; exit 1; }
command -v perf >/dev/null || { echo "profile-batch: needs perf (apt-get install linux-perf)" >&2; exit 1; }
TMP=$(mktemp -d /tmp/padface_profile_batch.XXXXXX)
trap 'rm -rf "$TMP"' EXIT
echo "machine: $(nproc) cores, load average $(cut -d' ' -f1-3 /proc/loadavg); -j $JOBS, $FREQ Hz"
perf record -q -F "$FREQ" --call-graph dwarf,16384 -o "$TMP/perf.data" -- \
  "$BUILD/apps/padface/padface-full" analyze "${CLIPS[@]}" -j "$JOBS" -o "$TMP/out" \
  >"$TMP/log" 2>&1 || { cat "$TMP/log" >&2; exit 1; }
perf script -i "$TMP/perf.data" -F ip,sym 2>/dev/null >"$TMP/stacks.txt"
python3 - "$TMP/stacks.txt" "$FREQ" <<'PY'
import sys, collections
# (stage, pattern): a sample is charged to the first stage of this list
# whose pattern occurs in any frame of its stack (specific stages first).
STAGES = [
    ("neutral re-estimate: posterior (NeutralUncertainty)", "NeutralUncertainty"),
    ("neutral re-estimate: stranger prediction (PredictOne)", "StrangerNeutralModel::Predict"),
    ("neutral re-estimate: stranger prediction (PredictOne)", "StrangerNeutralSolver::Predict"),
    ("neutral re-estimate: the rest (RebuildLearned)", "RebuildLearned"),
    ("neutral re-estimate: PEP sigmas (NeutralPepSd)", "NeutralPepSd"),
    ("start-up: shape model cache (map, payload hash)", "ShapeModel::Load"),
    ("start-up: face detector (load)", "LoadDetector"),
    ("start-up: dynamic loader (ld.so)", "_dl_"),
    ("per frame: shape prediction (Predict)", "ShapeModel::Predict"),
    ("per frame: resampling the face (warpAffine)", "warpAffine"),
    ("per frame: HOG verification / detection", "FaceTracker::Impl::Verify"),
    ("per input: first-frame HOG detection", "FaceTracker::Impl::Detect"),
    ("per frame: pupils (FindPupils)", "FindPupils"),
    ("per frame: head pose (solvePnP)", "EstimateHeadPose"),
    ("per frame: PEP measurement", "MeasurePeps"),
    ("per frame: PAD estimate (Ceres, category prior)", "CategoryFilter::Update"),
    ("per frame: PAD estimate (other)", "inverse::"),
    ("per frame: rest of the tracker", "tracking::"),
    ("per input: opening the decoder", "OpenFrameSource"),
    ("per frame: video decoding", "VideoReader::Read"),
    ("per input: .done digests", "DoneRecord"),
    ("per frame: CSV / JSONL rows", "runtime::"),
]
samples, cur = [], []
for line in open(sys.argv[1]):
    if not line.strip():
        if cur: samples.append(cur)
        cur = []
        continue
    parts = line.split(None, 1)
    cur.append(parts[1].strip() if len(parts) > 1 else "?")
if cur: samples.append(cur)
count = collections.Counter()
for s in samples:
    stage = "other (libraries outside the stages, kernel, process exit)"
    for name, pat in STAGES:
        if any(pat in frame for frame in s):
            stage = name
            break
    count[stage] += 1
n = len(samples)
freq = float(sys.argv[2])
print(f"{n} samples = {n / freq:.3f} s of CPU")
print(f"{'stage':62s} {'ms':>7s} {'share':>6s}")
for stage, c in count.most_common():
    print(f"{stage:62s} {1000 * c / freq:7.0f} {100 * c / n:5.1f}%")
PY
