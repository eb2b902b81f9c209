#!/usr/bin/env bash
# One clip of the regression manifest: replay it and compare with its golden.
# Clips from the data root (clip "data:REL") skip (exit 77) when the data is
# missing, unless PADFACE_REQUIRE_DATA=1, where they fail.
# Usage: regression_test.sh PADFACE MANIFEST NAME CLIP_SPEC DEFAULT_DATA_ROOT
set -u
PADFACE="$1"; MANIFEST="$2"; NAME="$3"; SPEC="$4"
DATA="${PADFACE_DATA:-$5}"
case "$SPEC" in
  data:*)
    clip="$DATA/${SPEC#data:}"
    if [ ! -e "$clip" ]; then
      if [ "${PADFACE_REQUIRE_DATA:-0}" = 1 ]; then echo "FAIL: required data missing: $clip"; exit 1; fi
      echo "SKIP: $clip not found (set PADFACE_DATA to ../shared/data)"; exit 77
    fi ;;
esac
exec "$PADFACE" replay --manifest "$MANIFEST" --entry "$NAME" --data-root "$DATA"
