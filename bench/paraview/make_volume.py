#!/usr/bin/env python3
"""Writes the Marschner-Lobb test function on an N^3 lattice as an 8-bit NRRD (detached raw
beside it), the volume both vl3 and ParaView read in bench/paraview/compare.sh."""
import math
import sys


def main():
    if len(sys.argv) != 3:
        sys.exit("usage: make_volume.py N OUT.nhdr")
    n, out = int(sys.argv[1]), sys.argv[2]
    alpha, fm = 0.25, 6.0
    row = bytearray(n)
    with open(out[:-5] + ".raw", "wb") as raw:
        for k in range(n):
            z = 2.0 * k / (n - 1) - 1.0
            for j in range(n):
                y = 2.0 * j / (n - 1) - 1.0
                r2 = y * y
                for i in range(n):
                    x = 2.0 * i / (n - 1) - 1.0
                    rho = math.cos(2.0 * math.pi * fm * math.cos(math.pi * math.sqrt(x * x + r2) / 2.0))
                    v = (1.0 - math.sin(math.pi * z / 2.0) + alpha * (1.0 + rho)) / (2.0 * (1.0 + alpha))
                    row[i] = max(0, min(255, int(v * 255.0 + 0.5)))
                raw.write(row)
    with open(out, "w") as header:
        header.write("NRRD0004\ntype: uint8\ndimension: 3\nsizes: %d %d %d\nspacings: 1 1 1\n"
                     "encoding: raw\ndata file: %s\n" % (n, n, n, out.split("/")[-1][:-5] + ".raw"))


if __name__ == "__main__":
    main()
