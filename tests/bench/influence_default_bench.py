#!/usr/bin/env python3
"""Which K weights by default: bind's choices scored on each qmvc model's posed cage (docs/export.md).

For each ../shared/data/qmvc model: its cage baked at 128 (kept in OUT), the model bound with
every weight, and with `bind --max-influences K --influence-choice fit|largest|auto` for
K = 4, 8, 16; each deformed by <name>_Cage_Deformed.obj (not seen by any choice) against the
full bind: max and RMS distance x the rest cage's diagonal. Also three per-vertex rules tried
and rejected (numpy, from the fit and top-K rows): the smaller error at export's test pose
(truncation_cost.h), the smaller |w - a|_1 and the smaller |w - a|_2 (a the full row).

  tests/bench/influence_default_bench.py [--cagebake build/bin/cagebake] [--out /tmp/cagebake_influence_default]
Needs /usr/bin/python3 with numpy and the built cagebake module (build/python) for reading weights.
"""
import argparse
import os
import subprocess
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))
QMVC = os.path.normpath(os.path.join(ROOT, "..", "shared", "data", "qmvc"))
MODELS = ["Ogre", "ManHead", "SpikyBox", "WireSphere"]


def run(cagebake, *args):
    r = subprocess.run([cagebake, *args], capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit(f"cagebake {' '.join(args)}: exit {r.returncode}: {r.stderr}")


def read_vertices(path):
    return np.array([[float(x) for x in line.split()[1:4]] for line in open(path) if line.startswith("v ")])


def test_displacement(rest, triangles):
    """export's test pose minus the rest cage (truncationTestPose)."""
    used = np.unique(triangles)
    lo = rest[used].min(axis=0)
    L = float(np.linalg.norm(rest[used].max(axis=0) - lo))
    u = (rest - lo) / L
    return 0.05 * L * np.stack([np.sin(2 * np.pi * u[:, 1]), np.sin(2 * np.pi * u[:, 2]), np.sin(2 * np.pi * u[:, 0])], axis=1), L


def pick(rule_fit, rule_top, fit, top):
    return np.where((rule_fit <= rule_top)[:, None], fit, top)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--cagebake", default=os.path.join(ROOT, "build", "bin", "cagebake"))
    ap.add_argument("--out", default="/tmp/cagebake_influence_default")
    a = ap.parse_args()
    sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(a.cagebake))), "python"))
    import cagebake
    os.makedirs(a.out, exist_ok=True)
    names = ["fit", "largest", "auto", "test-pose", "l1", "l2"]
    print(f"{'model':<11} {'V':>4} {'K':>3} " + " ".join(f"{n + ' max/rms':>21}" for n in names))
    for name in MODELS:
        bake, model = os.path.join(a.out, f"{name}128.vdb"), os.path.join(QMVC, f"{name}.obj")
        if not os.path.isfile(bake):
            run(a.cagebake, "bake", os.path.join(QMVC, f"{name}_Cage.obj"), "-o", bake, "--resolution", "128", "--quiet")
        full_path = os.path.join(a.out, f"{name}.cbw")
        run(a.cagebake, "bind", bake, model, "-o", full_path, "--quiet")
        full = cagebake.read_weights(full_path)
        W = full.dense()
        rest = full.cage_vertices
        dt, L = test_displacement(rest, full.cage_triangles)
        d = read_vertices(os.path.join(QMVC, f"{name}_Cage_Deformed.obj")) - rest
        for k in (4, 8, 16):
            rows = {}
            for choice in ("fit", "largest", "auto"):
                path = os.path.join(a.out, f"{name}_{choice}{k}.cbw")
                run(a.cagebake, "bind", bake, model, "-o", path, "--max-influences", str(k), "--influence-choice", choice, "--quiet")
                rows[choice] = cagebake.read_weights(path).dense()
            fit, top = rows["fit"], rows["largest"]
            rows["test-pose"] = pick(np.linalg.norm((fit - W) @ dt, axis=1), np.linalg.norm((top - W) @ dt, axis=1), fit, top)
            rows["l1"] = pick(np.abs(fit - W).sum(axis=1), np.abs(top - W).sum(axis=1), fit, top)
            rows["l2"] = pick(np.linalg.norm(fit - W, axis=1), np.linalg.norm(top - W, axis=1), fit, top)
            cells = []
            for n in names:
                e = np.linalg.norm((rows[n] - W) @ d, axis=1) / L
                cells.append(f"{e.max():.3e}/{np.sqrt(np.mean(e ** 2)):.3e}")
            print(f"{name:<11} {len(rest):>4} {k:>3} " + " ".join(f"{c:>21}" for c in cells), flush=True)


if __name__ == "__main__":
    main()
