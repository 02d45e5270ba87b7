#!/usr/bin/python3
"""Where a bake's worst points lie relative to the cage (docs/harmonic.md "The Ogre's default bake:
diagnosis"): for each point, its distance to the surface, the nearest re-entrant edges (interior
dihedral > 180 degrees) with their dihedral and distance, the nearest re-entrant vertex (a vertex
whose incident edges include one > 180 degrees and whose interior solid angle exceeds 2 pi), and
the local thickness of the cage through the point (the shortest chord inside the cage through it
over 2000 directions), all in world units and in voxels of the bake at each --resolutions N.

    /usr/bin/python3 tests/bench/worst_point_geometry.py CAGE --points X,Y,Z [X,Y,Z ...] [--resolutions 128,256]

A diagnosis, not a test: no bake is run; voxel = longest bounding-box side / N.
"""
import argparse
import os
import re
import sys
import types

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
# harmonic_accuracy imports the Python module for its bakes; only its geometry is used here.
sys.modules.setdefault("cagebake", types.ModuleType("cagebake"))
from harmonic_accuracy import cage_distance, edge_dihedrals, segment_distance  # noqa: E402


def read_obj(path):
    V, T = [], []
    for line in open(path):
        f = line.split()
        if not f:
            continue
        if f[0] == "v":
            V.append([float(x) for x in f[1:4]])
        elif f[0] == "f":
            idx = [int(x.split("/")[0]) - 1 for x in f[1:]]
            for k in range(1, len(idx) - 1):
                T.append([idx[0], idx[k], idx[k + 1]])
    return np.array(V), np.array(T)


def solid_angles(V, T):
    """Interior solid angle at every vertex: the signed solid angle (Van Oosterom-Strackee) that
    the triangles not incident to v subtend at v (a closed surface seen from a point on it
    subtends the interior angle of its cone there: 2 pi on a flat spot, > 2 pi re-entrant)."""
    a, b, c = V[T[:, 0]], V[T[:, 1]], V[T[:, 2]]
    volume = np.einsum("ij,ij->i", a, np.cross(b, c)).sum()
    sign = 1.0 if volume > 0 else -1.0
    omega = np.zeros(len(V))
    for v in range(len(V)):
        keep = ~(T == v).any(axis=1)
        A, B, C = a[keep] - V[v], b[keep] - V[v], c[keep] - V[v]
        la, lb, lc = (np.linalg.norm(X, axis=1) for X in (A, B, C))
        num = np.einsum("ij,ij->i", A, np.cross(B, C))
        den = la * lb * lc + np.einsum("ij,ij->i", A, B) * lc + np.einsum("ij,ij->i", A, C) * lb + np.einsum("ij,ij->i", B, C) * la
        omega[v] = 2.0 * np.arctan2(num, den).sum() * sign
    return omega


def ray_exit(p, d, V, T):
    """Distance along d from p to the first triangle hit (Moller-Trumbore over all triangles)."""
    a, b, c = V[T[:, 0]], V[T[:, 1]], V[T[:, 2]]
    e1, e2 = b - a, c - a
    h = np.cross(d, e2)
    det = np.einsum("ij,ij->i", e1, h)
    ok = np.abs(det) > 1e-14
    inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
    s = p - a
    u = inv * np.einsum("ij,ij->i", s, h)
    q = np.cross(s, e1)
    v = inv * (q @ d)
    t = inv * np.einsum("ij,ij->i", e2, q)
    hit = ok & (u >= 0) & (v >= 0) & (u + v <= 1) & (t > 0)
    return t[hit].min() if hit.any() else np.inf


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("cage")
    ap.add_argument("--points", nargs="+", required=True, help="X,Y,Z ... (a flag: coordinates may start with -)")
    ap.add_argument("--resolutions", default="128,256")
    ap.add_argument("--edges", type=int, default=3, help="nearest re-entrant edges listed per point")
    # A coordinate triple like -5.7,21,-2.8 is a value, not an option (argparse would take it for one).
    a = ap.parse_args([" " + x if re.match(r"^-[0-9.]+,", x) else x for x in sys.argv[1:]])
    V, T = read_obj(a.cage)
    side = float((V.max(0) - V.min(0)).max())
    diag = float(np.linalg.norm(V.max(0) - V.min(0)))
    Ns = [int(n) for n in a.resolutions.split(",")]
    angles = edge_dihedrals(V, T)
    reentrant = [(e, ang) for e, ang in angles.items() if ang > 180.0 + 1e-9]
    omega = solid_angles(V, T)
    rv = [v for v in range(len(V)) if omega[v] > 2 * np.pi * (1 + 1e-6)]
    rng = np.random.default_rng(0)
    dirs = rng.normal(size=(2000, 3))
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    print("cage %s: %d vertices, diagonal %.3f, longest side %.3f; %d re-entrant edges (> 180 deg), %d > 210 deg; "
          "%d re-entrant vertices (solid angle > 2 pi)" % (os.path.basename(a.cage), len(V), diag, side, len(reentrant),
                                                          sum(1 for _, g in reentrant if g > 210.0), len(rv)))
    vox = lambda x: " / ".join("%.1f" % (x / (side / n)) for n in Ns)  # noqa: E731
    print("distances in world units, then in voxels at N = %s\n" % "/".join(map(str, Ns)))
    for s in a.points:
        p = np.array([float(x) for x in s.split(",")])
        d = cage_distance(p[None, :], V, T)[0]
        ed = sorted((segment_distance(p[None, :], V[e[0]], V[e[1]])[0], ang, e) for e, ang in reentrant)
        chord = min(ray_exit(p, u, V, T) + ray_exit(p, -u, V, T) for u in dirs)
        vd = sorted((np.linalg.norm(V[v] - p), v) for v in rv)
        print("point %s: %.3f from the surface (%s voxels, %.1f%% of the diagonal), thickness %.3f (%s voxels)" % (
            s, d, vox(d), 100 * d / diag, chord, vox(chord)))
        for dist, ang, e in ed[:a.edges]:
            print("  re-entrant edge %s, %.0f deg: %.3f (%s voxels)" % (e, ang, dist, vox(dist)))
        if vd:
            print("  nearest re-entrant vertex %d (solid angle %.2f pi): %.3f (%s voxels)" % (
                vd[0][1], omega[vd[0][1]] / np.pi, vd[0][0], vox(vd[0][0])))


if __name__ == "__main__":
    main()
