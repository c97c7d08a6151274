#!/usr/bin/python3
"""Writes a copy of an ASCII PLY point cloud (x y z first on each vertex line, as the
Stanford dragon's) with isolated points added: COUNT floaters, each at a distance of 5 to 50
times the cloud's spacing from a random point of the cloud, in a random direction, kept only
where no point of the cloud lies within 5 spacings (the 27 grid cells of edge 5 spacings
about it are empty). The spacing is the median over 2,000 sampled points of the mean
distance to their 8 nearest neighbours (scene.h's rule). Output: binary little-endian PLY,
float x, y, z, the cloud first, the floaters last. Seeded: the same file every run. For the
radius clamp's before/after in docs/io-lod.md.

    tools/docs/floaters.py IN.ply OUT.ply [--count 300] [--seed 26]
"""
import argparse
import math
import random
import struct
import sys


def read_ascii_vertices(path):
    with open(path, "rb") as f:
        count = None
        while True:
            line = f.readline()
            if not line:
                sys.exit(f"{path}: no end_header")
            words = line.split()
            if words[:2] == [b"element", b"vertex"]:
                count = int(words[2])
            if words[:1] == [b"format"] and words[1] != b"ascii":
                sys.exit(f"{path}: not an ASCII PLY")
            if words == [b"end_header"]:
                break
        if count is None:
            sys.exit(f"{path}: no vertex element")
        points = []
        for _ in range(count):
            w = f.readline().split()
            points.append((float(w[0]), float(w[1]), float(w[2])))
        return points


def grid_of(points, cell):
    grid = {}
    for i, p in enumerate(points):
        grid.setdefault(tuple(math.floor(c / cell) for c in p), []).append(i)
    return grid


def near(grid, cell, q, reach):
    k = [math.floor(c / cell) for c in q]
    for dx in range(-reach, reach + 1):
        for dy in range(-reach, reach + 1):
            for dz in range(-reach, reach + 1):
                yield from grid.get((k[0] + dx, k[1] + dy, k[2] + dz), ())


def spacing(points, rng):
    lo = [min(p[a] for p in points) for a in range(3)]
    hi = [max(p[a] for p in points) for a in range(3)]
    volume_cell = max(hi[a] - lo[a] for a in range(3)) / 256
    grid = grid_of(points, volume_cell)
    means = []
    for i in rng.sample(range(len(points)), min(2000, len(points))):
        p = points[i]
        d = sorted(math.dist(p, points[j]) for j in near(grid, volume_cell, p, 2) if j != i)[:8]
        if len(d) == 8:
            means.append(sum(d) / 8)
    means.sort()
    return means[len(means) // 2]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("input")
    ap.add_argument("output")
    ap.add_argument("--count", type=int, default=300)
    ap.add_argument("--seed", type=int, default=26)
    a = ap.parse_args()
    rng = random.Random(a.seed)
    points = read_ascii_vertices(a.input)
    h = spacing(points, rng)
    cell = 5 * h
    grid = grid_of(points, cell)
    floaters = []
    while len(floaters) < a.count:
        p = points[rng.randrange(len(points))]
        u = [rng.gauss(0, 1) for _ in range(3)]
        norm = math.sqrt(sum(c * c for c in u))
        d = h * rng.uniform(5, 50)
        q = tuple(p[k] + d * u[k] / norm for k in range(3))
        if next(near(grid, cell, q, 1), None) is None:
            floaters.append(q)
    with open(a.output, "wb") as f:
        n = len(points) + len(floaters)
        f.write(f"ply\nformat binary_little_endian 1.0\ncomment {a.input} and {len(floaters)} floaters, "
                f"spacing {h:.6g}, seed {a.seed}\nelement vertex {n}\nproperty float x\nproperty float y\n"
                "property float z\nend_header\n".encode())
        for p in points + floaters:
            f.write(struct.pack("<3f", *p))
    print(f"{a.output}: {len(points)} points, spacing {h:.6g}, {len(floaters)} floaters at 5-50 spacings", file=sys.stderr)


if __name__ == "__main__":
    main()
