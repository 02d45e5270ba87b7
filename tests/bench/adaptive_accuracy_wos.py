#!/usr/bin/python3
"""Bakes of any cage against walk on spheres at a few points (docs/harmonic.md "Adaptive bake:
accuracy and defaults"), with unknowns, wall and CPU seconds and peak RSS.

    /usr/bin/python3 tests/bench/adaptive_accuracy_wos.py CAGE --points X,Y,Z [X,Y,Z ...]
        [--walks 1000000] [--resolutions 128,192,256] [--variant NAME=ARGS ...] [--out DIR] [--build build]

Reference: build/bin/cagebake_wos (tests/bench/harmonic_wos.cpp: no grid, no solve) with
--walks walks per point; its standard error per weight is printed and the error of a bake is
max over points and vertices of |w - w_wos|, so a figure below ~3 standard errors is noise.
The Ogre's default points are the three worst points of docs/bake.md "Accuracy" (each a few
voxels from a re-entrant crease, >= 2% of the diagonal from the surface). Cached in DIR.
"""
import argparse
import hashlib
import json
import os
import subprocess
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, HERE)
from adaptive_accuracy import read_bind_csv, run_timed  # noqa: E402

OGRE_POINTS = ["1.118,25.180,1.514", "-5.725,21.076,-2.860", "1.427,26.148,-1.409"]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("cage")
    ap.add_argument("--points", nargs="+", default=OGRE_POINTS)
    ap.add_argument("--walks", default="1000000")
    ap.add_argument("--resolutions", default="128,192,256")
    ap.add_argument("--variant", action="append", default=[])
    ap.add_argument("--out", default="/tmp/cagebake_adaptive_wos")
    ap.add_argument("--build", default=os.path.join(ROOT, "build"))
    ap.add_argument("--threads", default="2")
    a = ap.parse_args()
    variants = [v.split("=", 1) for v in a.variant] or [["uniform", "--levels 1"], ["adaptive", "--levels 4"]]
    exe = os.path.join(a.build, "bin", "cagebake")
    os.makedirs(a.out, exist_ok=True)
    stem = os.path.splitext(os.path.basename(a.cage))[0]
    P = np.array([[float(c) for c in p.split(",")] for p in a.points])
    xyz = os.path.join(a.out, stem + "_wos_points.xyz")
    np.savetxt(xyz, P, fmt="%.17g")
    key = hashlib.sha1(" ".join(a.points).encode()).hexdigest()[:8]
    wos = os.path.join(a.out, "%s_wos_%s_%s.json" % (stem, a.walks, key))
    if not os.path.exists(wos):
        wall, cpu, peak = run_timed([os.path.join(a.build, "bin", "cagebake_wos"), a.cage] + a.points + ["--walks", a.walks],
                                    wos, wos + ".log")
        print("# walk on spheres: %d points, %s walks: %.1f s wall, %.1f s CPU" % (len(P), a.walks, wall, cpu))
    ref = json.load(open(wos))["points"]
    R = np.array([p["w"] for p in ref])
    se = max(max(p["stderr"]) for p in ref)
    V = R.shape[1]
    print("\n## %s: %d points, walk on spheres %s walks, max standard error %.1e\n" % (stem, len(P), a.walks, se))
    print("| variant | N | unknowns | max err (per point) | wall s | CPU s | peak MiB | file |")
    print("|---|---|---|---|---|---|---|---|")
    for vname, vargs in variants:
        for n in [int(x) for x in a.resolutions.split(",")]:
            tag = os.path.join(a.out, "%s_%s_%d" % (stem, vname, n))
            if not os.path.exists(tag + ".csv"):
                wall, cpu, peak = run_timed([exe, "bake", a.cage, "-o", tag + ".vdb", "--resolution", str(n), "--json", "--quiet",
                                             "--threads", a.threads] + vargs.split(), tag + ".bake.json", tag + ".bake.log")
                subprocess.run([exe, "bind", tag + ".vdb", xyz, "-o", tag + ".csv", "--quiet"], check=True)
                info = subprocess.run([exe, "info", tag + ".vdb", "--json"], capture_output=True, text=True).stdout
                os.remove(tag + ".vdb")
                json.dump({"wall": wall, "cpu": cpu, "peak_mib": peak, "info": info}, open(tag + ".time.json", "w"))
            t = json.load(open(tag + ".time.json"))
            js = json.load(open(tag + ".bake.json"))
            sv = js["solver"]
            unk = sv["voxels"]["unknowns"] + sv.get("refined", {}).get("unknowns", 0)
            version = "v2" if "adaptive" in sv else "v1"
            e = np.max(np.abs(read_bind_csv(tag + ".csv", V) - R), axis=1)
            print("| %s | %d | %d | %.2e (%s) | %.1f | %.1f | %.0f | %s |" % (
                vname, n, unk, e.max(), ", ".join("%.1e" % x for x in e), t["wall"], t["cpu"], t["peak_mib"], version),
                flush=True)


if __name__ == "__main__":
    main()
