#!/usr/bin/python3
"""The `cagebake` Python module (python/src/cagebake_python.cpp) against the real CLI.

Bakes a small box cage with `cagebake bake`, then checks open_bake, bind (policies,
max_influences, rebind identity, agreement with `cagebake bind`), deform (rest pose exact,
affine poses followed), read_weights / save (and the numpy reader python/cagebake_weights.py
on what save writes), mean_value and green against `cagebake bind --method mvc|green`, the
mesh helpers and the error translation.

Run with Debian's /usr/bin/python3:
    CAGEBAKE_BIN=build/bin/cagebake PYTHONPATH=build/python:python /usr/bin/python3 tests/python/test_bindings.py
Registered in CTest as python_bindings (label python).
"""

import os
import shutil
import subprocess
import sys
import tempfile
import unittest

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "..", "python"))
import cagebake  # noqa: E402
import cagebake_weights as cbw  # noqa: E402

CAGEBAKE = os.environ.get("CAGEBAKE_BIN", "")

# The box [0,2] x [0,1.5] x [-1,1.5], outward faces (as in test_weights_reader.py).
BOX = np.array([[0.0, 0.0, -1.0], [2.0, 0.0, -1.0], [2.0, 1.5, -1.0], [0.0, 1.5, -1.0],
                [0.0, 0.0, 1.5], [2.0, 0.0, 1.5], [2.0, 1.5, 1.5], [0.0, 1.5, 1.5]])
BOX_TRIANGLES = np.array([[0, 3, 2], [0, 2, 1], [4, 5, 6], [4, 6, 7], [0, 1, 5], [0, 5, 4],
                          [3, 7, 6], [3, 6, 2], [0, 4, 7], [0, 7, 3], [1, 2, 6], [1, 6, 5]])
DIAGONAL = float(np.linalg.norm(BOX.max(axis=0) - BOX.min(axis=0)))


def write_obj(path, vertices, faces):
    with open(path, "w") as f:
        for v in vertices:
            f.write("v %.17g %.17g %.17g\n" % tuple(v))
        for t in faces:
            f.write("f %s\n" % " ".join(str(i + 1) for i in t))


def write_xyz(path, points):
    with open(path, "w") as f:
        for p in points:
            f.write("%.17g %.17g %.17g\n" % tuple(p))


def run(*args):
    r = subprocess.run([CAGEBAKE] + list(args), capture_output=True, text=True)
    if r.returncode != 0:
        raise AssertionError("cagebake %s failed (%d): %s" % (" ".join(args), r.returncode, r.stderr))
    return r


def inside_points(n, seed, margin=0.05):
    rng = np.random.default_rng(seed)
    lo, hi = BOX.min(axis=0) + margin, BOX.max(axis=0) - margin
    return lo + (hi - lo) * rng.random((n, 3))


class Bindings(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        if not CAGEBAKE:
            raise unittest.SkipTest("CAGEBAKE_BIN is not set")
        cls.dir = tempfile.mkdtemp(prefix="cagebake-python-")
        cls.cage = os.path.join(cls.dir, "box.obj")
        write_obj(cls.cage, BOX, BOX_TRIANGLES)
        cls.bake_path = os.path.join(cls.dir, "box.vdb")
        run("bake", cls.cage, "-o", cls.bake_path, "--resolution", "20", "--quiet")
        cls.bake = cagebake.open_bake(cls.bake_path)

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.dir, ignore_errors=True)

    def test_open_bake(self):
        b = self.bake
        self.assertEqual(b.vertex_count, 8)
        np.testing.assert_array_equal(b.cage_vertices, BOX)
        np.testing.assert_array_equal(b.cage_triangles, BOX_TRIANGLES)
        self.assertEqual(b.cage_fingerprint, cbw.cage_fingerprint(BOX, BOX_TRIANGLES))
        self.assertEqual(b.resolution, 20)
        self.assertGreater(b.valued_samples, b.inside_samples)
        self.assertEqual(b.metadata["method"], "harmonic")
        self.assertIn("cagebake.Bake", repr(b))
        x = np.array([[1.0, 0.75, 0.25], [3.0, 0.0, 0.0]])
        np.testing.assert_array_equal(b.inside(x), [True, False])
        d = b.signed_distance(x)
        self.assertLess(d[0], 0.0)
        self.assertGreater(d[1], 0.0)
        raw = b.sample(x)
        self.assertEqual(raw.shape, (2, 8))
        self.assertAlmostEqual(raw[0].sum(), 1.0, delta=1e-5)

    def test_bind_partition_of_unity_linear_precision_rest_pose(self):
        x = inside_points(500, 1)
        w = cagebake.bind(self.bake, x)
        self.assertEqual(w.method, "harmonic")
        self.assertEqual(len(w), 500)
        W = w.dense()
        self.assertEqual(W.shape, (500, 8))
        self.assertTrue(np.all(np.isfinite(W)))
        np.testing.assert_allclose(W.sum(axis=1), 1.0, atol=1e-12)
        self.assertLess(np.abs(W @ BOX - x).max() / DIAGONAL, 1e-5)
        np.testing.assert_array_equal(cagebake.deform(w, BOX), x)  # displacement form: exact
        A = np.array([[1.5, 0.2, 0.0], [0.0, 1.0, -0.3], [0.1, 0.0, 0.7]])
        t = np.array([3.0, -1.0, 2.0])
        moved = cagebake.deform(w, BOX @ A.T + t, threads=1)
        self.assertLess(np.abs(moved - (x @ A.T + t)).max() / DIAGONAL, 1e-5)
        c = w.checks()
        self.assertLess(c["max_unity_error"], 1e-12)

    def test_matches_the_cli(self):
        x = inside_points(200, 2)
        xyz = os.path.join(self.dir, "points.xyz")
        write_xyz(xyz, x)
        out = os.path.join(self.dir, "cli.cbw")
        run("bind", self.bake_path, xyz, "-o", out, "--max-influences", "4", "--quiet")
        cli = cagebake.read_weights(out)
        py = cagebake.bind(self.bake, x, max_influences=4)
        np.testing.assert_array_equal(cli.offsets, py.offsets)
        np.testing.assert_array_equal(cli.columns, py.columns)
        np.testing.assert_array_equal(cli.values, py.values)
        # save() writes what the numpy reader reads.
        saved = os.path.join(self.dir, "saved.cbw")
        py.save(saved)
        r = cbw.read_weights(saved)
        self.assertEqual(r["method"], "harmonic")
        np.testing.assert_array_equal(cbw.dense_vertex_weights(r), py.dense())
        np.testing.assert_array_equal(r["points"], x)

    def test_rebind_is_bitwise_identical_for_unchanged_points(self):
        x = inside_points(300, 3)
        a = cagebake.bind(self.bake, x).dense()
        edited = np.vstack([x[::2], inside_points(50, 4)])
        b = cagebake.bind(self.bake, edited).dense()
        np.testing.assert_array_equal(a[::2], b[:150])

    def test_outside_policies(self):
        x = np.vstack([inside_points(20, 5), [[2.5, 0.5, 0.5], [1.0, -0.2, 0.0]]])
        w = cagebake.bind(self.bake, x)
        np.testing.assert_array_equal(w.outside, [20, 21])
        np.testing.assert_array_equal(w.flags[20:], [1, 1])
        with self.assertRaisesRegex(ValueError, "model point 20 .*outside the cage"):
            cagebake.bind(self.bake, x, outside="error")
        m = cagebake.bind(self.bake, x, outside="mvc")
        lam = cagebake.mean_value(BOX, BOX_TRIANGLES, x[20:])
        np.testing.assert_allclose(m.dense()[20:], lam, atol=1e-14)
        with self.assertRaises(ValueError):
            cagebake.bind(self.bake, x, outside="extend")
        # Beyond the mean value reach (1e3 cage diagonals), as `cagebake bind --outside mvc`.
        diag = np.linalg.norm(BOX.max(axis=0) - BOX.min(axis=0))
        far = np.vstack([x[:20], [[2000 * diag, 0.5, 0.5]]])
        self.assertEqual(cagebake.bind(self.bake, far).outside.tolist(), [20])  # nearest: fine
        with self.assertRaisesRegex(ValueError, "point 20 .*mean value coordinates lose precision beyond 1000"):
            cagebake.bind(self.bake, far, outside="mvc")

    def test_max_influences(self):
        w = cagebake.bind(self.bake, inside_points(100, 6), max_influences=3)
        self.assertTrue(np.all(np.diff(w.offsets) <= 3))
        np.testing.assert_allclose(w.dense().sum(axis=1), 1.0, atol=1e-14)

    def test_closed_forms_match_the_cli(self):
        x = inside_points(30, 7)
        xyz = os.path.join(self.dir, "cf.xyz")
        write_xyz(xyz, x)
        for method in ("mvc", "green"):
            out = os.path.join(self.dir, method + ".cbw")
            run("bind", self.cage, xyz, "-o", out, "--method", method, "--quiet")
            ref = cbw.read_weights(out)
            if method == "mvc":
                lam = cagebake.mean_value(BOX, BOX_TRIANGLES, x)
                np.testing.assert_array_equal(lam, cbw.dense_vertex_weights(ref))
                self.assertLess(np.abs(lam @ BOX - x).max(), 1e-12)
            else:
                omega, psi, outside = cagebake.green(BOX, BOX_TRIANGLES, x)
                np.testing.assert_array_equal(omega, cbw.dense_vertex_weights(ref))
                np.testing.assert_array_equal(psi, cbw.dense_face_weights(ref))
                self.assertFalse(outside.any())
                t = BOX_TRIANGLES
                n = np.cross(BOX[t[:, 1]] - BOX[t[:, 0]], BOX[t[:, 2]] - BOX[t[:, 0]])
                n /= np.linalg.norm(n, axis=1)[:, None]
                self.assertLess(np.abs(omega @ BOX + psi @ n - x).max(), 1e-10)
            g = cagebake.read_weights(out)
            self.assertEqual(g.method, method)
            np.testing.assert_allclose(cagebake.deform(g, BOX), x, atol=1e-10)

    def test_closed_forms_refuse_points_beyond_their_reach(self):
        # Reach: 1e3 cage diagonals (mean value), 1e8 (Green), as `cagebake bind` (exit 65).
        diag = np.linalg.norm(BOX.max(axis=0) - BOX.min(axis=0))
        centre = 0.5 * (BOX.max(axis=0) + BOX.min(axis=0))
        near = np.array([centre + [900 * diag, 0, 0]])
        lam = cagebake.mean_value(BOX, BOX_TRIANGLES, near)
        self.assertLess(np.abs(lam @ BOX - near).max() / diag, 1e-6)
        with self.assertRaisesRegex(ValueError, "mean value coordinates lose precision beyond 1000"):
            cagebake.mean_value(BOX, BOX_TRIANGLES, np.array([centre + [1100 * diag, 0, 0]]))
        omega, psi, outside = cagebake.green(BOX, BOX_TRIANGLES, np.array([centre + [1e7 * diag, 0, 0]]))
        self.assertLess(abs(omega.sum() - 1.0), 1e-8)
        with self.assertRaisesRegex(ValueError, r"Green coordinates lose precision beyond 1e\+08"):
            cagebake.green(BOX, BOX_TRIANGLES, np.array([centre + [2e8 * diag, 0, 0]]))

    def test_meshes_and_errors(self):
        points, faces = cagebake.load_mesh(self.cage)
        np.testing.assert_array_equal(points, BOX)
        self.assertEqual(len(faces), 12)
        out = os.path.join(self.dir, "copy.obj")
        cagebake.save_mesh(out, points, faces)
        again, faces2 = cagebake.load_mesh(out)
        np.testing.assert_array_equal(again, BOX)
        with self.assertRaises(FileNotFoundError):
            cagebake.open_bake(os.path.join(self.dir, "missing.vdb"))
        with self.assertRaisesRegex(ValueError, "not an OpenVDB file"):
            cagebake.open_bake(self.cage)
        with self.assertRaises(ValueError):
            cagebake.mean_value(BOX, BOX_TRIANGLES[:-1], inside_points(2, 8))  # open cage
        with self.assertRaises(ValueError):
            cagebake.bind(self.bake, np.zeros((3, 2)))
        w = cagebake.bind(self.bake, inside_points(3, 9))
        with self.assertRaises(ValueError):
            cagebake.deform(w, BOX[:4])


if __name__ == "__main__":
    if len(sys.argv) > 1 and not sys.argv[1].startswith("-"):
        CAGEBAKE = sys.argv.pop(1)
    unittest.main(verbosity=2)
