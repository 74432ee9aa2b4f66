#!/usr/bin/env python3
# Sparse against densified rendering (issue 7): frame time and peak memory of the same
# scene through vl3's sparse path and through --densify, in one run, per backend.
"""Usage: bench/sparse_vs_dense.py [--backend tbb] [--frames 5] [--size 512x512] [--repeats 3] [INPUT ...]

Default inputs: ../shared/data/vdb/smoke.vdb and synthetic:sparse:512 (5% of 512^3 active).
Each input renders sparse and with --densify, as separate processes so that the peak
resident memory is each path's own, alternating the two paths --repeats times so that
drift in the machine's speed falls on both alike. Render time is the median over frames of
the render stage (frame 0 dropped: first touch and warm-up), then the median over repeats;
the ratio is the median of the per-repeat ratios. Peak memory is the child's own (wait4).
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
VL3 = os.path.join(ROOT, "build", "release", "core", "app", "vl3")
DEFAULT_INPUTS = [os.path.join(ROOT, "..", "shared", "data", "vdb", "smoke.vdb"), "synthetic:sparse:512"]


def run(input_path, backend, frames, size, densify):
    with tempfile.TemporaryDirectory() as folder:
        timings = os.path.join(folder, "t.json")
        command = [VL3, "render", "--input", input_path, "--backend", backend, "--frames", str(frames), "--size", size,
                   "--timings", timings, "--out", os.path.join(folder, "frame.png")]
        if densify:
            command.append("--densify")
        with open(os.path.join(folder, "err"), "w+") as err:
            child = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=err)
            _, status, usage = os.wait4(child.pid, 0)  # this child's own peak resident memory
            child.returncode = os.waitstatus_to_exitcode(status)
            err.seek(0)
            if child.returncode != 0:
                sys.exit(f"vl3 failed on {input_path}: {err.read().strip()}")
        peak_kb = usage.ru_maxrss
        records = [json.loads(line) for line in open(timings)]
        render = statistics.median(r["stages"]["render"] for r in records[1:] or records)
        samples = statistics.median(r["counters"].get("samples", 0) for r in records[1:] or records)
        return {"render_s": render, "peak_mib": peak_kb / 1024.0, "samples": samples}


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("inputs", nargs="*", default=DEFAULT_INPUTS)
    parser.add_argument("--backend", default="tbb")
    parser.add_argument("--frames", type=int, default=5)
    parser.add_argument("--size", default="512x512")
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    print(f"| input | backend | path | render s (median) | peak MiB | samples |")
    print(f"|---|---|---|---|---|---|")
    for input_path in args.inputs:
        runs = {"sparse": [], "dense": []}
        for _ in range(args.repeats):
            runs["sparse"].append(run(input_path, args.backend, args.frames, args.size, False))
            runs["dense"].append(run(input_path, args.backend, args.frames, args.size, True))
        name = os.path.basename(input_path)
        summary = {}
        for label, results in runs.items():
            summary[label] = {key: statistics.median(r[key] for r in results) for key in results[0]}
            r = summary[label]
            print(f"| {name} | {args.backend} | {label} | {r['render_s']:.4f} | {r['peak_mib']:.0f} | {r['samples']:.0f} |")
        ratio = statistics.median(s["render_s"] / d["render_s"] for s, d in zip(runs["sparse"], runs["dense"]))
        print(f"| {name} | | sparse/dense | {ratio:.2f} | "
              f"{summary['sparse']['peak_mib'] / summary['dense']['peak_mib']:.2f} | |")

if __name__ == "__main__":
    main()
