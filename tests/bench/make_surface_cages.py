#!/usr/bin/env python3
"""Writes the held-out cages of the near-surface measurements (docs/runtime.md "Near the surface")
into a directory: cages the unit tests do not use, for cagebake_bench_surface.

    python3 tests/bench/make_surface_cages.py tests/bench/surface_cages

- l_prism_b, u_prism_b, cross_prism, notched_cube, comb_thin: unions of boxes on a rectilinear
  lattice (every boundary face a lattice rectangle, two triangles: no T-junction, no sliver
  from ear clipping), rotated and moved off the axes. cross_prism and notched_cube have 270-degree
  (re-entrant) edges, notched_cube also a re-entrant vertex; u_prism_b's slot is 0.06 wide,
  u_thin_base's slot (0.06) ends 0.15 above the underside (lines that graze re-entrant edges),
  comb_thin's five teeth are 0.012 wide (under two voxels at 128).
- blob_star: an icosphere (162 vertices) with a smooth random radius in [0.6, 1.4]: star-shaped,
  concave and convex.
Deterministic (fixed seeds, fixed formatting)."""
import math
import os
import random
import sys


def rotation(ax, ay, az):
    cx, sx, cy, sy, cz, sz = math.cos(ax), math.sin(ax), math.cos(ay), math.sin(ay), math.cos(az), math.sin(az)
    rx = [[1, 0, 0], [0, cx, -sx], [0, sx, cx]]
    ry = [[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]]
    rz = [[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]]
    mul = lambda a, b: [[sum(a[i][k] * b[k][j] for k in range(3)) for j in range(3)] for i in range(3)]
    return mul(rz, mul(ry, rx))


def moved(points, angles, shift):
    r = rotation(*angles)
    return [tuple(sum(r[i][k] * p[k] for k in range(3)) + shift[i] for i in range(3)) for p in points]


def box_union(xs, ys, zs, filled):
    """Boundary of the union of lattice cells (i, j, k) with filled(i, j, k), outward triangles."""
    nx, ny, nz = len(xs) - 1, len(ys) - 1, len(zs) - 1
    full = lambda i, j, k: 0 <= i < nx and 0 <= j < ny and 0 <= k < nz and filled(i, j, k)
    index, points, tris = {}, [], []

    def vertex(i, j, k):
        if (i, j, k) not in index:
            index[(i, j, k)] = len(points)
            points.append((xs[i], ys[j], zs[k]))
        return index[(i, j, k)]

    for i in range(nx):
        for j in range(ny):
            for k in range(nz):
                if not full(i, j, k):
                    continue
                for axis in range(3):
                    for side in (0, 1):
                        n = [i, j, k]
                        n[axis] += 1 if side else -1
                        if full(*n):
                            continue
                        # The face's four corners, counter-clockwise seen from outside.
                        u, v = (axis + 1) % 3, (axis + 2) % 3
                        base = [i, j, k]
                        base[axis] += side
                        quad = []
                        for du, dv in ((0, 0), (1, 0), (1, 1), (0, 1)):
                            c = list(base)
                            c[u] += du
                            c[v] += dv
                            quad.append(vertex(*c))
                        if not side:
                            quad.reverse()
                        tris += [(quad[0], quad[1], quad[2]), (quad[0], quad[2], quad[3])]
    return points, tris


def icosphere2():
    g = (1 + math.sqrt(5)) / 2
    p = [(-1, g, 0), (1, g, 0), (-1, -g, 0), (1, -g, 0), (0, -1, g), (0, 1, g), (0, -1, -g), (0, 1, -g), (g, 0, -1),
         (g, 0, 1), (-g, 0, -1), (-g, 0, 1)]
    t = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4), (11, 10, 2), (10, 7, 6),
         (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8), (3, 8, 9), (4, 9, 5), (2, 4, 11), (6, 2, 10),
         (8, 6, 7), (9, 8, 1)]
    unit = lambda v: tuple(c / math.sqrt(sum(x * x for x in v)) for c in v)
    p = [unit(v) for v in p]
    for _ in range(2):
        mid, nt = {}, []

        def m(a, b):
            key = (min(a, b), max(a, b))
            if key not in mid:
                p.append(unit(tuple(p[a][i] + p[b][i] for i in range(3))))
                mid[key] = len(p) - 1
            return mid[key]

        for a, b, c in t:
            ab, bc, ca = m(a, b), m(b, c), m(c, a)
            nt += [(a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca)]
        t = nt
    return p, t


def star_blob(seed):
    rng = random.Random(seed)
    points, tris = icosphere2()
    waves = []
    for _ in range(5):
        d = [rng.gauss(0, 1) for _ in range(3)]
        norm = math.sqrt(sum(c * c for c in d))
        waves.append(([c / norm for c in d], rng.uniform(1.5, 3.5), rng.uniform(0, 2 * math.pi), rng.uniform(0.04, 0.1)))
    out = []
    for v in points:
        r = 1.0 + sum(a * math.sin(f * sum(d[i] * v[i] for i in range(3)) + ph) for d, f, ph, a in waves)
        r = min(1.4, max(0.6, r))
        out.append(tuple(r * c for c in v))
    return out, tris


def write(path, points, tris):
    with open(path, "w") as f:
        f.write("# cagebake held-out cage (tests/bench/make_surface_cages.py)\n")
        for p in points:
            f.write("v %.12g %.12g %.12g\n" % p)
        for a, b, c in tris:
            f.write("f %d %d %d\n" % (a + 1, b + 1, c + 1))


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else "surface_cages"
    os.makedirs(out, exist_ok=True)
    cages = {}
    # L: 1.6 x 1.2 with a 0.5-thick limb, 0.7 deep.
    p, t = box_union([0, 0.6, 1.6], [0, 0.5, 1.2], [0, 0.7], lambda i, j, k: not (i == 1 and j == 1))
    cages["l_prism_b"] = moved(p, (0.4, -0.7, 1.3), (3.0, -1.0, 0.5)), t
    # U: limbs 0.45 wide, slot 0.06 wide and 1.1 deep.
    p, t = box_union([0, 0.45, 0.51, 0.96], [0, 0.4, 1.5], [0, 0.8], lambda i, j, k: not (i == 1 and j == 1))
    cages["u_prism_b"] = moved(p, (-0.2, 0.9, 0.3), (-2.0, 0.5, 1.0)), t
    # U on a thin base (0.15): the rays from the base's underside meet the slot's re-entrant
    # edges within 8 voxels (at 32-128), and rays beside them pass those edges by.
    p, t = box_union([0, 0.9, 0.96, 1.86], [0, 0.15, 1.0], [0, 0.6], lambda i, j, k: not (i == 1 and j == 1))
    cages["u_thin_base"] = moved(p, (0.3, 0.2, -0.4), (0.5, -0.5, 0.25)), t
    # Plus sign: four re-entrant edges.
    p, t = box_union([0, 0.5, 1.0, 1.5], [0, 0.5, 1.0, 1.5], [0, 0.6], lambda i, j, k: i == 1 or j == 1)
    cages["cross_prism"] = moved(p, (0.25, 0.35, -0.6), (0.3, 0.2, -0.1)), t
    # Cube minus an octant: three re-entrant edges meeting at a re-entrant vertex.
    p, t = box_union([0, 0.5, 1.0], [0, 0.5, 1.0], [0, 0.5, 1.0], lambda i, j, k: not (i == 1 and j == 1 and k == 1))
    cages["notched_cube"] = moved(p, (0.6, -0.3, 0.9), (1.0, 2.0, 3.0)), t
    # Comb: a 1.2 x 0.3 spine with five teeth 0.012 wide and 0.8 long, 0.4 deep.
    xs, teeth = [0.0], []
    for n in range(5):
        xs += [xs[-1] + 0.2, xs[-1] + 0.212]
        teeth.append(len(xs) - 2)
    xs.append(xs[-1] + 0.2)
    p, t = box_union(xs, [0, 0.3, 1.1], [0, 0.4], lambda i, j, k: j == 0 or i in teeth)
    cages["comb_thin"] = moved(p, (0.1, 0.2, 0.15), (0.0, 0.0, 0.0)), t
    cages["blob_star"] = star_blob(2026)
    for name, (p, t) in cages.items():
        write(os.path.join(out, name + ".obj"), p, t)
        print("%s: %d vertices, %d triangles" % (name, len(p), len(t)))


if __name__ == "__main__":
    main()
