#!/usr/bin/env python3
# Strong and weak scaling drivers (paper section 5): runs `mpiexec -n N vl3 render` for
# each rank count and compositor and writes per-stage medians as CSV and JSON.
"""Usage: bench/scaling.py [strong|weak|both] [--ranks 1,2,4,8] [--frames 4] [--shared-memory auto|off]
                        [--out out/scaling]

strong: the volume and the image stay fixed while N grows (paper: 2048^3 at 2048^2;
        here synthetic:field:256 at 1024x1024, which fits 2 cores and 24 GiB).
weak:   voxels and pixels per rank stay fixed (paper: 512^3 and 512^2 per rank; here
        128^3 voxels and 256^2 pixels per rank), so N ranks render a cube of side
        128 * N^(1/3) into an image of N * 256^2 pixels.
--shared-memory: vl3 render's flag; off composites with messages, as ranks on different nodes do.
"""
import argparse
import csv
import json
import os
import statistics
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
VL3 = os.path.join(ROOT, "build", "release", "apps", "vl3", "vl3")
STAGES = ["load", "partition", "upload", "render", "readback", "network", "composite-upload", "blend",
          "composite-readback", "encode", "stream", "write"]
COMPOSITORS = ["serial-direct-send", "parallel-direct-send", "binary-swap", "radix-k"]
ENV = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")


def weak_image(ranks):
    width, height = 256, 256
    for i in range(ranks.bit_length() - 1):  # double width, then height, alternately
        if i % 2 == 0:
            width *= 2
        else:
            height *= 2
    return width, height


def configuration(kind, ranks):
    if kind == "strong":
        return "synthetic:field:256", (1024, 1024)
    side = round(128 * ranks ** (1.0 / 3.0))
    return "synthetic:field:%d" % side, weak_image(ranks)


def run(kind, ranks, compositor, frames, shared_memory):
    source, (width, height) = configuration(kind, ranks)
    with tempfile.TemporaryDirectory() as folder:
        timings = os.path.join(folder, "t.json")
        # Each rank gets its share of the cores, as one rank per device would have.
        threads = max(1, (os.cpu_count() or 1) // ranks)
        # --bind-to none: Open MPI binds each rank to one core by default, which would
        # leave a rank's threads sharing that core (half speed for 1 rank of 2 threads).
        command = ["mpiexec", "--oversubscribe", "--bind-to", "none", "-n", str(ranks), VL3, "render", "--input", source,
                   "--threads", str(threads),
                   "--size", "%dx%d" % (width, height), "--frames", str(frames), "--compositor", compositor,
                   "--shared-memory", shared_memory,
                   "--out", os.path.join(folder, "f.png"), "--timings", timings, "--quiet"]
        done = subprocess.run(command, env=ENV, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        if done.returncode != 0:
            sys.exit("scaling.py: %s failed:\n%s" % (" ".join(command), done.stderr))
        records = [json.loads(line) for line in open(timings)]
    # Frame 0 carries load and upload; later frames show the steady state.
    steady = records[1:] if len(records) > 1 else records
    row = {"kind": kind, "ranks": ranks, "compositor": compositor, "volume": source, "image": "%dx%d" % (width, height),
           "threads_per_rank": max(1, (os.cpu_count() or 1) // ranks), "frames": len(steady),
           "shared_memory": shared_memory, "in_place": bool(records[-1].get("in_place", False))}
    for stage in STAGES:
        row[stage] = statistics.median(r["stages"][stage] for r in steady)
    row["load"] = records[0]["stages"]["load"]
    row["upload"] = records[0]["stages"]["upload"]
    row["total_per_frame"] = statistics.median(sum(r["stages"][s] for s in ["render", "readback", "network",
                                                                              "composite-upload", "blend",
                                                                              "composite-readback"]) for r in steady)
    row["bytes_sent"] = statistics.median(r["counters"].get("bytes_sent", 0.0) for r in steady)
    return row


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("kind", nargs="?", default="both", choices=["strong", "weak", "both"])
    parser.add_argument("--ranks", default="1,2,4,8")
    parser.add_argument("--frames", type=int, default=4)
    parser.add_argument("--compositors", default=",".join(COMPOSITORS))
    parser.add_argument("--shared-memory", default="auto", choices=["auto", "off"])
    parser.add_argument("--out", default=os.path.join(ROOT, "out", "scaling"))
    args = parser.parse_args()
    if not os.path.exists(VL3):
        sys.exit("scaling.py: %s not found; run scripts/setup.sh build first" % VL3)
    kinds = ["strong", "weak"] if args.kind == "both" else [args.kind]
    rows = []
    for kind in kinds:
        for ranks in [int(n) for n in args.ranks.split(",")]:
            for compositor in args.compositors.split(","):
                row = run(kind, ranks, compositor, args.frames + 1, args.shared_memory)
                print("%-6s N=%-2d %-21s render %.4f  network %.4f  blend %.4f  total %.4f s" % (
                    kind, ranks, compositor, row["render"], row["network"], row["blend"], row["total_per_frame"]),
                    file=sys.stderr)
                rows.append(row)
    os.makedirs(args.out, exist_ok=True)
    with open(os.path.join(args.out, "scaling.json"), "w") as out:
        json.dump(rows, out, indent=1)
    with open(os.path.join(args.out, "scaling.csv"), "w", newline="") as out:
        writer = csv.DictWriter(out, fieldnames=list(rows[0].keys()))
        writer.writeheader()
        writer.writerows(rows)
    print("scaling.py: wrote %s/scaling.csv and scaling.json" % args.out, file=sys.stderr)


if __name__ == "__main__":
    main()
