#!/usr/bin/python3
"""Renders docs/images/handles_artefact.png (docs/handles.md): the deformation by interior
control handles of a harmonic bake is only continuous across a handle.

A box cage 2 x 2 x 1, baked at --resolution R (default 64) with a point handle at the centre of
the left half and a straight polyline in the right half; both handles are moved up by 0.15 with
the cage at rest. Left: a grid of model points in the slice z = 0.5, deformed. Right: the
displacement along the line y = 1, z = 0.5 through the point handle, which peaks in a cusp
(a kink, not a smooth maximum) at the handle, and along the line across the polyline.

    /usr/bin/python3 scripts/render_handles_figure.py build/bin/cagebake docs/images [R]

Needs numpy and matplotlib (python3-matplotlib, scripts/setup.sh). Takes ~10 s at 64.
"""

import json
import os
import subprocess
import sys
import tempfile

import numpy as np
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests", "nightly"))
from synthetic_cages import box_obj  # noqa: E402

CAGEBAKE, OUT = sys.argv[1], sys.argv[2]
RESOLUTION = int(sys.argv[3]) if len(sys.argv) > 3 else 64
SIZE = (2.0, 2.0, 1.0)
POINT = [0.6, 1.0, 0.5]
LINE = [[1.4, 0.6, 0.5], [1.4, 1.4, 0.5]]
LIFT = np.array([0.0, 0.15, 0.0])


def run(*args):
    subprocess.run([CAGEBAKE, *args], check=True, capture_output=True)


def main():
    d = tempfile.mkdtemp(prefix="handles_figure_")
    cage, bake = os.path.join(d, "box.obj"), os.path.join(d, "box.vdb")
    box_obj(cage, SIZE)
    with open(os.path.join(d, "h.json"), "w") as f:
        json.dump({"points": [POINT], "polylines": [LINE]}, f)
    with open(os.path.join(d, "posed.json"), "w") as f:
        json.dump({"points": [list(np.array(POINT) + LIFT)], "polylines": [[list(np.array(p) + LIFT) for p in LINE]]}, f)
    run("bake", cage, "-o", bake, "--resolution", str(RESOLUTION), "--controls", os.path.join(d, "h.json"))
    n = 81
    xs, ys = np.linspace(0.02, 1.98, n), np.linspace(0.02, 1.98, n)
    grid = np.array([[x, y, 0.5] for y in ys for x in xs])
    prof_x = np.linspace(0.05, 1.95, 761)
    prof = np.array([[x, 1.0, 0.5] for x in prof_x])
    pts = np.vstack([grid, prof])
    np.savetxt(os.path.join(d, "m.xyz"), pts)
    run("bind", bake, os.path.join(d, "m.xyz"), "-o", os.path.join(d, "m.cbw"))
    run("deform", os.path.join(d, "m.cbw"), cage, "--controls", os.path.join(d, "posed.json"), "-o", os.path.join(d, "o.xyz"))
    out = np.loadtxt(os.path.join(d, "o.xyz"))
    g = out[: n * n].reshape(n, n, 3)
    disp = np.linalg.norm(out[n * n:] - prof, axis=1) / np.linalg.norm(LIFT)

    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.6))
    for i in range(0, n, 4):
        a.plot(g[i, :, 0], g[i, :, 1], lw=0.6, color="0.3")
        a.plot(g[:, i, 0], g[:, i, 1], lw=0.6, color="0.3")
    a.plot([POINT[0]], [POINT[1]], "o", color="tab:red", ms=4, label="point handle (rest)")
    a.plot([p[0] for p in LINE], [p[1] for p in LINE], "-", color="tab:blue", lw=2, label="polyline handle (rest)")
    a.set_aspect("equal")
    a.set_title("slice z = 0.5: both handles moved up by 0.15, cage at rest")
    a.legend(loc="lower left", fontsize=8)
    b.plot(prof_x, disp, color="k", lw=1)
    b.axvline(POINT[0], color="tab:red", lw=0.8, ls="--")
    b.axvline(LINE[0][0], color="tab:blue", lw=0.8, ls="--")
    b.set_xlabel("x along y = 1, z = 0.5")
    b.set_ylabel("|displacement| / |handle move|")
    b.set_title("cusps at the handles: continuous, not smooth (resolution %d)" % RESOLUTION)
    fig.tight_layout()
    os.makedirs(OUT, exist_ok=True)
    fig.savefig(os.path.join(OUT, "handles_artefact.png"), dpi=110)
    # The figures docs/handles.md quotes.
    i = int(np.argmin(np.abs(prof_x - POINT[0])))
    print("displacement ratio at the point handle %.4f, 0.1 away %.4f / %.4f, at x = 1.95 %.5f" %
          (disp[i], disp[i - 40], disp[i + 40], disp[-1]))


if __name__ == "__main__":
    main()
