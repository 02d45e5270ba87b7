#!/usr/bin/python3
"""Writes a large wavy grid mesh as .obj, .off and .xyz for the mesh-reading benchmark.

    /usr/bin/python3 tests/bench/make_big_mesh.py OUT_DIR [--side N]

An N x N grid of vertices on a wavy sheet (default N = 1400: 1.96 M vertices, 3.9 M triangles,
about 150 MB of OBJ), written the way common exporters write it: coordinates with 6 decimals
("%.6f", Blender's default), 1-based triangle faces in OBJ ("f a b c"), 0-based "3 a b c" in OFF.
Deterministic (no randomness), so every run measures the same bytes. Used by
cagebake_bench_mesh_read (tests/bench/mesh_read_bench.cpp); not a test.
"""

import math
import os
import sys


def main():
    args = sys.argv[1:]
    if not args:
        sys.exit(__doc__)
    out = args[0]
    side = int(args[args.index("--side") + 1]) if "--side" in args else 1400
    os.makedirs(out, exist_ok=True)

    vertices = []
    for j in range(side):
        y = j / (side - 1)
        for i in range(side):
            x = i / (side - 1)
            z = 0.05 * math.sin(12.0 * x) * math.cos(9.0 * y)
            vertices.append("%.6f %.6f %.6f" % (x - 0.5, y - 0.5, z))
    faces = []
    for j in range(side - 1):
        row = j * side
        for i in range(side - 1):
            a = row + i
            b, c, d = a + 1, a + side + 1, a + side
            faces.append((a, b, c))
            faces.append((a, c, d))

    with open(os.path.join(out, "big.obj"), "w") as f:
        f.write("# cagebake mesh-reading benchmark: %d x %d grid\n" % (side, side))
        f.write("".join("v %s\n" % v for v in vertices))
        f.write("".join("f %d %d %d\n" % (a + 1, b + 1, c + 1) for a, b, c in faces))
    with open(os.path.join(out, "big.off"), "w") as f:
        f.write("OFF\n%d %d 0\n" % (len(vertices), len(faces)))
        f.write("".join("%s\n" % v for v in vertices))
        f.write("".join("3 %d %d %d\n" % t for t in faces))
    with open(os.path.join(out, "big.xyz"), "w") as f:
        f.write("".join("%s\n" % v for v in vertices))
    for name in ("big.obj", "big.off", "big.xyz"):
        path = os.path.join(out, name)
        print("%s: %.1f MB" % (path, os.path.getsize(path) / 1e6))


if __name__ == "__main__":
    main()
