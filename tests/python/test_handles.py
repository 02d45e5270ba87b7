#!/usr/bin/python3
"""Interior control handles of harmonic bakes (docs/handles.md), through the CLI and Python.

A box cage 3 x 1 x 1 baked at resolution 48 (h = 1/16) with a point handle near one end and a
3-vertex polyline in the middle:
- the bake's own check (double weights, every interior sample, handle samples included) and
  `cagebake verify` (the stored float weights) hold: |sum w - 1| and linear precision over the
  cage and handle vertices <= 1e-5 x diagonal; bound weights at 4000 random interior points too;
- moving every handle vertex by d moves model points on the handles by d (to 1e-4 x diagonal),
  with the cage at rest; moving only the cage moves them as the cage's weights say;
- points beyond the cage's other side (x >= 2.6, 0.8 past the polyline) move by at most the
  duct's decay bound (4/pi)^2 exp(-pi sqrt(2) (x - x0)) |d| (measured 1.6% of |d|; docs/handles.md);
- a non-convex L prism with a polyline around its re-entrant corner: the same checks;
- a handle outside the cage, crossing it, or within 2 voxels of it: exit 65, one line
  `cagebake: error: <handles file>: ...`, no output; another count of posed handle files: exit 64;
- partial bakes over the V + H control vertices (by blocks, and ranges splitting the polyline's
  vertices; uniform and adaptive) and `plan --controls` merge to the whole bake's bytes; a part
  with other handles is refused (exit 65);
- `info` lists the handles; Python's open_bake/bind/deform see V + H control vertices.

Run: CAGEBAKE_BIN=build/bin/cagebake PYTHONPATH=build/python:python /usr/bin/python3 tests/python/test_handles.py
Registered in CTest as python_handles (label python).
"""

import json
import os
import shutil
import struct
import subprocess
import sys
import tempfile
import unittest

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "..", "python"))
sys.path.insert(0, os.path.join(HERE, "..", "nightly"))
import cagebake_weights  # noqa: E402
import synthetic_cages  # noqa: E402

try:
    import cagebake  # noqa: E402
    if not hasattr(cagebake, "open_bake"):  # python/cagebake (the farm package) without the built module
        cagebake = None
except ImportError:  # the module is optional (pybind11); the CLI part still runs
    cagebake = None

CAGEBAKE = os.environ.get("CAGEBAKE_BIN", "")
SIZE = np.array([3.0, 1.0, 1.0])
DIAGONAL = float(np.linalg.norm(SIZE))
RESOLUTION = 48
POINTS = [[0.5, 0.5, 0.5]]
POLYLINES = [[[1.2, 0.5, 0.3], [1.5, 0.55, 0.7], [1.8, 0.4, 0.5]]]


def box_obj(path):
    return np.array(synthetic_cages.box_obj(path, SIZE))


def write_json(path, obj):
    with open(path, "w") as f:
        json.dump(obj, f)


def write_xyz(path, pts):
    with open(path, "w") as f:
        f.writelines("%.17g %.17g %.17g\n" % tuple(p) for p in pts)


def read_xyz(path):
    return np.loadtxt(path).reshape(-1, 3)


def run(*args, check=True):
    r = subprocess.run([CAGEBAKE, *args], capture_output=True, text=True)
    if check and r.returncode != 0:
        raise AssertionError("cagebake %s: exit %d\n%s%s" % (" ".join(args), r.returncode, r.stdout, r.stderr))
    return r


def handle_vertices():
    return np.array(POINTS + [p for line in POLYLINES for p in line])


def points_on_handles():
    """The point handle and points along every polyline segment."""
    out = [np.array(POINTS[0])]
    for line in POLYLINES:
        for a, b in zip(line[:-1], line[1:]):
            for t in np.linspace(0.0, 1.0, 7):
                out.append((1 - t) * np.array(a) + t * np.array(b))
    return np.array(out)


def glb_skinned_keyframes(path):
    """The skinned positions of a cagebake .glb at each keyframe of its `poses` animation:
    x' = sum_j w_j (x + t_j(k) - t_j(rest)) (translation-only joints, inverse binds -t_j(rest))."""
    with open(path, "rb") as f:
        data = f.read()
    (jlen,) = struct.unpack_from("<I", data, 12)
    doc = json.loads(data[20:20 + jlen])
    binary = data[20 + jlen + 8:]
    sizes = {5126: ("<f", 4), 5121: ("<B", 1), 5123: ("<H", 2)}
    widths = {"SCALAR": 1, "VEC3": 3, "VEC4": 4}

    def accessor(i):
        a = doc["accessors"][i]
        view = doc["bufferViews"][a["bufferView"]]
        fmt, size = sizes[a["componentType"]]
        n, w = a["count"], widths[a["type"]]
        stride = view.get("byteStride", size * w)
        start = view.get("byteOffset", 0) + a.get("byteOffset", 0)
        dtype = {"<f": np.float32, "<B": np.uint8, "<H": np.uint16}[fmt]
        rows = [np.frombuffer(binary, dtype, w, start + r * stride) for r in range(n)]
        return np.array(rows, dtype=np.float64)

    prim = doc["meshes"][0]["primitives"][0]["attributes"]
    x = accessor(prim["POSITION"])
    sets = sorted(k for k in prim if k.startswith("JOINTS_"))
    joints = np.hstack([accessor(prim[k]) for k in sets]).astype(int)
    weights = np.hstack([accessor(prim["WEIGHTS_" + k.split("_")[1]]) for k in sets])
    skin = doc["skins"][0]["joints"]
    rest = np.array([doc["nodes"][n]["translation"] for n in skin])
    channels = {c["target"]["node"]: doc["animations"][0]["samplers"][c["sampler"]] for c in doc["animations"][0]["channels"]}
    keys = np.stack([accessor(channels[n]["output"]) for n in skin], axis=1)  # frames x joints x 3
    return [x + np.einsum("pk,pkc->pc", weights, (keys[f] - rest)[joints]) for f in range(keys.shape[0])]


@unittest.skipUnless(CAGEBAKE, "CAGEBAKE_BIN is not set")
class Handles(unittest.TestCase):
    RESOLUTION = RESOLUTION  # h = 3 / RESOLUTION
    EXTRA = ["--levels", "1"]  # more bake options: the uniform bake here, whatever the default is (adaptive below)
    PY_LEVELS = 1
    PY_LAYOUT = {}             # cagebake.bake's layout options, as EXTRA's
    # Partial bakes: by solver blocks, and explicit ranges (the polyline is 9-11); the first
    # range of "ranges" must be 0-9 (the other-handles part below is 10-11).
    SPLITS = (("blocks", ["0/2", "1/2"]), ("ranges", ["0-9", "10-11"]))

    @classmethod
    def setUpClass(cls):
        cls.dir = tempfile.mkdtemp(prefix="cagebake_handles_")
        cls.cage = os.path.join(cls.dir, "box.obj")
        cls.rest = box_obj(cls.cage)
        cls.handles = os.path.join(cls.dir, "handles.json")
        write_json(cls.handles, {"points": POINTS, "polylines": POLYLINES})
        cls.bake = os.path.join(cls.dir, "box.vdb")
        r = run("bake", cls.cage, "-o", cls.bake, "--resolution", str(cls.RESOLUTION), "--controls", cls.handles, "--json",
                *cls.EXTRA)
        cls.summary = json.loads(r.stdout)
        rng = np.random.default_rng(19)
        inner = rng.uniform(0.02, 0.98, size=(4000, 3)) * SIZE
        cls.model = np.vstack([inner, points_on_handles()])
        cls.model_path = os.path.join(cls.dir, "model.xyz")
        write_xyz(cls.model_path, cls.model)
        cls.weights = os.path.join(cls.dir, "model.cbw")
        run("bind", cls.bake, cls.model_path, "-o", cls.weights)

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.dir, ignore_errors=True)

    def controls(self):
        return np.vstack([self.rest, handle_vertices()])

    def test_bake_checks_hold_with_handles(self):
        s = self.summary
        self.assertEqual(s["handle_vertices"], 4)
        self.assertLessEqual(s["solver"]["max_unity_error"], 1e-5)
        self.assertLessEqual(s["solver"]["max_linear_error"], 1e-5 * DIAGONAL)
        r = run("verify", self.bake, "--json")
        report = json.loads(r.stdout)
        self.assertTrue(report["passed"], r.stdout)

    def test_bound_weights_partition_unity_and_linear_precision(self):
        w = cagebake_weights.read_weights(self.weights)
        W = cagebake_weights.dense_vertex_weights(w)
        self.assertEqual(W.shape[1], 12)  # 8 cage + 4 handle vertices
        c = self.controls()
        np.testing.assert_allclose(w["cage_vertices"], c, rtol=0, atol=0)
        # float weights: |sum - 1| <= 12 x 2^-24 and linear error <= that x the cage's extent
        self.assertLessEqual(np.max(np.abs(W.sum(axis=1) - 1.0)), 1e-6)
        lin = np.linalg.norm(W @ c - self.model, axis=1)
        self.assertLessEqual(np.max(lin), 1e-5 * DIAGONAL, "worst at %s" % self.model[np.argmax(lin)])
        # the handles do pull: a handle vertex's weight is ~1 on it
        on = W[4000, 8]
        self.assertGreater(on, 0.999)

    def test_points_in_the_handles_dirichlet_region(self):
        # Within 1.4 voxels of a handle: cells whose corners are all handle samples (in an adaptive
        # bake no leaf holds them; bind reads their level-0 samples) and their neighbours.
        h = SIZE[0] / self.RESOLUTION
        rng = np.random.default_rng(7)
        centres = [np.array(POINTS[0])] + [(1 - t) * np.array(a) + t * np.array(b) for line in POLYLINES
                                          for a, b in zip(line[:-1], line[1:]) for t in rng.random(200)]
        pts = np.array([c + rng.uniform(-1.4 * h, 1.4 * h, 3) for c in centres for _ in range(3)])
        path, cbw = os.path.join(self.dir, "near.xyz"), os.path.join(self.dir, "near.cbw")
        write_xyz(path, pts)
        run("bind", self.bake, path, "-o", cbw)
        w = cagebake_weights.read_weights(cbw)
        W = cagebake_weights.dense_vertex_weights(w)
        self.assertLessEqual(np.max(np.abs(W.sum(axis=1) - 1.0)), 1e-6)
        self.assertLessEqual(np.max(np.linalg.norm(W @ self.controls() - pts, axis=1)), 1e-5 * DIAGONAL)

    def deform(self, posed_handles, name):
        ph = os.path.join(self.dir, name + ".json")
        pts = iter(posed_handles.tolist())
        write_json(ph, {"points": [next(pts) for _ in POINTS],
                        "polylines": [[next(pts) for _ in line] for line in POLYLINES]})
        out = os.path.join(self.dir, name + ".xyz")
        run("deform", self.weights, self.cage, "--controls", ph, "-o", out)
        return read_xyz(out)

    def test_moving_the_handles_moves_points_on_them(self):
        d = np.array([0.04, -0.05, 0.03])  # under a voxel per axis, well inside the box
        moved = self.deform(handle_vertices() + d, "moved")
        on = moved[4000:] - self.model[4000:]
        err = np.max(np.linalg.norm(on - d, axis=1))
        self.assertLessEqual(err, 1e-4 * DIAGONAL)
        # Beyond the cage's other side (x >= 2.6) the handles' weight sum u (the share of d a point
        # moves by) decays as in a 1 x 1 duct with u <= 1 on the plane x0 past every handle
        # sample (the polyline ends at x = 1.8, its samples reach 1 voxel further) and 0 on the
        # walls: u <= (4/pi)^2 exp(-pi sqrt(2) (x - x0)) by the maximum principle (leading mode;
        # the others decay faster). Measured: 1.6% of |d| at x = 2.6 against that bound's 6.1%.
        x0 = 1.8 + SIZE[0] / self.RESOLUTION
        far = self.model[:4000, 0] >= 2.6
        ratio = np.linalg.norm(moved[:4000][far] - self.model[:4000][far], axis=1) / np.linalg.norm(d)
        bound = (4 / np.pi) ** 2 * np.exp(-np.pi * np.sqrt(2) * (self.model[:4000][far, 0] - x0))
        self.assertTrue(np.all(ratio <= bound), "worst ratio/bound %.3g" % np.max(ratio / bound))
        self.assertLessEqual(np.max(ratio), 0.03)
        # and points near the point handle do follow it partly
        near = np.linalg.norm(self.model[:4000] - POINTS[0], axis=1) < 0.15
        self.assertGreater(np.mean(np.linalg.norm(moved[:4000][near] - self.model[:4000][near], axis=1)), 0.1 * np.linalg.norm(d))

    def test_rest_pose_is_identity_and_needs_controls(self):
        rest = self.deform(handle_vertices(), "rest")
        np.testing.assert_allclose(rest, self.model, rtol=0, atol=1e-12 * DIAGONAL)
        r = run("deform", self.weights, self.cage, "-o", os.path.join(self.dir, "x.xyz"), check=False)
        self.assertEqual(r.returncode, 65)
        self.assertIn("--controls", r.stderr)

    def test_export_poses_take_posed_handles(self):
        # A model past the handles (x >= 2.1), where no weight is below export's -1e-6 (near the
        # handles the cage weights dip to min_value: a skin cannot hold them, docs/handles.md).
        model = os.path.join(self.dir, "far.obj")
        ys, zs = np.linspace(0.2, 0.8, 5), np.linspace(0.2, 0.8, 5)
        with open(model, "w") as f:
            for x in (2.1, 2.5, 2.9):
                for y in ys:
                    for z in zs:
                        f.write("v %.17g %.17g %.17g\n" % (x, y, z))
            for layer in range(3):
                for j in range(4):
                    for i in range(4):
                        a = 1 + 25 * layer + 5 * j + i
                        f.write("f %d %d %d %d\n" % (a, a + 1, a + 6, a + 5))
        cbw = os.path.join(self.dir, "far.cbw")
        run("bind", self.bake, model, "-o", cbw)
        posed_cage = os.path.join(self.dir, "posed_box.obj")
        with open(self.cage) as src, open(posed_cage, "w") as dst:
            for line in src:
                if line.startswith("v "):
                    p = np.array([float(t) for t in line.split()[1:]])
                    line = "v %.17g %.17g %.17g\n" % tuple(p + [0.1 * p[0], 0.0, 0.05 * p[1]])
                dst.write(line)
        d = np.array([0.03, 0.04, -0.02])
        pts = iter((handle_vertices() + d).tolist())
        posed_handles = os.path.join(self.dir, "posed_far.json")
        write_json(posed_handles, {"points": [next(pts) for _ in POINTS],
                                   "polylines": [[next(pts) for _ in line] for line in POLYLINES]})
        glb = os.path.join(self.dir, "far.glb")
        r = run("export", cbw, model, "-o", glb, "--max-influences", "12", "--poses", posed_cage, self.cage,
                "--controls", posed_handles, self.handles, "--json")
        self.assertEqual(json.loads(r.stdout)["joints"], 12)
        frames = glb_skinned_keyframes(glb)
        want = os.path.join(self.dir, "far_deformed.xyz")
        run("deform", cbw, posed_cage, "--controls", posed_handles, "-o", want)
        # All 12 weights kept: keyframe 0 is deform's result to float rounding, keyframe 1 (cage
        # and handles at rest) the model; and the handles' joints do move it.
        rest = np.loadtxt(model, usecols=(1, 2, 3), comments="f")
        self.assertLessEqual(np.max(np.abs(frames[0] - read_xyz(want))), 1e-5 * DIAGONAL)
        self.assertLessEqual(np.max(np.abs(frames[1] - rest)), 1e-5 * DIAGONAL)
        run("deform", cbw, posed_cage, "--controls", self.handles, "-o", want)
        self.assertGreater(np.max(np.abs(frames[0] - read_xyz(want))), 1e-4 * np.linalg.norm(d))
        # posed cages without their handles: refused, naming --controls
        r = run("export", cbw, model, "-o", os.path.join(self.dir, "x.glb"), "--poses", posed_cage, check=False)
        self.assertEqual(r.returncode, 65, r.stderr)
        self.assertIn("--controls", r.stderr)
        self.assertFalse(os.path.exists(os.path.join(self.dir, "x.glb")))
        r = run("export", cbw, model, "-o", os.path.join(self.dir, "x.glb"), "--poses", posed_cage, "--controls",
                posed_handles, self.handles, check=False)
        self.assertEqual(r.returncode, 64, r.stderr)

    def test_info_lists_the_handles(self):
        info = json.loads(run("info", self.bake, "--json").stdout)
        h = info["handles"]
        self.assertEqual(h["cage_vertex_count"], 8)
        self.assertEqual(h["handle_vertices"], 4)
        self.assertEqual([p["control_vertex"] for p in h["points"]], [8])
        self.assertEqual([[p["control_vertex"] for p in l] for l in h["polylines"]], [[9, 10, 11]])
        self.assertEqual(h["polylines"][0][1]["position"], POLYLINES[0][1])

    def bad(self, handles_obj, name, what):
        path = os.path.join(self.dir, name + ".json")
        write_json(path, handles_obj)
        out = os.path.join(self.dir, name + ".vdb")
        r = run("bake", self.cage, "-o", out, "--resolution", str(self.RESOLUTION), "--controls", path, *self.EXTRA,
                check=False)
        self.assertEqual(r.returncode, 65, r.stderr)
        lines = r.stderr.strip().splitlines()
        self.assertTrue(lines[0].startswith("cagebake: error: %s: " % path), r.stderr)
        self.assertIn(what, lines[0])
        self.assertLessEqual(len(lines), 2)  # the error, at most one hint line
        self.assertFalse(os.path.exists(out))
        self.assertEqual([f for f in os.listdir(self.dir) if f.startswith(name + ".vdb")], [])

    def test_handle_outside(self):
        self.bad({"points": [[-0.5, 0.5, 0.5]]}, "outside", "outside the cage")

    def test_handle_crossing(self):
        self.bad({"polylines": [[[1.0, 0.5, 0.5], [1.0, 1.5, 0.5]]]}, "crossing", "crosses the cage")

    def test_handle_too_close(self):
        # 1.5 voxels (h = 3 / RESOLUTION) from the face y = 0
        self.bad({"points": [[1.0, 1.5 * SIZE[0] / self.RESOLUTION, 0.5]]}, "close", "voxels of the cage")

    def test_partial_bakes_merge_to_the_whole_bake(self):
        # Parts over the control vertices 0..11 (the handle vertices are 8..11): by solver blocks,
        # and explicit ranges that split the polyline's vertices; merged: the whole bake's bytes.
        def part(name, vertices, handles=None):
            out = os.path.join(self.dir, name + ".vdb")
            run("bake", self.cage, "-o", out, "--resolution", str(self.RESOLUTION), "--controls", handles or self.handles,
                "--vertices", vertices, *self.EXTRA)
            return out
        with open(self.bake, "rb") as f:
            whole = f.read()
        for name, ranges in self.SPLITS:
            parts = [part("%s%d" % (name, k), v) for k, v in enumerate(ranges)]
            merged = os.path.join(self.dir, name + "_merged.vdb")
            run("merge", *parts, "-o", merged)
            with open(merged, "rb") as f:
                self.assertTrue(f.read() == whole, "merged %s differs from the whole bake" % name)
        # `plan --controls` forwards the handles and counts the handle vertices into its parts.
        plan = json.loads(run("plan", self.cage, "--parts", "2", "-o", os.path.join(self.dir, "planned.vdb"), "--work",
                              os.path.join(self.dir, "planned"), "--resolution", str(self.RESOLUTION), "--controls",
                              self.handles, "--cagebake", CAGEBAKE, "--json", *self.EXTRA).stdout)
        self.assertEqual(plan["cage_vertices"], 12)
        self.assertEqual(plan["edge_refinement"], self.summary["edge_refinement"])  # the control cage's plan
        self.assertEqual(plan["parts"][-1]["vertices"][1], 11)
        os.makedirs(os.path.join(self.dir, "planned"), exist_ok=True)
        for argv in [p["argv"] for p in plan["parts"]] + [plan["merge"]["argv"]]:
            run(*argv[1:])
        with open(os.path.join(self.dir, "planned.vdb"), "rb") as f:
            self.assertTrue(f.read() == whole, "the planned farm bake differs from the whole bake")
        # The same handle vertices as four points: the same control cage (fingerprint) but other
        # handles, so its part belongs to another bake.
        points = os.path.join(self.dir, "as_points.json")
        write_json(points, {"points": handle_vertices().tolist()})
        other = part("other", "10-11", points)
        merged = os.path.join(self.dir, "mixed.vdb")
        r = run("merge", os.path.join(self.dir, "ranges0.vdb"), other, "-o", merged, check=False)
        self.assertEqual(r.returncode, 65, r.stderr)
        self.assertIn("belongs to another bake: handles", r.stderr)
        self.assertFalse(os.path.exists(merged))

    @unittest.skipIf(cagebake is None, "the cagebake Python module is not built")
    def test_python_sees_the_handles(self):
        bake = cagebake.open_bake(self.bake)
        meta = json.loads(bake.metadata["handles"])
        self.assertEqual(meta["points"], [8])
        self.assertEqual(np.asarray(bake.cage_vertices).shape, (12, 3))
        pts = points_on_handles()
        w = cagebake.bind(bake, pts)
        W = w.dense()
        self.assertEqual(W.shape, (len(pts), 12))
        d = np.array([0.0, 0.05, -0.02])
        posed = self.controls()
        posed[8:] += d
        moved = np.asarray(cagebake.deform(w, posed))
        self.assertLessEqual(np.max(np.linalg.norm(moved - pts - d, axis=1)), 1e-4 * DIAGONAL)
        out = os.path.join(self.dir, "py.vdb")
        cagebake.bake(self.cage, out, resolution=24, controls=self.handles, levels=self.PY_LEVELS, **self.PY_LAYOUT)
        self.assertEqual(json.loads(cagebake.open_bake(out).metadata["handles"])["polylines"], [[9, 10, 11]])
        # The array form takes controls= too and gives the CLI's bytes: uniform, the path form's at
        # 24; adaptive, the CLI's bake of this class (at 80 the layout is adaptive either way).
        arrays = os.path.join(self.dir, "py_arrays.vdb")
        with open(self.cage) as f:
            tris = [[int(i) - 1 for i in line.split()[1:]] for line in f if line.startswith("f ")]
        resolution = 24 if self.PY_LEVELS == 1 else self.RESOLUTION
        s = cagebake.bake(self.rest, tris, arrays, resolution=resolution, controls=self.handles, levels=self.PY_LEVELS,
                          **self.PY_LAYOUT)
        self.assertEqual(s["format_version"], 1 if self.PY_LEVELS == 1 else 2)
        with open(out if self.PY_LEVELS == 1 else self.bake, "rb") as a, open(arrays, "rb") as b:
            self.assertTrue(a.read() == b.read(), "the array form's bake differs from the CLI's")


class AdaptiveHandles(Handles):
    """The same checks on an adaptive (version 2) bake at 80 (h = 3/80): the handle samples are
    level-0 Dirichlet samples, and the layout keeps level 0 within the band around them."""
    RESOLUTION = 80
    # --uniform-coverage 2: never fall back to the uniform bake. The layout the default replaced
    # (--edge-grade 0 --level-growth 0): with the default's, level 1 starts 10 voxels from every
    # cage edge and the box at 80 has no coarse leaf around its handles.
    EXTRA = ["--levels", "4", "--uniform-coverage", "2", "--edge-grade", "0", "--level-growth", "0"]
    PY_LEVELS = 4
    PY_LAYOUT = {"edge_grade": 0, "level_growth": 0}

    # Version-2 parts (docs/farm.md) over the control vertices: 2 blocks of 8, and an uneven
    # 3-part split through the polyline's vertices 9 | 10 | 11 (each part solves block 8-11).
    SPLITS = (("blocks", ["0/2", "1/2"]), ("ranges", ["0-9", "10-10", "11-11"]))

    def test_bake_is_adaptive_and_refined_around_the_handles(self):
        self.assertEqual(json.loads(run("info", self.bake, "--json").stdout)["format_version"], 2)
        a = self.summary["solver"]["adaptive"]
        self.assertGreater(sum(a["leaves_per_level"][1:]), 0)  # coarse leaves exist: a real adaptive layout
        self.assertEqual(self.summary["edge_refinement"], "graded, no 2x patch (control handles)")
        plain = os.path.join(self.dir, "plain.vdb")
        p = json.loads(run("bake", self.cage, "-o", plain, "--resolution", str(self.RESOLUTION), "--json", *self.EXTRA).stdout)
        # The handle samples are boundary samples of the layout, so level 0 reaches around them:
        # more fine leaves than the same bake without handles.
        self.assertGreater(self.summary["solver"]["voxels"]["dirichlet"], 0)
        self.assertGreater(a["leaves_per_level"][0], p["solver"]["adaptive"]["leaves_per_level"][0])


def l_prism_obj(path):
    """An L-shaped prism ([0,2]x[0,1] u [0,1]x[0,2]) x [0,1]: non-convex, one re-entrant edge."""
    ring = [(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)]  # counter-clockwise seen from +z
    v = [(x, y, 0.0) for x, y in ring] + [(x, y, 1.0) for x, y in ring]
    n = len(ring)
    faces = [[(3 - k) % n for k in range(n)], [n + (3 + k) % n for k in range(n)]]  # bottom, top: fans from (1, 1)
    faces += [[k, (k + 1) % n, n + (k + 1) % n, n + k] for k in range(n)]
    with open(path, "w") as f:
        f.writelines("v %.17g %.17g %.17g\n" % p for p in v)
        for face in faces:
            for k in range(1, len(face) - 1):
                f.write("f %d %d %d\n" % (face[0] + 1, face[k] + 1, face[k + 1] + 1))


@unittest.skipUnless(CAGEBAKE, "CAGEBAKE_BIN is not set")
class HandlesInANonConvexCage(unittest.TestCase):
    def test_checks_and_pull_around_the_corner(self):
        self.check_l_prism("32", ["--levels", "1"])

    def test_checks_and_pull_around_the_corner_adaptive(self):
        # grading (re-entrant or every edge): all level 0 at 48
        self.check_l_prism("48", ["--levels", "4", "--uniform-coverage", "2", "--no-grading", "--edge-grade", "0",
                                  "--level-growth", "0"])

    def check_l_prism(self, resolution, extra):
        d = tempfile.mkdtemp(prefix="cagebake_handles_l_")
        try:
            cage, bake = os.path.join(d, "l.obj"), os.path.join(d, "l.vdb")
            l_prism_obj(cage)
            line = [[1.5, 0.5, 0.5], [0.5, 0.5, 0.5], [0.5, 1.5, 0.5]]
            write_json(os.path.join(d, "h.json"), {"polylines": [line]})
            diagonal = float(np.sqrt(2 * 2 + 2 * 2 + 1))
            s = json.loads(run("bake", cage, "-o", bake, "--resolution", resolution, "--controls", os.path.join(d, "h.json"),
                               "--json", *extra).stdout)
            if extra[:2] != ["--levels", "1"]:  # the adaptive case: a real layout
                self.assertGreater(sum(s["solver"]["adaptive"]["leaves_per_level"][1:]), 0)
            self.assertLessEqual(s["solver"]["max_unity_error"], 1e-5)
            self.assertLessEqual(s["solver"]["max_linear_error"], 1e-5 * diagonal)
            self.assertTrue(json.loads(run("verify", bake, "--json").stdout)["passed"])
            pts = np.array([(1 - t) * np.array(a) + t * np.array(b) for a, b in zip(line[:-1], line[1:])
                            for t in np.linspace(0, 1, 9)])
            write_xyz(os.path.join(d, "m.xyz"), pts)
            run("bind", bake, os.path.join(d, "m.xyz"), "-o", os.path.join(d, "m.cbw"))
            move = np.array([0.03, 0.02, -0.04])
            write_json(os.path.join(d, "p.json"), {"polylines": [(np.array(line) + move).tolist()]})
            run("deform", os.path.join(d, "m.cbw"), cage, "--controls", os.path.join(d, "p.json"), "-o", os.path.join(d, "o.xyz"))
            moved = read_xyz(os.path.join(d, "o.xyz"))
            self.assertLessEqual(np.max(np.linalg.norm(moved - pts - move, axis=1)), 1e-4 * diagonal)
        finally:
            shutil.rmtree(d, ignore_errors=True)


if __name__ == "__main__":
    unittest.main()
