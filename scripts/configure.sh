#!/usr/bin/env bash
# Configures a CMake preset (cmake --preset PRESET [ARGS...]) after clearing a build folder that
# another generator made: older vl3 used make, and CMake cannot switch a folder to Ninja.
set -euo pipefail
[ $# -ge 1 ] || { echo "usage: scripts/configure.sh PRESET [CMAKE_ARGS...]" >&2; exit 2; }
preset=$1
shift
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"
cache=build/$preset/CMakeCache.txt
if [ -f "$cache" ] && ! grep -q '^CMAKE_GENERATOR:INTERNAL=Ninja$' "$cache"; then
  echo "vl3: build/$preset was made by another generator; configuring it afresh with Ninja (its objects are rebuilt)"
  rm -rf "build/$preset/CMakeCache.txt" "build/$preset/CMakeFiles"
fi
cmake --preset "$preset" "$@" >/dev/null
