#!/usr/bin/env python3
# Streaming at production resolution (docs/streaming.md, Benchmarks): `mpiexec -n N vl3 render`
# of a 6144x3072 frame written as PNG, each rank encoding its rows (--encode-on ranks) or rank 0
# the gathered frame (--encode-on root); per-stage medians, and the share of the frame time that
# getting the frame out costs, with the model's prediction of encode and stream beside them.
"""Usage: bench/streaming.py [--ranks 1,2,4] [--frames 3] [--size 6144x3072] [--compositor radix-k]
                             [--calibration FILE] [--input synthetic:marschner-lobb:192]"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
VL3 = os.path.join(ROOT, "build", "release", "apps", "vl3", "vl3")
ENV = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")
SHOWN = ["render", "network", "blend", "encode", "stream", "write"]


def run(ranks, args, where, work):
    out, timings = os.path.join(work, f"frame_{where}.png"), os.path.join(work, f"t_{ranks}_{where}.json")
    command = ["mpiexec", "--oversubscribe", "--bind-to", "none", "-n", str(ranks), VL3, "render", "--input", args.input, "--size", args.size,
               "--compositor", args.compositor, "--frames", str(args.frames), "--backend", "tbb", "--encode-on", where,
               "--out", out, "--timings", timings, "--quiet"]
    subprocess.run(command, check=True, env=ENV)
    records = [json.loads(line) for line in open(timings)][1:] or [json.loads(line) for line in open(timings)]
    medians = {s: statistics.median(r["stages"][s] for r in records) for s in SHOWN}
    medians["total"] = statistics.median(r["total_seconds"] for r in records)
    medians["bytes"] = statistics.median(r["counters"].get("stream_bytes", 0) for r in records)
    return medians


def predicted(ranks, args):
    """The model's encode and stream for this run (vl3 render --dry-run: every refinement on)."""
    if not args.calibration:
        return None
    command = ["mpiexec", "--oversubscribe", "--bind-to", "none", "-n", str(ranks), VL3, "render", "--input",
               args.input, "--size", args.size, "--backend", "tbb", "--out", "unused.png", "--dry-run",
               "--calibration", args.calibration]
    lines = subprocess.run(command, check=True, capture_output=True, text=True, env=ENV).stdout.splitlines()
    names = next(line for line in lines if line.startswith("predicted seconds")).split()[2:]
    column = names.index(args.compositor) + 1
    stages = {line.split()[0]: float(line.split()[column]) for line in lines
              if line.split() and line.split()[0] in ("encode", "stream")}
    return stages


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--ranks", default="1,2,4")
    parser.add_argument("--frames", type=int, default=3)
    parser.add_argument("--size", default="6144x3072")
    parser.add_argument("--compositor", default="radix-k")
    parser.add_argument("--input", default="synthetic:marschner-lobb:192")
    parser.add_argument("--calibration", default="")
    args = parser.parse_args()
    print(f"{args.input} at {args.size}, {args.compositor}, tbb, medians of frames 2..{args.frames}")
    print(f"{'N':>3} {'encode on':>9} " + " ".join(f"{s:>9}" for s in SHOWN) +
          f" {'total':>9} {'out %':>6} {'MB coded':>8}  model encode/stream")
    with tempfile.TemporaryDirectory() as work:
        for ranks in [int(n) for n in args.ranks.split(",")]:
            model = predicted(ranks, args)
            for where in ["ranks", "root"]:
                m = run(ranks, args, where, work)
                # Getting the frame out: the encode, the stream of pieces and the write on rank 0,
                # and for root also the raw gather inside network, which ranks does not have.
                out = m["encode"] + m["stream"] + m["write"]
                line = f"{ranks:>3} {where:>9} " + " ".join(f"{m[s]:>9.4f}" for s in SHOWN)
                line += f" {m['total']:>9.4f} {100 * out / m['total']:>5.1f}% {m['bytes'] / 1e6:>8.2f}"
                if model and where == "ranks":
                    line += f"  {model['encode']:.4f} / {model['stream']:.4f}"
                print(line, flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
