#!/usr/bin/python3
"""CTest `adaptive_reentrant_patch` (docs/harmonic.md "Adaptive bake: the re-entrant patch"):
the adaptive bake's 2x patch at a re-entrant edge, on the nightly L prism at N = 48, 4 levels.

    /usr/bin/python3 tests/bench/adaptive_patch_check.py BIN_DIR OUT_DIR

Asserts, against the independent FEM reference (build/bin/cagebake_prism_fem, h = 0.04; its
own error there is ~1e-4, docs/harmonic.md) at 18 points 2.4-3.4 voxels from the 270-degree edge:
- with the patch the max weight error is at most 0.4 x the error without it (measured 1.19e-3
  against 5.25e-3, 0.23, the same with the FEM at h = 0.025: the FEM is not what limits it);
- at those points |sum w - 1| <= 1e-6 and |sum w v - x| <= 1e-5 x diagonal (bind's weights);
- `verify` passes on the patched bake (every stored sample of every level, interfaces);
- `--threads 1` and `--threads 2` write the same bytes.
Exit 77 (skip) without numpy.
"""
import filecmp
import json
import math
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(os.path.dirname(HERE), "nightly"))
try:
    import numpy as np
except ImportError:
    print("skipped: numpy is missing")
    sys.exit(77)
from synthetic_cages import extrude, write_obj  # noqa: E402

N = 48
RATIO = 0.4


def run(cmd):
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit("FAILED: %s exited %d: %s" % (" ".join(cmd), r.returncode, r.stderr.strip()))
    return r.stdout


def main():
    bindir, out = sys.argv[1], sys.argv[2]
    os.makedirs(out, exist_ok=True)
    exe, fem = os.path.join(bindir, "cagebake"), os.path.join(bindir, "cagebake_prism_fem")
    if not os.path.exists(fem):  # a build limited to some targets (CAGEBAKE_TARGETS)
        print("skipped: the FEM reference %s is not built" % fem)
        sys.exit(77)
    V, F = extrude([(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)], 0.8)
    cage = os.path.join(out, "l_prism.obj")
    write_obj(cage, V, F)
    # Points around the edge (1, 1, z) inside the 270-degree wedge, >= 2% of the diagonal from
    # every face: r = 0.1 and 0.14 (2.4 and 3.4 voxels at 48), three angles, three heights.
    P = np.array([(1 + r * math.cos(math.radians(t)), 1 + r * math.sin(math.radians(t)), z)
                  for r in (0.1, 0.14) for t in (180, 225, 270) for z in (0.25, 0.4, 0.55)])
    xyz = os.path.join(out, "points.xyz")
    np.savetxt(xyz, P, fmt="%.17g")
    ref = np.array(json.loads(run([fem, cage, xyz, "--h", "0.04"]))["w"])
    base = ["--resolution", str(N), "--levels", "4", "--uniform-coverage", "2", "--quiet"]
    errors = {}
    for tag, extra in (("patch", ["--threads", "2"]), ("plain", ["--no-reentrant-patch"])):
        vdb = os.path.join(out, tag + ".vdb")
        run([exe, "bake", cage, "-o", vdb] + base + extra)
        csv = os.path.join(out, tag + ".csv")
        run([exe, "bind", vdb, xyz, "-o", csv, "--quiet"])
        W = np.loadtxt(csv, delimiter=",", skiprows=1)
        errors[tag] = float(np.max(np.abs(W - ref)))
        if tag == "patch":
            diag = float(np.linalg.norm(np.max(V, axis=0) - np.min(V, axis=0)))
            unity = float(np.max(np.abs(W.sum(axis=1) - 1.0)))
            linear = float(np.max(np.linalg.norm(W @ np.array(V, dtype=float) - P, axis=1)))
            print("patch: max |sum w - 1| %.2e, linear %.2e x diagonal" % (unity, linear / diag))
            if unity > 1e-6 or linear > 1e-5 * diag:
                sys.exit("FAILED: the patched bake's weights miss the partition of unity or linear precision")
            run([exe, "verify", vdb, "--quiet"])
    print("max weight error vs FEM at %d points near the edge: patch %.2e, plain %.2e (ratio %.2f, bound %.2f)"
          % (len(P), errors["patch"], errors["plain"], errors["patch"] / errors["plain"], RATIO))
    if not errors["patch"] <= RATIO * errors["plain"]:
        sys.exit("FAILED: the patch does not reduce the error near the re-entrant edge enough")
    one = os.path.join(out, "patch_t1.vdb")
    run([exe, "bake", cage, "-o", one] + base + ["--threads", "1"])
    if not filecmp.cmp(one, os.path.join(out, "patch.vdb"), shallow=False):
        sys.exit("FAILED: --threads 1 and 2 wrote different files")
    print("ok")


if __name__ == "__main__":
    main()
