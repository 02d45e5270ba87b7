#!/usr/bin/python3
"""Accuracy of harmonic bakes against a finer bake of the same cage (docs/harmonic.md "Accuracy").

    /usr/bin/python3 tests/bench/harmonic_accuracy.py CAGE [--resolutions 64,128,256]
        [--reference 384] [--points 400000] [--distance 0.02] [--bakes DIR] [--cli PATH]

Bakes CAGE with `cagebake bake` at each resolution and at the reference resolution (files
DIR/<stem>_<N>.vdb are reused when present, so a second run only samples), draws random points
in the cage's bounding box, keeps those inside the cage and at least --distance x bbox diagonal
from it (exact point-triangle distances), samples every bake there (trilinear, as bind does) and
prints, per resolution, the max / 99th percentile / median over points of max_i |w_i - w_i^ref|;
the worst point, its distance to the nearest cage edge in voxels and that edge's interior
dihedral angle (> 180: re-entrant, where harmonic functions are singular); and the trilinear
floor: the reference restricted to that resolution's voxel centres and interpolated, i.e. the
error of storing even a perfect solution on that grid.

Not a test (it needs minutes and, at 384 on the Ogre, ~6 GB): a measurement to reproduce.
Needs the `cagebake` module (scripts/build.sh writes the .pth; else PYTHONPATH=build/python).
"""
import argparse
import os
import subprocess
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, os.path.join(ROOT, "build", "python"))
import cagebake  # noqa: E402


def segment_distance(P, a, b):
    ab = b - a
    t = np.clip((P - a) @ ab / max(ab @ ab, 1e-300), 0.0, 1.0)
    return np.linalg.norm(P - (a + t[:, None] * ab), axis=1)


def triangle_distance(P, a, b, c):
    """Distance from each point to the triangle abc (plane where the projection is inside, else edges)."""
    n = np.cross(b - a, c - a)
    nn = np.linalg.norm(n)
    d = np.minimum(segment_distance(P, a, b), np.minimum(segment_distance(P, b, c), segment_distance(P, c, a)))
    if nn == 0.0:
        return d
    n = n / nn
    h = (P - a) @ n
    Q = P - h[:, None] * n
    inside = np.ones(len(P), dtype=bool)
    for u, v in ((a, b), (b, c), (c, a)):
        inside &= (np.cross(v - u, Q - u) @ n) >= 0.0
    return np.where(inside, np.abs(h), d)


def cage_distance(P, V, T):
    d = np.full(len(P), np.inf)
    for t in T:
        d = np.minimum(d, triangle_distance(P, V[t[0]], V[t[1]], V[t[2]]))
    return d


def edge_dihedrals(V, T):
    """Interior dihedral angle (degrees) of every edge of a closed, consistently oriented cage."""
    a, b, c = V[T[:, 0]], V[T[:, 1]], V[T[:, 2]]
    volume = np.einsum("ij,ij->i", a, np.cross(b, c)).sum()
    outward = 1.0 if volume > 0 else -1.0
    normals = outward * np.cross(b - a, c - a)
    normals /= np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-300)
    faces = {}
    for k, t in enumerate(T):
        for j in range(3):
            faces.setdefault(tuple(sorted((int(t[j]), int(t[(j + 1) % 3])))), []).append(k)
    angles = {}
    for e, fs in faces.items():
        if len(fs) != 2:
            continue
        n1, n2 = normals[fs[0]], normals[fs[1]]
        far = [int(u) for u in T[fs[1]] if int(u) not in e][0]
        turn = np.degrees(np.arccos(np.clip(n1 @ n2, -1.0, 1.0)))
        convex = (V[far] - V[e[0]]) @ n1 < 0.0
        angles[e] = 180.0 - turn if convex else 180.0 + turn
    return angles


def bake(cli, cage, n, directory):
    stem = os.path.splitext(os.path.basename(cage))[0]
    path = os.path.join(directory, f"{stem}_{n}.vdb")
    if not os.path.exists(path):
        print(f"  baking {stem} at {n}...", file=sys.stderr, flush=True)
        subprocess.run([cli, "bake", cage, "-o", path, "--resolution", str(n), "--quiet"], check=True)
    return path


def trilinear_floor(ref, grid, P):
    """The reference sampled at the 8 voxel centres of `grid` around each point, interpolated."""
    o, h = np.array(grid.origin), grid.voxel_size
    g = (P - o) / h
    i0 = np.floor(g)
    f = g - i0
    out = np.zeros((len(P), grid.vertex_count))
    for corner in range(8):
        d = np.array([(corner >> 0) & 1, (corner >> 1) & 1, (corner >> 2) & 1])
        w = np.prod(np.where(d == 1, f, 1.0 - f), axis=1)
        out += w[:, None] * ref.sample(o + (i0 + d) * h)
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("cage")
    ap.add_argument("--resolutions", default="64,128,256")
    ap.add_argument("--reference", type=int, default=384)
    ap.add_argument("--points", type=int, default=400000, help="random points drawn in the bounding box")
    ap.add_argument("--distance", type=float, default=0.02, help="minimum distance from the cage, x bbox diagonal")
    ap.add_argument("--bakes", default=os.path.join(ROOT, "build", "accuracy"), help="where bakes are kept")
    ap.add_argument("--cli", default=os.path.join(ROOT, "build", "bin", "cagebake"))
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args()
    resolutions = [int(r) for r in args.resolutions.split(",") if r]
    os.makedirs(args.bakes, exist_ok=True)

    paths = {n: bake(args.cli, args.cage, n, args.bakes) for n in resolutions + [args.reference]}
    ref = cagebake.open_bake(paths[args.reference])
    V, T = np.asarray(ref.cage_vertices), np.asarray(ref.cage_triangles)
    lo, hi = V.min(0), V.max(0)
    diag = float(np.linalg.norm(hi - lo))
    rng = np.random.default_rng(args.seed)
    P = lo + (hi - lo) * rng.random((args.points, 3))
    P = P[ref.inside(P)]
    P = P[cage_distance(P, V, T) >= args.distance * diag]
    Wref = ref.sample(P)
    angles = edge_dihedrals(V, T)
    edges = list(angles)

    print(f"cage {args.cage}: {len(V)} vertices, bbox diagonal {diag:.6g}; {len(P)} points inside and "
          f">= {args.distance:g} x diagonal from the cage; reference: resolution {args.reference}")
    print(f"{'N':>5} {'max':>9} {'p99':>9} {'median':>9}   {'worst point':<28} {'edge':>9} {'dihedral':>8} "
          f"{'dist/h':>6}   {'floor max':>9} {'floor p99':>9}")
    worst = {}
    for n in resolutions:
        grid = cagebake.open_bake(paths[n])
        e = np.abs(grid.sample(P) - Wref).max(axis=1)
        k = int(e.argmax())
        x = P[k]
        dist = [segment_distance(x[None, :], V[a], V[b])[0] for a, b in edges]
        j = int(np.argmin(dist))
        floor = np.abs(trilinear_floor(ref, grid, P) - Wref).max(axis=1)
        worst[n] = e.max()
        point = "(" + " ".join(f"{c:.3f}" for c in x) + ")"
        print(f"{n:>5} {e.max():9.2e} {np.quantile(e, 0.99):9.2e} {np.median(e):9.2e}   {point:<28} "
              f"{edges[j][0]:>4}-{edges[j][1]:<4} {angles[edges[j]]:8.1f} {dist[j] / grid.voxel_size:6.1f}   "
              f"{floor.max():9.2e} {np.quantile(floor, 0.99):9.2e}")
        del grid
    if len(resolutions) > 1:
        a, b = resolutions[0], resolutions[-1]
        print(f"max error shrinks {worst[a] / worst[b]:.1f}x from {a} to {b}")


if __name__ == "__main__":
    main()
