#!/usr/bin/env python3
"""Is the hat error of a thin part the method's or the function's? (docs/runtime.md "Near the surface")

    python3 tests/bench/surface_thin_reference.py BUILD_DIR [BAKE.vdb] [--walks N]

Across the middle tooth of comb_thin (tests/bench/surface_cages, 0.012 thick, 0.8 long, 0.4
deep), at depths f x t from one side wall (the tooth's centre, far from its ends), compares
  - the thin-slab term (d / t) |h(q) - h(p)|: what weights linear across the part deviate by
    from the wall's hats h(p) (q: the point across on the other wall),
  - bind's weights from a bake (default: comb_thin at 128, made with BUILD_DIR/bin/cagebake
    under BUILD_DIR/bench-bakes when missing),
  - walk on spheres (BUILD_DIR/bin/cagebake_wos): an estimate of the true harmonic coordinates
    with no grid in common with the bake, with its standard error,
as max_i |w_i - h_i(p)| for each. Prints a markdown table."""
import csv
import json
import math
import os
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import make_surface_cages as cages  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))


def read_obj(path):
    v, f = [], []
    for line in open(path):
        s = line.split()
        if s and s[0] == "v":
            v.append(tuple(map(float, s[1:4])))
        elif s and s[0] == "f":
            f.append(tuple(int(x.split("/")[0]) - 1 for x in s[1:4]))
    return v, f


def sub(a, b):
    return tuple(a[i] - b[i] for i in range(3))


def dot(a, b):
    return sum(a[i] * b[i] for i in range(3))


def cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def hats_at(v, f, p, n):
    """Hat values of the cage at the surface point p (the triangle p lies on, whose normal is +-n)."""
    best = None
    for t in f:
        a, b, c = (v[i] for i in t)
        e1, e2 = sub(b, a), sub(c, a)
        nn = cross(e1, e2)
        area2 = dot(nn, nn)
        if abs(dot(sub(p, a), nn)) > 1e-9 * math.sqrt(area2):
            continue
        w = sub(p, a)
        u = dot(cross(w, e2), nn) / area2
        s = dot(cross(e1, w), nn) / area2
        if u >= -1e-9 and s >= -1e-9 and u + s <= 1 + 1e-9:
            best = {t[0]: 1 - u - s, t[1]: u, t[2]: s}
            break
    if best is None:
        raise RuntimeError("no triangle at %s" % (p,))
    h = [0.0] * len(v)
    for i, x in best.items():
        h[i] += x
    return h


def main():
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    walks = 20000
    if "--walks" in sys.argv:
        walks = int(sys.argv[sys.argv.index("--walks") + 1])
        args = [a for a in args if a != str(walks)]
    build = args[0] if args else "build"
    cage = os.path.join(HERE, "surface_cages", "comb_thin.obj")
    bake = args[1] if len(args) > 1 else os.path.join(build, "bench-bakes", "comb_thin-128.vdb")
    if not os.path.exists(bake):
        os.makedirs(os.path.dirname(bake), exist_ok=True)
        subprocess.check_call([os.path.join(build, "bin", "cagebake"), "bake", cage, "-o", bake, "--resolution", "128", "--quiet"])
    v, f = read_obj(cage)
    # The middle tooth (the third), in the generator's frame, then moved as the generator does.
    xs = [0.0]
    for _ in range(5):
        xs += [xs[-1] + 0.2, xs[-1] + 0.212]
    left, right = xs[5], xs[6]  # third tooth: x in [xs[5], xs[6]]
    t = right - left
    frame = [(left, 0.7, 0.2), (right, 0.7, 0.2), (left + 1.0, 0.7, 0.2)]
    p, q, ahead = cages.moved(frame, (0.1, 0.2, 0.15), (0.0, 0.0, 0.0))
    n = tuple(c / t for c in sub(q, p))
    hp, hq = hats_at(v, f, p, n), hats_at(v, f, q, n)
    fractions = [0.02, 0.05, 0.1, 0.25, 0.5]
    points = [tuple(p[i] + fr * t * n[i] for i in range(3)) for fr in fractions]
    with tempfile.TemporaryDirectory() as tmp:
        pts = os.path.join(tmp, "points.obj")
        with open(pts, "w") as out:
            for x in points:
                out.write("v %.17g %.17g %.17g\n" % x)
        weights = os.path.join(tmp, "w.csv")
        subprocess.check_call([os.path.join(build, "bin", "cagebake"), "bind", bake, pts, "-o", weights, "--quiet"])
        rows = list(csv.reader(open(weights)))
        header = rows[0]
        cols = [k for k, name in enumerate(header) if name.startswith("w")]
        bound = [[float(r[k]) for k in cols] for r in rows[1:]]
        wos = json.loads(subprocess.check_output(
            [os.path.join(build, "bin", "cagebake_wos"), cage] + ["%.17g,%.17g,%.17g" % x for x in points] +
            ["--walks", str(walks)], stderr=subprocess.DEVNULL))
    print("| depth / thickness | thin-slab term (d/t) max\\|h(q) - h(p)\\| | bind max\\|w - h(p)\\| | walk on spheres "
          "max\\|w - h(p)\\| (± 2 standard errors) | bind − walk on spheres, max over vertices |")
    print("| ---: | ---: | ---: | ---: | ---: |")
    for k, fr in enumerate(fractions):
        slab = max(fr * abs(hq[i] - hp[i]) for i in range(len(v)))
        b = max(abs(bound[k][i] - hp[i]) for i in range(len(v)))
        w = wos["points"][k]["w"]
        e = wos["points"][k]["stderr"]
        i_max = max(range(len(v)), key=lambda i: abs(w[i] - hp[i]))
        ws = abs(w[i_max] - hp[i_max])
        diff = max(abs(bound[k][i] - w[i]) for i in range(len(v)))
        print("| %.2f | %.3e | %.3e | %.3e ± %.1e | %.1e |" % (fr, slab, b, ws, 2 * e[i_max], diff))
    print("\nbake %s, %d walks per point, tooth %.3f thick" % (bake, walks, t))


if __name__ == "__main__":
    main()
