#!/usr/bin/python3
"""How much a bake's max error near a re-entrant edge depends on where the cage falls in the grid
(docs/harmonic.md "U prism: why the error is not monotone in N"). The bake grid is centred on
the cage's bounding box, so translating the cage moves the grid with it; what moves the slot
against the samples is N itself. Resolutions a few apart (120, 124, 128, ...) have nearly the
same voxel but different placements of the re-entrant corners between samples: if the max error
swings among them, placement decides it, not resolution.

    /usr/bin/python3 tests/bench/placement_sensitivity.py [--cage u_prism] [--resolutions 120,124,128,132]
        [--variant NAME=ARGS ...] [--out DIR] [--build build]

DIR must hold adaptive_accuracy.py's points and FEM reference for the cage (run it once with the
same --out, --points and --fem-h; its cached files are reused). Per variant and N it prints max /
p99 over points of max_i |w_i - w_i^ref|, the worst point and vertex, and where the profile's
interior corner coordinates fall between samples (fraction of a voxel, makeBakeDomain's grid).
A measurement (minutes), not a test.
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
from adaptive_accuracy import CAGES, read_bind_csv, run_timed  # noqa: E402
from synthetic_cages import extrude, write_obj  # noqa: E402


def lattice_fraction(coordinate, V, n, axis, margin=2):
    """Where `coordinate` falls between samples of the bake grid along `axis` (makeBakeDomain:
    voxel = longest side / n, samples centred on the bounding box), as a fraction in [0, 1)."""
    lo, hi = V.min(0), V.max(0)
    h = float((hi - lo).max()) / n
    covered = max(1, int(np.ceil((hi[axis] - lo[axis]) / h - 1e-9)))
    origin = 0.5 * (lo[axis] + hi[axis]) - 0.5 * (covered + 2 * margin - 1) * h
    g = (coordinate - origin) / h
    return g - np.floor(g)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--cage", default="u_prism")
    ap.add_argument("--resolutions", default="96,128")
    ap.add_argument("--points", type=int, default=2000)
    ap.add_argument("--fem-h", default="0.01")
    ap.add_argument("--variant", action="append", default=[])
    ap.add_argument("--out", default="/tmp/cagebake_adaptive_accuracy")
    ap.add_argument("--build", default=os.path.join(ROOT, "build"))
    ap.add_argument("--threads", default="2")
    a = ap.parse_args()
    variants = [v.split("=", 1) for v in a.variant] or [["uniform", "--levels 1"]]
    exe = os.path.join(a.build, "bin", "cagebake")
    poly, thick = CAGES[a.cage]
    V, F = extrude(poly, thick)
    V = np.array(V, dtype=float)
    P = np.loadtxt(os.path.join(a.out, "%s_points%d.xyz" % (a.cage, a.points)))
    ref = np.array(json.load(open(os.path.join(a.out, "%s_fem_%s_%d.json" % (a.cage, a.fem_h, a.points))))["w"])
    side = float((V.max(0) - V.min(0)).max())
    # The profile's interior corner coordinates (the U prism's slot walls and bottom).
    xs = sorted({x for x, _ in poly if 0 < x < max(p[0] for p in poly)})
    ys = sorted({y for _, y in poly if 0 < y < max(p[1] for p in poly)})
    print("| variant | N | voxel | max err | p99 | worst point (unshifted) | vertex | corner x fractions | corner y fractions | CPU s |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for vname, vargs in variants:
        for n in [int(x) for x in a.resolutions.split(",")]:
            tag = os.path.join(a.out, "%s_place_%s_%d" % (a.cage, vname, n))
            cage, xyz = os.path.join(a.out, a.cage + ".obj"), os.path.join(a.out, "%s_points%d.xyz" % (a.cage, a.points))
            if not os.path.exists(tag + ".csv"):
                write_obj(cage, [tuple(v) for v in V], F)
                wall, cpu, _ = run_timed([exe, "bake", cage, "-o", tag + ".vdb", "--resolution", str(n), "--json",
                                          "--quiet", "--threads", a.threads] + vargs.split(), tag + ".bake.json", tag + ".bake.log")
                subprocess.run([exe, "bind", tag + ".vdb", xyz, "-o", tag + ".csv", "--quiet"], check=True)
                os.remove(tag + ".vdb")
                json.dump({"cpu": cpu, "wall": wall}, open(tag + ".time.json", "w"))
            cpu = json.load(open(tag + ".time.json"))["cpu"]
            E = np.abs(read_bind_csv(tag + ".csv", len(V)) - ref)
            e = E.max(axis=1)
            k = int(np.argmax(e))
            fx = ", ".join("%.2f" % lattice_fraction(x, V, n, 0) for x in xs)
            fy = ", ".join("%.2f" % lattice_fraction(y, V, n, 1) for y in ys)
            print("| %s | %d | %.4f | %.2e | %.2e | (%.3f, %.3f, %.3f) | %d | %s | %s | %.1f |" % (
                vname, n, side / n, e.max(), np.quantile(e, 0.99), *P[k], int(np.argmax(E[k])), fx, fy, cpu), flush=True)


if __name__ == "__main__":
    main()
