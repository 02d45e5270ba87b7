#!/usr/bin/env python3
"""Adaptive bake (--levels L) against uniform bakes of the unit cube: max |w| difference at
quasi-random interior points, bound with `cagebake bind` (CSV), split by distance to the surface.
A finer uniform bake (2N) stands in for the exact weights, so the adaptive bake's extra error is
compared with the uniform bake's own discretisation error at N (docs/harmonic.md "Adaptive bake").
Usage: tests/bench/adaptive_vs_uniform.py BUILD_DIR OUT_DIR [N] [LEVELS]"""
import csv, math, os, subprocess, sys

build, out = sys.argv[1], sys.argv[2]
n = int(sys.argv[3]) if len(sys.argv) > 3 else 40
levels = sys.argv[4] if len(sys.argv) > 4 else "3"
exe = os.path.join(build, "bin", "cagebake")
os.makedirs(out, exist_ok=True)
cube = os.path.join(out, "cube.obj")
with open(cube, "w") as f:
    for v in [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0), (0, 0, 1), (1, 0, 1), (1, 1, 1), (0, 1, 1)]:
        f.write("v %d %d %d\n" % v)
    for t in [(0, 2, 1), (0, 3, 2), (4, 5, 6), (4, 6, 7), (0, 1, 5), (0, 5, 4), (1, 2, 6), (1, 6, 5), (2, 3, 7), (2, 7, 6), (3, 0, 4), (3, 4, 7)]:
        f.write("f %d %d %d\n" % tuple(i + 1 for i in t))
lo = 0.0125
pts = []
for i in range(2000):
    t = [math.fmod(0.5 + i * a, 1.0) for a in (0.6180339887, 0.4142135623, 0.7320508075)]
    pts.append([lo + x * (1 - 2 * lo) for x in t])
model = os.path.join(out, "points.xyz")
with open(model, "w") as f:
    f.writelines("%.17g %.17g %.17g\n" % tuple(p) for p in pts)

def weights(tag, args):
    vdb, w = os.path.join(out, tag + ".vdb"), os.path.join(out, tag + ".csv")
    subprocess.run([exe, "bake", cube, "-o", vdb, "--quiet"] + args, check=True)
    subprocess.run([exe, "bind", vdb, model, "-o", w, "--quiet"], check=True)
    rows = [r for r in csv.reader(open(w)) if r and not r[0].startswith("#")]
    if not rows[0][0].replace(".", "").replace("-", "").replace("e", "").isdigit():
        rows = rows[1:]
    return [[float(x) for x in r[-8:]] for r in rows]

ua = weights("uniform_%d" % n, ["--resolution", str(n)])
ad = weights("adaptive_%d_L%s" % (n, levels), ["--resolution", str(n), "--levels", levels])
ref = weights("uniform_%d" % (2 * n), ["--resolution", str(2 * n)])
for name, lo_d, hi_d in [("all", 0, 1), ("< 0.1 from the surface", 0, 0.1), (">= 0.1", 0.1, 1)]:
    sel = [i for i, p in enumerate(pts) if lo_d <= min(min(p), 1 - max(p)) < hi_d]
    d = lambda a, b: max(abs(a[i][v] - b[i][v]) for i in sel for v in range(8))
    print("N %d, %s levels, %s (%d points): |adaptive - uniform| %.3g, |uniform - uniform(2N)| %.3g, |adaptive - uniform(2N)| %.3g"
          % (n, levels, name, len(sel), d(ad, ua), d(ua, ref), d(ad, ref)))
