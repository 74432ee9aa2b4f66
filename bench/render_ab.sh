#!/usr/bin/env bash
# The render benchmark of two builds, run alternately (machines are noisy): the median of each
# benchmark's medians per build and their ratio. For a change that must not cost speed.
set -euo pipefail
usage() {
  echo "usage: bench/render_ab.sh BEFORE_vl3_bench_render AFTER_vl3_bench_render [ROUNDS] [FILTER]" >&2
  exit 2
}
[ $# -ge 2 ] || usage
before=$1
after=$2
rounds=${3:-2}
filter=${4:-'render_256cube_1024/tbb|render_sparse_vs_dense'}
for bin in "$before" "$after"; do [ -x "$bin" ] || { echo "render_ab: '$bin' is not an executable" >&2; exit 2; }; done
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
for round in $(seq 1 "$rounds"); do
  for side in after before; do
    bin=$after
    [ "$side" = before ] && bin=$before
    # From the project root, where the benchmark finds ../shared/data.
    (cd "$root" && "$bin" --benchmark_filter="$filter" --benchmark_format=json \
      --benchmark_report_aggregates_only=true > "$work/${side}_$round.json" 2>/dev/null)
  done
done
python3 - "$work" "$rounds" <<'PY'
import json, statistics, sys
work, rounds = sys.argv[1], int(sys.argv[2])
rows = {}
for side in ("before", "after"):
    for r in range(1, rounds + 1):
        for b in json.load(open(f"{work}/{side}_{r}.json"))["benchmarks"]:
            if b.get("aggregate_name") == "median":
                rows.setdefault(b["run_name"].split("/iterations")[0], {}).setdefault(side, []).append(b["real_time"])
for name, v in rows.items():
    b, a = statistics.median(v["before"]), statistics.median(v["after"])
    print(f"{name:45s} before {b:8.2f} ms  after {a:8.2f} ms  after/before {a / b:.3f}")
PY
