#!/usr/bin/env bash
# How long each translation unit takes to compile, and each library in all: a Release build in
# its own folder (build/timing) with every compile timed. Prints the libraries' totals and the
# slowest translation units. Run it on a quiet machine: it builds everything (or TARGET) once.
# usage: bench/build_times.sh [SLOWEST_N] [TARGET]
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=$root/build/timing
slowest=${1:-5}
target=${2:-all}  # vl3: what `scripts/setup.sh demo` builds
mkdir -p "$build"
log=$build/compile_times.tsv
: > "$log"
launcher=$build/timed_compile.sh
cat > "$launcher" <<'LAUNCH'
#!/usr/bin/env bash
# Runs one compile and appends "seconds<TAB>object" to the log beside this script.
start=$(date +%s%N)
"$@"
status=$?
elapsed=$(( $(date +%s%N) - start ))
out=""
while [ $# -gt 0 ]; do
  if [ "$1" = "-o" ]; then out=$2; fi
  shift
done
printf '%d.%09d\t%s\n' $((elapsed / 1000000000)) $((elapsed % 1000000000)) "$out" >> "$(dirname "$0")/compile_times.tsv"
exit $status
LAUNCH
chmod +x "$launcher"
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_COMPILER_LAUNCHER="$launcher" >/dev/null
start=$(date +%s)
cmake --build "$build" --clean-first -j "$(nproc)" --target "$target" >/dev/null
echo "target $target built in $(( $(date +%s) - start )) s of wall time on $(nproc) cores"
python3 - "$log" "$slowest" <<'PY'
import collections, re, sys
log, slowest = sys.argv[1], int(sys.argv[2])
units = []
for line in open(log):
    seconds, obj = line.rstrip("\n").split("\t")
    units.append((float(seconds), obj))
libraries = collections.Counter()
for seconds, obj in units:
    m = re.search(r"CMakeFiles/([^/]+)\.dir/", obj)
    libraries[m.group(1) if m else "?"] += seconds
print(f"{'target':40s} {'compile s':>10s}")
for name, seconds in libraries.most_common():
    print(f"{name:40s} {seconds:10.1f}")
print(f"{'all':40s} {sum(s for s, _ in units):10.1f}\n\nslowest translation units:")
for seconds, obj in sorted(units, reverse=True)[:slowest]:
    source = re.sub(r".*CMakeFiles/[^/]+\.dir/", "", obj).removesuffix(".o")
    target = re.search(r"CMakeFiles/([^/]+)\.dir/", obj).group(1)
    print(f"{seconds:8.1f} s  {source}  ({target})")
PY
