#!/usr/bin/env bash
# Lines of C++ (.h, .cc) per top-level folder of the tree (apps/padface and
# each library; tests, bench, fuzz, tools), and the total. Reproduces the
# line counts of the README's runtime section: scripts/loc.sh
set -euo pipefail
cd "$(dirname "$0")/.."
total=0
for d in apps/padface runtime core capture tracking inverse synth database report tests bench fuzz tools; do
  [ -d "$d" ] || continue
  n=$(git ls-files -co --exclude-standard -- "$d" | { grep -E '\.(h|cc)$' || true; } | xargs -r cat | wc -l)
  printf '%-14s %6d\n' "$d" "$n"
  total=$((total + n))
done
printf '%-14s %6d\n' total "$total"
