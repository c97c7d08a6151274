#!/usr/bin/python3
"""Writes a synthetic LiDAR-like terrain as a binary little-endian PLY (float x, y, z and
uchar red, green, blue: 15 bytes a point), for the large-scan measurements of
docs/large-scans.md. The terrain is 400 x 300 m (z up, as LAS): rolling hills, ridges and
a few buildings; points scattered uniformly over the ground, coloured by height. The
points come in scan order (--order scan, the default: as an airborne scanner records them,
strip after strip across the terrain, each strip in scan lines of alternating direction) or
shuffled (--order random: the worst case for locality). Written in blocks, so a 100 M point
file needs little memory.

    tools/make-terrain.py POINTS OUT.ply [--order scan|random] [--seed N]
"""
import argparse
import os
import sys

import numpy as np

WIDTH, DEPTH = 400.0, 300.0
BLOCK = 2_000_000


def height(x, y):
    h = 12.0 * np.sin(x / 61.0) * np.cos(y / 47.0) + 6.0 * np.sin((x + 2.0 * y) / 23.0)
    h += 1.5 * np.sin(x / 3.7) * np.sin(y / 4.1)
    # buildings: flat roofs on a grid of blocks
    bx, by = np.floor(x / 40.0), np.floor(y / 40.0)
    inside = ((x % 40.0) > 12.0) & ((x % 40.0) < 28.0) & ((y % 40.0) > 10.0) & ((y % 40.0) < 30.0)
    tall = ((bx * 7 + by * 13) % 5 == 0) & inside
    return np.where(tall, h + 8.0 + (bx % 3) * 4.0, h)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("points", type=int, help="number of points (>= 1)")
    ap.add_argument("out", help="output .ply")
    ap.add_argument("--order", choices=["scan", "random"], default="scan")
    ap.add_argument("--seed", type=int, default=1)
    a = ap.parse_args()
    if a.points < 1:
        sys.exit("make-terrain.py: POINTS must be at least 1")
    rng = np.random.default_rng(a.seed)
    rec = np.dtype([("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("r", "u1"), ("g", "u1"), ("b", "u1")])
    tmp = a.out + ".part"
    with open(tmp, "wb") as f:
        f.write(("ply\nformat binary_little_endian 1.0\ncomment synthetic terrain, tools/make-terrain.py\n"
                 f"element vertex {a.points}\nproperty float x\nproperty float y\nproperty float z\n"
                 "property uchar red\nproperty uchar green\nproperty uchar blue\nend_header\n").encode())
        done = 0
        while done < a.points:
            n = min(BLOCK, a.points - done)
            x = rng.uniform(0.0, WIDTH, n)
            if a.order == "scan":  # block k is strip k of the terrain, in 0.5 m scan lines
                y0 = DEPTH * done / a.points
                y = y0 + rng.uniform(0.0, DEPTH * n / a.points, n)
                line = np.floor(y / 0.5)
                key = np.where(line % 2 == 0, x, WIDTH - x)
                order = np.lexsort((key, line))
                x, y = x[order], y[order]
            else:
                y = rng.uniform(0.0, DEPTH, n)
            z = height(x, y) + rng.normal(0.0, 0.02, n)
            t = np.clip((z + 20.0) / 50.0, 0.0, 1.0)
            b = np.empty(n, rec)
            b["x"], b["y"], b["z"] = x, y, z
            b["r"] = (60 + 150 * t).astype(np.uint8)
            b["g"] = (120 + 80 * np.sin(6.0 * t) ** 2).astype(np.uint8)
            b["b"] = (50 + 60 * (1 - t)).astype(np.uint8)
            b.tofile(f)
            done += n
            print(f"\rmake-terrain: {done:,} of {a.points:,} points", end="", file=sys.stderr)
    print(file=sys.stderr)
    os.replace(tmp, a.out)


if __name__ == "__main__":
    main()
