#!/usr/bin/env bash
# The library dependency graph from CMake's --graphviz (options in
# docs/graph/CMakeGraphVizOptions.cmake), rendered with Graphviz's dot:
#   scripts/dep-graph.sh NAME  ->  docs/graph/NAME.dot and docs/graph/NAME.svg
# (configures a scratch build folder; does not build anything).
set -euo pipefail
cd "$(dirname "$0")/.."
name=${1:-libraries}
command -v dot >/dev/null || { echo "dep-graph: needs Graphviz's dot (apt-get install graphviz)" >&2; exit 1; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cp docs/graph/CMakeGraphVizOptions.cmake "$tmp/"
cmake -S . -B "$tmp" -G Ninja -DBUILD_TESTING=OFF --graphviz="$tmp/graph.dot" >/dev/null
# The graph only (no legend), with the scratch folder's paths gone.
sed -e "s|$tmp/||g" "$tmp/graph.dot" > "docs/graph/$name.dot"
dot -Tsvg "docs/graph/$name.dot" -o "docs/graph/$name.svg"
echo "docs/graph/$name.svg"
