#!/usr/bin/env bash
# Exports the avatar (padface export-avatar) and checks it with the Khronos
# glTF validator (npm gltf-validator, installed into tools/gltf-validate on
# first use). Prints the validator's counts; exit 1 on any error.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/build.sh > /dev/null
out="${1:-out/avatar/head.glb}"
mkdir -p "$(dirname "$out")"
build/apps/padface/padface export-avatar -o "$out"
if [ ! -d tools/gltf-validate/node_modules/gltf-validator ]; then
  (cd tools/gltf-validate && npm install --silent --no-audit --no-fund)
fi
node tools/gltf-validate/validate.js "$out"
