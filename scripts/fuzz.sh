#!/usr/bin/env bash
# vl3 fuzzing: builds the `fuzz` preset (clang, ASan + UBSan, libFuzzer), runs the loader
# test suite under the sanitizers, then each parser's fuzzer (the loaders', and vl3 serve's client
# messages) for SECONDS (default 12) from the seed corpus in fuzz/corpus (plus small real files
# from ../shared/data when present).
# Any crash, sanitizer report or leak fails the run; the crashing input is kept in build/fuzz.
set -euo pipefail
seconds=${1:-12}
case "$seconds" in ''|*[!0-9]*) echo "usage: scripts/fuzz.sh [SECONDS_PER_FUZZER]" >&2; exit 2 ;; esac
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"
jobs=$(nproc 2>/dev/null || echo 2)
loaders=(nrrd metaimage qvis voreen vtk vti vthb amrex dicom)
parsers=("${loaders[@]}" message)

scripts/configure.sh fuzz
# Each loader's own tests too, but OpenVDB's: UBSan reports a misaligned downcast inside TBB's
# concurrent_hash_map header, which OpenVDB's accessor registry uses (not vl3's code).
suites=(vl3_loader_tests)
for target in $(ninja -C build/fuzz -t targets all | grep -o '^vl3_loader_[a-z_]*_tests' | sort -u); do
  case "$target" in vl3_loader_openvdb_tests|vl3_loader_memory_tests) ;; *) suites+=("$target") ;; esac
done
cmake --build --preset fuzz -j "$jobs" --target "${suites[@]}" $(printf 'vl3_fuzz_%s ' "${parsers[@]}")
echo "vl3 fuzz: the loader tests under ASan/UBSan (${suites[*]})"
# The preset builds the reference backend only: the sanitizers are here for the parsers.
VL3_REQUIRE_BACKENDS=reference ctest --preset fuzz -j "$jobs" -LE 'loader:openvdb|slow'

shared="$root/../shared/data"
declare -A real=(
  [nrrd]="$shared/nrrd/beach.nrrd $shared/raw/nucleon/nucleon.nrrd"
  [metaimage]="$shared/raw/HeadMRVolume/HeadMRVolume.mhd"
  [vtk]="$shared/vtk/matrix.vtk"
  [vti]="$shared/amr/vtk_overlapping_amr/HierarchicalBoxDataset.v1.1/HierarchicalBoxDataset.v1.1_0.vti"
  [vthb]="$shared/amr/vtk_overlapping_amr/HierarchicalBoxDataset.v1.1.vthb"
  [amrex]="$shared/amr/amrex_plt1_Y/Header"
  [dicom]="$shared/dicom/pydicom/MR_small.dcm")
for parser in "${parsers[@]}"; do
  work="build/fuzz/corpus-$parser"
  mkdir -p "$work" "build/fuzz/findings-$parser"
  cp fuzz/corpus/"$parser"/* "$work"/ 2>/dev/null || true
  for file in ${real[$parser]:-}; do [ -f "$file" ] && cp "$file" "$work"/; done
  echo "vl3 fuzz: $parser for ${seconds}s"
  # Leaks are checked by the sanitizer run above; here a found input must crash to count.
  log="build/fuzz/fuzz-$parser.log"
  status=0
  ASAN_OPTIONS=detect_leaks=0:allocator_may_return_null=1 \
    "build/fuzz/fuzz/vl3_fuzz_$parser" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
    -max_len=65536 -artifact_prefix="build/fuzz/findings-$parser/" -print_final_stats=1 "$work" >"$log" 2>&1 || status=$?
  grep -E "^(==[0-9]+==ERROR|SUMMARY|stat::number_of_executed_units|stat::average_exec_per_sec|Test unit written)|runtime error" "$log" || true
  if [ "$status" -ne 0 ]; then
    echo "vl3 fuzz: the $parser fuzzer found a crash; input in build/fuzz/findings-$parser, log in $log" >&2
    exit 1
  fi
done
echo "vl3 fuzz: no crashes"
