#!/usr/bin/python3
"""Figures of docs/handles.md for one bake of the test box (tests/python/test_handles.py's cage and
handles): the bake's own |sum w - 1| and linear error, verify's on the stored floats, the error of
points on the handles when the handles move by d, and the far points' share of d.

Usage: /usr/bin/python3 tests/bench/handles_figures.py build/bin/cagebake RESOLUTION [bake options...]
e.g.   ... build/bin/cagebake 96 --levels 4 --uniform-coverage 2
"""
import json
import os
import subprocess
import sys
import tempfile

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "python"))
import test_handles as th  # noqa: E402


def main():
    cagebake, resolution, extra = sys.argv[1], sys.argv[2], sys.argv[3:]
    th.CAGEBAKE = cagebake
    d = tempfile.mkdtemp(prefix="handles_figures_")
    cage, handles, bake = (os.path.join(d, n) for n in ("box.obj", "h.json", "box.vdb"))
    th.box_obj(cage)
    th.write_json(handles, {"points": th.POINTS, "polylines": th.POLYLINES})
    s = json.loads(th.run("bake", cage, "-o", bake, "--resolution", resolution, "--controls", handles, "--json", *extra).stdout)
    v = json.loads(th.run("verify", bake, "--json").stdout)
    checks = {c["key"]: c["value"] for c in v["checks"]}
    rng = np.random.default_rng(19)
    model = np.vstack([rng.uniform(0.02, 0.98, size=(4000, 3)) * th.SIZE, th.points_on_handles()])
    th.write_xyz(os.path.join(d, "m.xyz"), model)
    th.run("bind", bake, os.path.join(d, "m.xyz"), "-o", os.path.join(d, "m.cbw"))
    delta = np.array([0.04, -0.05, 0.03])
    pts = iter((th.handle_vertices() + delta).tolist())
    th.write_json(os.path.join(d, "p.json"), {"points": [next(pts) for _ in th.POINTS],
                                              "polylines": [[next(pts) for _ in line] for line in th.POLYLINES]})
    th.run("deform", os.path.join(d, "m.cbw"), cage, "--controls", os.path.join(d, "p.json"), "-o", os.path.join(d, "o.xyz"))
    moved = th.read_xyz(os.path.join(d, "o.xyz"))
    on = np.max(np.linalg.norm(moved[4000:] - model[4000:] - delta, axis=1)) / th.DIAGONAL
    far = model[:4000, 0] >= 2.6
    ratio = np.max(np.linalg.norm(moved[:4000][far] - model[:4000][far], axis=1)) / np.linalg.norm(delta)
    a = s["solver"].get("adaptive", {})
    print(json.dumps({
        "resolution": int(resolution), "options": extra, "format_version": 2 if a else 1,
        "leaves_per_level": a.get("leaves_per_level"), "handle_samples": s["solver"]["voxels"]["dirichlet"],
        "edge_refinement": s["edge_refinement"],
        "bake_max_unity_error": s["solver"]["max_unity_error"],
        "bake_max_linear_error_x_diagonal": s["solver"]["max_linear_error"] / th.DIAGONAL,
        "verify_passed": v["passed"], "verify_unity": checks.get("partition_of_unity"),
        "verify_linear_x_diagonal": checks.get("linear_precision"), "verify_min_weight": checks.get("min_weight"),
        "on_handle_error_x_diagonal": on, "far_max_share_of_d": ratio}, indent=1))
    subprocess.run(["rm", "-rf", d])


if __name__ == "__main__":
    main()
