#!/usr/bin/python3
"""Splits an adaptive bake's error at its worst points into the stored nodes' error and the trilinear
sampling of the stored field (docs/harmonic.md "Adaptive bake: error at level interfaces").

    /usr/bin/python3 tests/bench/interface_error_split.py --out DIR [--cage l_prism]
        [--resolutions 128,256] [--variant NAME=ARGS] [--uniform ARGS] [--worst 60] [--fem-h 0.01]

DIR must hold adaptive_accuracy.py's points, FEM reference and the variant's bind CSVs (run it
first with the same --out and variant). For each N it takes the `--worst` points of the variant
(max over vertices of |w - w_ref|), bakes the variant and the uniform bake (`--uniform`, default
"--levels 1") again (cached), and binds both at the points and at the 8 corners of each point's
cell at levels 0, 1 and 2 of the bake's lattice (level l: spacing 2^l voxels, vertex-aligned).
Corners are nodes of the stored levels, so `bind` there returns node values. The FEM reference
(cagebake_prism_fem) is evaluated at all of them. Per point, in the worst vertex:
  level  the stored level that holds it: the largest l whose corners' trilinear interpolation
         reproduces bind at the point (the field is trilinear in a leaf cell; < 2e-6);
  e      bind - FEM at the point (the error adaptive_accuracy.py judges);
  interp trilinear interpolation of the FEM at the level's corners - FEM at the point: what
         storing the exact solution on that level's nodes would cost;
  nodal  trilinear interpolation of (bind - FEM) at the corners = e - interp: the stored
         nodes' own error, i.e. the discretisation's;
  uniform nodal  the same for the uniform bake at the same corners (its nodes are the same
         lattice points; its own level-0 error at the point is `e uniform`).
Prints a table of the worst points and per-N maxima. A measurement (minutes), not a test.
"""
import argparse
import json
import os
import subprocess
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, HERE)
sys.path.insert(0, os.path.join(ROOT, "tests", "nightly"))
from adaptive_accuracy import CAGES, read_bind_csv, run_timed, triangle_distance  # noqa: E402
from synthetic_cages import extrude  # noqa: E402

LEVELS = 3


def surface_distance(P, V, F):
    Vn = np.array(V, dtype=float)
    d = np.full(len(P), np.inf)
    for t in F:
        d = np.minimum(d, triangle_distance(P, Vn[t[0]], Vn[t[1]], Vn[t[2]]))
    return d


def corners(P, origin, h):
    """[point, level, corner] world positions of the level-l cells holding P, and the trilinear
    weights of P in them ([point, level, corner])."""
    g = (P - origin) / h
    C = np.zeros((len(P), LEVELS, 8, 3))
    T = np.zeros((len(P), LEVELS, 8))
    for lv in range(LEVELS):
        s = float(1 << lv)
        base = np.floor(g / s)
        f = g / s - base
        for c in range(8):
            o = np.array([c & 1, (c >> 1) & 1, (c >> 2) & 1], dtype=float)
            C[:, lv, c] = origin + h * s * (base + o)
            T[:, lv, c] = np.prod(np.where(o > 0, f, 1.0 - f), axis=1)
    return C, T


def bake_and_bind(exe, cage, tag, n, args, xyz, threads):
    if not os.path.exists(tag + ".vdb"):
        wall, cpu, peak = run_timed([exe, "bake", cage, "-o", tag + ".vdb", "--resolution", str(n), "--json", "--quiet",
                                     "--threads", threads] + args.split(), tag + ".bake.json", tag + ".bake.log")
        print("# bake %s: %.1f s wall, %.1f s CPU, %.0f MiB" % (os.path.basename(tag), wall, cpu, peak), flush=True)
    out = tag + "_split.csv"
    subprocess.run([exe, "bind", tag + ".vdb", xyz, "-o", out, "--quiet"], check=True)
    return out, json.load(open(tag + ".bake.json"))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--build", default=os.path.join(ROOT, "build"))
    ap.add_argument("--out", required=True)
    ap.add_argument("--cage", default="l_prism")
    ap.add_argument("--resolutions", default="128,256")
    ap.add_argument("--points", type=int, default=2000)
    ap.add_argument("--variant", default="patch=--levels 4 --uniform-coverage 2")
    ap.add_argument("--uniform", default="--levels 1")
    ap.add_argument("--worst", type=int, default=60)
    ap.add_argument("--show", type=int, default=8)
    ap.add_argument("--fem-h", default="0.01")
    ap.add_argument("--threads", default="2")
    ap.add_argument("--keep", action="store_true", help="keep the .vdb files")
    a = ap.parse_args()
    vname, vargs = a.variant.split("=", 1)
    exe = os.path.join(a.build, "bin", "cagebake")
    fem = os.path.join(a.build, "bin", "cagebake_prism_fem")
    poly, thick = CAGES[a.cage]
    V, F = extrude(poly, thick)
    Vn = np.array(V, dtype=float)
    diag = float(np.linalg.norm(Vn.max(0) - Vn.min(0)))
    cage = os.path.join(a.out, a.cage + ".obj")
    P = np.loadtxt(os.path.join(a.out, "%s_points%d.xyz" % (a.cage, a.points)))
    ref = np.array(json.load(open(os.path.join(a.out, "%s_fem_%s_%d.json" % (a.cage, a.fem_h, a.points))))["w"])
    summary = []
    plans = {}
    for n in [int(x) for x in a.resolutions.split(",")]:
        W = read_bind_csv(os.path.join(a.out, "%s_%s_%d.csv" % (a.cage, vname, n)), len(V))
        E = np.abs(W - ref)
        worst = np.argsort(-E.max(axis=1))[: a.worst]
        Q = P[worst]
        js = json.load(open(os.path.join(a.out, "%s_%s_%d.bake.json" % (a.cage, vname, n))))
        h, dims = js["voxel_size"], np.array(js["dims"])
        centre = 0.5 * (Vn.min(0) + Vn.max(0))
        origin = centre - 0.5 * (dims - 1) * h
        if "origin" in js["solver"].get("adaptive", {}):  # --align-edges shifts the grid
            origin = np.array(js["solver"]["adaptive"]["origin"], dtype=float)
        C, T = corners(Q, origin, h)
        # Corners too close to the cage for the FEM's 4x4x4 stencil (or outside) are dropped.
        flat = C.reshape(-1, 3)
        ok = surface_distance(flat, V, F) >= 3.0 * float(a.fem_h)
        allp = np.vstack([Q, flat])
        xyz = os.path.join(a.out, "%s_split_%s_%d.xyz" % (a.cage, vname, n))
        np.savetxt(xyz, allp, fmt="%.17g")
        keep = np.concatenate([np.ones(len(Q), bool), ok])
        plans[n] = (Q, h, T, allp, keep, xyz)
    # One FEM solve for every N's points (the solve, not the points, is its cost).
    tag = "_".join(str(n) for n in plans)
    femxyz = os.path.join(a.out, "%s_split_%s_%s.fem.xyz" % (a.cage, vname, tag))
    femout = os.path.join(a.out, "%s_split_%s_%s_fem_%s.json" % (a.cage, vname, tag, a.fem_h))
    if not os.path.exists(femout):
        np.savetxt(femxyz, np.vstack([p[3][p[4]] for p in plans.values()]), fmt="%.17g")
        wall, cpu, peak = run_timed([fem, cage, femxyz, "--h", a.fem_h], femout, femout + ".log")
        print("# FEM h %s: %.1f s wall, %.1f s CPU, %.0f MiB" % (a.fem_h, wall, cpu, peak), flush=True)
    Rall = np.array(json.load(open(femout))["w"])
    at = 0
    for n, (Q, h, T, allp, keep, xyz) in plans.items():
        R = np.full((len(allp), len(V)), np.nan)
        R[keep] = Rall[at:at + keep.sum()]
        at += keep.sum()
        tagA = os.path.join(a.out, "%s_%s_%d" % (a.cage, vname, n))
        tagU = os.path.join(a.out, "%s_split_uniform_%d" % (a.cage, n))
        csvA, _ = bake_and_bind(exe, cage, tagA, n, vargs, xyz, a.threads)
        csvU, _ = bake_and_bind(exe, cage, tagU, n, a.uniform, xyz, a.threads)
        BA, BU = read_bind_csv(csvA, len(V)), read_bind_csv(csvU, len(V))
        k = len(Q)
        shape = (k, LEVELS, 8, len(V))
        cA, cU, cR = BA[k:].reshape(shape), BU[k:].reshape(shape), R[k:].reshape(shape)
        pA, pU, pR = BA[:k], BU[:k], R[:k]
        dist = surface_distance(Q, V, F)
        rows = []
        for i in range(k):
            level = 0
            for lv in range(LEVELS):
                if np.max(np.abs(T[i, lv] @ cA[i, lv] - pA[i])) < 2e-6:
                    level = lv
            v = int(np.argmax(np.abs(pA[i] - pR[i])))
            e = pA[i, v] - pR[i, v]
            interp = T[i, level] @ cR[i, level, :, v] - pR[i, v]
            nodalU = T[i, level] @ (cU[i, level, :, v] - cR[i, level, :, v])
            eU = pU[i, v] - pR[i, v]
            interp0 = T[i, 0] @ cR[i, 0, :, v] - pR[i, v]
            rows.append((i, level, v, e, interp, e - interp, nodalU, eU, interp0, dist[i] / h))
        rows = np.array(rows)
        print("\n## %s %s N = %d (voxel %.4g, 2%% of the diagonal = %.1f voxels), the %d worst of %d points\n"
              % (a.cage, vname, n, h, 0.02 * diag / h, k, len(P)))
        print("| point | from surface (voxels) | level | vertex | e | interp (its level) | nodal | uniform nodal (same corners) "
              "| e uniform | interp level 0 |")
        print("|---|---|---|---|---|---|---|---|---|---|")
        for r in rows[: a.show]:
            i = int(r[0])
            print("| (%.3f, %.3f, %.3f) | %.1f | %d | %d | %.2e | %.2e | %.2e | %.2e | %.2e | %.2e |" % (
                *Q[i], r[9], int(r[1]), int(r[2]), r[3], r[4], r[5], r[6], r[7], r[8]))
        nan = np.isnan(rows).any(axis=1)
        good = rows[~nan]
        s = {"N": n, "max_e": float(np.abs(rows[:, 3]).max()), "max_interp": float(np.abs(good[:, 4]).max()),
             "max_nodal": float(np.abs(good[:, 5]).max()), "max_uniform_nodal": float(np.abs(good[:, 6]).max()),
             "max_e_uniform": float(np.abs(rows[:, 7]).max()), "max_interp0": float(np.abs(good[:, 8]).max()),
             "levels": {str(lv): int((rows[:, 1] == lv).sum()) for lv in range(LEVELS)}, "dropped": int(nan.sum())}
        summary.append(s)
        print("\nmax over the %d: e %.2e, interp %.2e, nodal %.2e, uniform nodal %.2e, e uniform %.2e, interp level 0 "
              "%.2e; points per level %s; %d without a FEM value at a corner" % (
                  k, s["max_e"], s["max_interp"], s["max_nodal"], s["max_uniform_nodal"], s["max_e_uniform"],
                  s["max_interp0"], s["levels"], s["dropped"]), flush=True)
        if not a.keep:
            for t in (tagA, tagU):
                if os.path.exists(t + ".vdb"):
                    os.remove(t + ".vdb")
    json.dump(summary, open(os.path.join(a.out, "split_%s_%s.json" % (a.cage, vname)), "w"), indent=1)


if __name__ == "__main__":
    main()
