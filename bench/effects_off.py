#!/usr/bin/env python3
# Issue 9's check that the effect machinery costs nothing when off: the same plain scene
# (no effects) rendered by a vl3 built before effects existed and by this one, in one run.
"""Usage: bench/effects_off.py --before OLD_VL3 [--backends tbb,opencl,glsl,reference] [--frames 6]
       [--repeats 5] [--size 512x512] [INPUT ...]

OLD_VL3 is a vl3 binary built from a revision before effects (say: git worktree add
/tmp/vl3-before 44e46f0 && cmake --preset release && cmake --build build/release --target vl3
there). Each repeat runs the old and the new binary once per backend and input, alternately,
so drift in the machine's speed falls on both; a run's time is the median of its render
stages (frame 0 dropped); the ratio is the median over repeats of new / old.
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


def render_seconds(binary, input_path, backend, frames, size):
    with tempfile.TemporaryDirectory() as folder:
        timings = os.path.join(folder, "t.json")
        command = [binary, "render", "--input", input_path, "--backend", backend, "--frames", str(frames), "--size",
                   size, "--timings", timings, "--out", os.path.join(folder, "f.png"), "--quiet"]
        result = subprocess.run(command, capture_output=True, text=True)
        if result.returncode != 0:
            sys.exit(f"{binary} failed on {input_path} ({backend}): {result.stderr.strip()}")
        records = [json.loads(line) for line in open(timings)]
        return statistics.median(r["stages"]["render"] for r in records[1:])


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("inputs", nargs="*", default=["synthetic:marschner-lobb:256"])
    parser.add_argument("--before", required=True, help="vl3 built before effects")
    parser.add_argument("--backends", default="tbb,opencl,glsl")
    parser.add_argument("--frames", type=int, default=6)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--size", default="512x512")
    args = parser.parse_args()
    print("| input | backend | before s | now s | now/before (median of repeats) |")
    print("|---|---|---|---|---|")
    for input_path in args.inputs:
        for backend in args.backends.split(","):
            before, now, ratios = [], [], []
            for _ in range(args.repeats):
                b = render_seconds(args.before, input_path, backend, args.frames, args.size)
                n = render_seconds(VL3, input_path, backend, args.frames, args.size)
                before.append(b)
                now.append(n)
                ratios.append(n / b)
            print(f"| {os.path.basename(input_path)} | {backend} | {statistics.median(before):.4f} | "
                  f"{statistics.median(now):.4f} | {statistics.median(ratios):.3f} |", flush=True)


if __name__ == "__main__":
    main()
