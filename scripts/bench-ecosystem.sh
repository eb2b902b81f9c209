#!/usr/bin/env bash
# The ecosystem figures of the README ("VMC / OSC", "Python", "Dask"), in one
# run: VMC bytes per frame and frames per second sustained over loopback for
# a 60 s replay (VMC_SECONDS to change), then the Dask speed-up on the six
# CREMA-D clips with 1 and 2 worker processes.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/build.sh > /dev/null
data="${PADFACE_DATA:-$(cd .. && pwd)/shared/data}"
for names in vrm0 arkit; do
  build/bench/padface_bench_vmc --seconds "${VMC_SECONDS:-60}" --names "$names"
done
PYTHONPATH=build/python /usr/bin/python3 scripts/bench_dask.py "$data"
