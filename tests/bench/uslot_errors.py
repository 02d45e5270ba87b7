#!/usr/bin/python3
"""Where the U (or L) prism's error lies, per cached bake of tests/bench/adaptive_accuracy.py
(docs/harmonic.md "U prism: the slot"): for each variant and N in DIR, the max weight error at the
points against the FEM at the finest --fem-h (what adaptive_accuracy.py judges) and against its
Richardson extrapolation w(h) + (w(h) - w(2h)) / 3 (second order; a reference whose own error is
below the h one's error bar), the worst point, its worst vertex, and the max error over the points
nearer than --near to the slot's bottom corner lines (x = 1.0 or 1.05, y = 0.5) and beyond it.

    /usr/bin/python3 tests/bench/uslot_errors.py --out DIR [--cage u_prism] [--near 0.15]
"""
import argparse
import json
import os
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(HERE)), "tests", "nightly"))
from adaptive_accuracy import CAGES, read_bind_csv  # noqa: E402
from synthetic_cages import extrude  # noqa: E402

CORNERS = {"u_prism": [(1.0, 0.5), (1.05, 0.5)], "l_prism": [(1.0, 1.0)]}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", required=True)
    ap.add_argument("--cage", default="u_prism")
    ap.add_argument("--points", type=int, default=2000)
    ap.add_argument("--near", type=float, default=0.15)
    a = ap.parse_args()
    V, _ = extrude(*CAGES[a.cage])
    P = np.loadtxt(os.path.join(a.out, "%s_points%d.xyz" % (a.cage, a.points)))
    w1 = np.array(json.load(open(os.path.join(a.out, "%s_fem_0.01_%d.json" % (a.cage, a.points))))["w"])
    w2 = np.array(json.load(open(os.path.join(a.out, "%s_fem_0.02_%d.json" % (a.cage, a.points))))["w"])
    rich = w1 + (w1 - w2) / 3.0
    c = np.array(CORNERS[a.cage], dtype=float)
    dist = np.min(np.linalg.norm(P[:, None, :2] - c[None], axis=2), axis=1)
    near = dist < a.near
    results = json.load(open(os.path.join(a.out, "results.json")))
    print("reference: %d points, %d within %.2f of the corner lines; |w(0.01) - rich| max %.1e" % (
        len(P), near.sum(), a.near, np.max(np.abs(w1 - rich))))
    print("| variant | N | max vs h 0.01 | max vs Richardson | near (< %.2f) | far | worst point | its corner distance | vertex |" % a.near)
    print("|---|---|---|---|---|---|---|---|---|")
    for key in sorted(results, key=lambda k: (k.split("/")[1], int(k.split("/")[2]))):
        cage, variant, n = key.split("/")
        if cage != a.cage:
            continue
        path = os.path.join(a.out, "%s_%s_%s.csv" % (cage, variant, n))
        if not os.path.exists(path):
            continue
        W = read_bind_csv(path, len(V))
        e1 = np.max(np.abs(W - w1), axis=1)
        er = np.abs(W - rich)
        e = np.max(er, axis=1)
        i = int(np.argmax(e))
        print("| %s | %s | %.2e | %.2e | %.2e | %.2e | (%.3f, %.3f, %.3f) | %.3f | %d |" % (
            variant, n, e1.max(), e.max(), e[near].max() if near.any() else float("nan"),
            e[~near].max(), P[i][0], P[i][1], P[i][2], dist[i], int(np.argmax(er[i]))))


if __name__ == "__main__":
    main()
