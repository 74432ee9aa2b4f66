#!/usr/bin/env bash
# Draws the layers as the build links them: vl3's own libraries and the command, one backend,
# loader and compositor standing for the rest, no tests. Writes docs/architecture/layers.png
# from a configured build folder (default build/release); needs graphviz's dot.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=${1:-$root/build/release}
[ -f "$build/CMakeCache.txt" ] || { echo "layer_graph: '$build' is not a configured build folder" >&2; exit 2; }
command -v dot >/dev/null || { echo "layer_graph: needs dot (apt-get install graphviz)" >&2; exit 2; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cat > "$build/CMakeGraphVizOptions.cmake" <<'OPTIONS'
set(GRAPHVIZ_EXTERNAL_LIBS FALSE)
set(GRAPHVIZ_GENERATE_PER_TARGET FALSE)
set(GRAPHVIZ_GENERATE_DEPENDERS FALSE)
set(GRAPHVIZ_IGNORE_TARGETS "^vl3_.*_tests$" "^vl3_test_support$" "^vl3_serve_test_client$" "^vl3_bench_" "^vl3_fuzz_" "^vl3_(backend_(tbb|opencl|glsl)|loader_(nrrd|metaimage|vtk_legacy|vti|vthb|dicom|openvdb|amrex|synthetic)|compositor_(parallel_direct_send|binary_swap|radix_k))$")
OPTIONS
(cd "$build" && cmake --graphviz="$work/layers.dot" . >/dev/null)
rm -f "$build/CMakeGraphVizOptions.cmake"
# Arrows from a library to what it links, the lowest layer on top; CMake's legend left out.
awk '/subgraph clusterLegend/ {skip = 1} skip && /^ *}/ {skip = 0; next} !skip' "$work/layers.dot" |
  sed 's/^digraph "\(.*\)" {/digraph "\1" {\n  rankdir = BT;/' > "$work/layers_plain.dot"
mkdir -p "$root/docs/architecture"
dot -Tpng -Gdpi=80 "$work/layers_plain.dot" -o "$root/docs/architecture/layers.png"
echo "layer_graph: wrote docs/architecture/layers.png"
