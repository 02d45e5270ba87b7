#!/usr/bin/python3
"""Max weight error of uniform and adaptive bakes against an independent FEM reference, with
unknowns, wall and CPU seconds and peak RSS (docs/harmonic.md "Adaptive bake: accuracy and
defaults").

    /usr/bin/python3 tests/bench/adaptive_accuracy.py [--build build] [--out DIR]
        [--cages l_prism,u_prism] [--resolutions 64,96,128,192,256] [--points 2000]
        [--variant NAME=ARGS ...] [--fem-h 0.02,0.01] [--threads 2]

Cages: the nightly L prism (profile (0,0) (2,0) (2,1) (1,1) (1,2) (0,2), 0.8 thick) and U prism
(limbs 0.05 apart, 1.0 thick), tests/nightly/synthetic_cages.py. Points: --points seeded
random points inside the cage at least 2% of the bounding-box diagonal from its surface (exact
point-triangle distances). Reference: build/bin/cagebake_prism_fem (tests/bench/
prism_fem_reference.cpp: Q1 FEM on a face-fitted tensor mesh graded toward the re-entrant
corners, nothing in common with the bake's discretisation) at each --fem-h; the finest is the
reference and its error bar is |w(h) - w(h')| / ((h'/h)^2 - 1) for the last two (second order,
measured ~4x per halving),
max over points and vertices. Each variant is `cagebake bake` arguments (default: uniform =
"--levels 1", adaptive = "--levels 4"); each bake is bound at the points with `cagebake bind`
(CSV) and compared: max / p99 / median over points of max_i |w_i - w_i^ref|.
Bakes, binds and references are cached in DIR (delete a file to redo it). Prints a markdown
table per cage and writes DIR/results.json. A measurement (minutes), not a test.
"""
import argparse
import csv
import json
import os
import resource
import subprocess
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, os.path.join(ROOT, "tests", "nightly"))
from synthetic_cages import extrude, winding, write_obj  # noqa: E402

CAGES = {
    "l_prism": ([(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)], 0.8),
    "u_prism": ([(0, 0), (2.05, 0), (2.05, 2), (1.05, 2), (1.05, 0.5), (1.0, 0.5), (1.0, 2), (0, 2)], 1.0),
}


def segment_distance(P, a, b):
    ab = b - a
    t = np.clip((P - a) @ ab / max(ab @ ab, 1e-300), 0.0, 1.0)
    return np.linalg.norm(P - (a + t[:, None] * ab), axis=1)


def triangle_distance(P, a, b, c):
    n = np.cross(b - a, c - a)
    n = n / np.linalg.norm(n)
    d = np.minimum(segment_distance(P, a, b), np.minimum(segment_distance(P, b, c), segment_distance(P, c, a)))
    h = (P - a) @ n
    Q = P - h[:, None] * n
    inside = np.ones(len(P), dtype=bool)
    for u, v in ((a, b), (b, c), (c, a)):
        inside &= (np.cross(v - u, Q - u) @ n) >= 0.0
    return np.where(inside, np.abs(h), d)


def make_points(V, F, count, seed, distance=0.02):
    Vn = np.array(V, dtype=float)
    lo, hi = Vn.min(0), Vn.max(0)
    diag = float(np.linalg.norm(hi - lo))
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < count:
        P = lo + (hi - lo) * rng.random((4 * count, 3))
        d = np.full(len(P), np.inf)
        for t in F:
            d = np.minimum(d, triangle_distance(P, Vn[t[0]], Vn[t[1]], Vn[t[2]]))
        P = P[d >= distance * diag]
        out.extend(p for p in P if winding(V, F, tuple(p)) > 0.5)
    return np.array(out[:count]), diag


def run_timed(cmd, out, log):
    """Runs cmd (stdout to out, stderr to log); returns (wall s, CPU s, peak RSS MiB) of the child."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.time()
    with open(out, "w") as f, open(log, "w") as g:
        subprocess.run(["/usr/bin/time", "-f", "peak_kb %M"] + cmd, check=True, stdout=f, stderr=g)
    wall = time.time() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    peak = 0.0
    for line in open(log):
        if line.startswith("peak_kb"):
            peak = float(line.split()[1]) / 1024.0
    return wall, cpu, peak


def read_bind_csv(path, V):
    rows = [r for r in csv.reader(open(path)) if r and not r[0].startswith("#")]
    try:
        float(rows[0][0])
    except ValueError:
        rows = rows[1:]
    return np.array([[float(x) for x in r[-V:]] for r in rows])


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--build", default=os.path.join(ROOT, "build"))
    ap.add_argument("--out", default="/tmp/cagebake_adaptive_accuracy")
    ap.add_argument("--cages", default="l_prism,u_prism")
    ap.add_argument("--resolutions", default="64,96,128,192,256")
    ap.add_argument("--points", type=int, default=2000)
    ap.add_argument("--seed", type=int, default=15)
    ap.add_argument("--variant", action="append", default=[], help="NAME=bake args, e.g. 'a4w2=--levels 4 --level-width 2'")
    ap.add_argument("--fem-h", default="0.02,0.01")
    ap.add_argument("--threads", default="2")
    a = ap.parse_args()
    variants = [v.split("=", 1) for v in a.variant] or [["uniform", "--levels 1"], ["adaptive", "--levels 4"]]
    exe = os.path.join(a.build, "bin", "cagebake")
    fem = os.path.join(a.build, "bin", "cagebake_prism_fem")
    os.makedirs(a.out, exist_ok=True)
    resultsPath = os.path.join(a.out, "results.json")
    results = json.load(open(resultsPath)) if os.path.exists(resultsPath) else {}
    for name in a.cages.split(","):
        poly, thick = CAGES[name]
        V, F = extrude(poly, thick)
        cage = os.path.join(a.out, name + ".obj")
        write_obj(cage, V, F)
        xyz = os.path.join(a.out, "%s_points%d.xyz" % (name, a.points))
        if not os.path.exists(xyz):
            P, diag = make_points(V, F, a.points, a.seed)
            np.savetxt(xyz, P, fmt="%.17g")
        P = np.loadtxt(xyz)
        refs = []
        for h in a.fem_h.split(","):
            path = os.path.join(a.out, "%s_fem_%s_%d.json" % (name, h, a.points))
            if not os.path.exists(path):
                wall, cpu, peak = run_timed([fem, cage, xyz, "--h", h], path, path + ".log")
                print("# FEM %s h %s: %.1f s wall, %.1f s CPU, %.0f MiB" % (name, h, wall, cpu, peak), flush=True)
            refs.append(np.array(json.load(open(path))["w"]))
        ref = refs[-1]
        hs = [float(h) for h in a.fem_h.split(",")]
        # second order: w(h2) - w = (w(h1) - w(h2)) / ((h1 / h2)^2 - 1)
        bar = float(np.max(np.abs(refs[-1] - refs[-2]))) / ((hs[-2] / hs[-1]) ** 2 - 1) if len(refs) > 1 else float("nan")
        lin = float(np.max(np.abs(ref @ np.array(V, dtype=float) - P)))
        print("\n## %s: %d points, FEM h %s, reference error bar %.1e (|w(h) - w(h')| / ((h'/h)^2 - 1)), linear precision %.1e\n"
              % (name, len(P), a.fem_h.split(",")[-1], bar, lin))
        print("| variant | N | unknowns | max err | p99 | median | wall s | CPU s | peak MiB |")
        print("|---|---|---|---|---|---|---|---|---|")
        for vname, vargs in variants:
            for n in [int(x) for x in a.resolutions.split(",")]:
                key = "%s/%s/%d" % (name, vname, n)
                tag = os.path.join(a.out, "%s_%s_%d" % (name, vname, n))
                if key not in results or not os.path.exists(tag + ".csv"):
                    wall, cpu, peak = run_timed([exe, "bake", cage, "-o", tag + ".vdb", "--resolution", str(n), "--json",
                                                 "--quiet", "--threads", a.threads] + vargs.split(), tag + ".bake.json",
                                                 tag + ".bake.log")
                    js = json.load(open(tag + ".bake.json"))
                    subprocess.run([exe, "bind", tag + ".vdb", xyz, "-o", tag + ".csv", "--quiet"], check=True)
                    os.remove(tag + ".vdb")
                    sv = js["solver"]
                    sv.pop("residual_per_vertex", None), sv.pop("iterations_per_vertex", None)
                    results[key] = {"wall": wall, "cpu": cpu, "peak_mib": peak, "args": vargs, "solver": sv}
                    json.dump(results, open(resultsPath, "w"), indent=1)
                W = read_bind_csv(tag + ".csv", len(V))
                e = np.max(np.abs(W - ref), axis=1)
                r = results[key]
                r.update({"max": float(e.max()), "p99": float(np.quantile(e, 0.99)), "median": float(np.median(e)),
                          "worst_point": P[int(np.argmax(e))].tolist(), "reference_bar": bar})
                json.dump(results, open(resultsPath, "w"), indent=1)
                sv = r["solver"]
                unk = sv["voxels"]["unknowns"] + sv.get("refined", {}).get("unknowns", 0)  # + the 2x patch's
                print("| %s | %d | %s | %.2e | %.2e | %.2e | %.1f | %.1f | %.0f |" % (
                    vname, n, unk, r["max"], r["p99"], r["median"], r["wall"], r["cpu"], r["peak_mib"]), flush=True)


if __name__ == "__main__":
    main()
