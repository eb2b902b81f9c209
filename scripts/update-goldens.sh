#!/usr/bin/env bash
# Rewrites every golden of the regression manifest (recordings/regression.json)
# from a fresh replay and prints, per clip, what changed (frames changed, max
# drift per quantity). Run it deliberately, after a change that is meant to
# move the outputs (e.g. PEP measurement), and commit the goldens with it.
# Needs the data root for the real clips (PADFACE_DATA, else ../shared/data).
# Usage: scripts/update-goldens.sh [--entry NAME]... [other padface replay flags]
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/build.sh >/dev/null
DATA="${PADFACE_DATA:-$(pwd)/../shared/data}"
if [ ! -d "$DATA/videos" ]; then
  echo "update-goldens: $DATA/videos not found: the real clips' goldens need the data root (set PADFACE_DATA)" >&2
  exit 1
fi
build/apps/padface/padface replay --manifest recordings/regression.json --data-root "$DATA" --update-golden "$@"
