#!/usr/bin/python3
"""The numpy-only weights reader (python/cagebake_weights.py) against the real CLI.

Binds a generated cube cage and a few interior points with --method mvc and --method green,
reads the binary file with the reader and checks shapes, partition of unity, linear
precision, agreement with the CSV export, the fingerprints and that damaged copies are
refused with ValueError.

Run with Debian's /usr/bin/python3 (it has numpy):
    CAGEBAKE_BIN=build/bin/cagebake PYTHONPATH=python /usr/bin/python3 tests/python/test_weights_reader.py
or pass the binary as the first argument. Registered in CTest as python_weights_reader.
"""

import json
import os
import shutil
import subprocess
import sys
import tempfile
import unittest

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "..", "python"))  # also works without PYTHONPATH
import cagebake_weights as cbw  # noqa: E402

CAGEBAKE = os.environ.get("CAGEBAKE_BIN", "")

# An axis-aligned box [0,2] x [0,1.5] x [-1,1.5] (not centred, not a unit cube, so that a
# transposed or mis-offset array cannot pass by symmetry). Faces counter-clockwise seen
# from outside (outward normals).
CUBE_VERTICES = np.array([
    [0.0, 0.0, -1.0], [2.0, 0.0, -1.0], [2.0, 1.5, -1.0], [0.0, 1.5, -1.0],
    [0.0, 0.0, 1.5], [2.0, 0.0, 1.5], [2.0, 1.5, 1.5], [0.0, 1.5, 1.5],
])
CUBE_TRIANGLES = np.array([
    [0, 3, 2], [0, 2, 1],  # z = -1, normal -z
    [4, 5, 6], [4, 6, 7],  # z = 1.5, normal +z
    [0, 1, 5], [0, 5, 4],  # y = 0, normal -y
    [3, 7, 6], [3, 6, 2],  # y = 1.5, normal +y
    [0, 4, 7], [0, 7, 3],  # x = 0, normal -x
    [1, 2, 6], [1, 6, 5],  # x = 2, normal +x
])
POINTS = np.array([
    [1.0, 0.75, 0.25],
    [0.3, 0.2, -0.7],
    [1.9, 1.4, 1.4],
    [0.5, 1.0, 0.0],
    [1.25, 0.1, 1.0],
])
# A model with faces: a quad and a triangle. Coordinates are exact in single precision
# because OpenMesh 9.0's mesh readers deliver float32 positions (docs/formats.md); the .xyz
# point list above is read at full double precision.
MODEL_POINTS = np.array([
    [0.25, 0.25, 0.0], [1.75, 0.25, 0.0], [1.75, 1.25, 0.5], [0.25, 1.25, 0.5], [1.0, 0.75, 1.125],
])
MODEL_FACES = [[0, 1, 2, 3], [2, 3, 4]]


def write_obj(path, vertices, faces):
    with open(path, "w") as f:
        for v in vertices:
            f.write("v %.17g %.17g %.17g\n" % tuple(v))
        for face in faces:
            f.write("f " + " ".join(str(i + 1) for i in face) + "\n")


def write_xyz(path, points):
    with open(path, "w") as f:
        f.write("# interior points\n")
        for p in points:
            f.write("%.17g %.17g %.17g\n" % tuple(p))


def unit_normals(vertices, triangles):
    a, b, c = (vertices[triangles[:, k]] for k in range(3))
    n = np.cross(b - a, c - a)
    return n / np.linalg.norm(n, axis=1)[:, None]


def read_csv(path):
    with open(path) as f:
        header = f.readline().strip().split(",")
        rows = [[float(x) for x in line.strip().split(",")] for line in f if line.strip()]
    return header, np.array(rows)


class WeightsReaderTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        if not CAGEBAKE or not os.access(CAGEBAKE, os.X_OK):
            raise RuntimeError("set CAGEBAKE_BIN (or pass the path as argv[1]) to the built cagebake binary; got %r"
                               % CAGEBAKE)
        cls.dir = tempfile.mkdtemp(prefix="cagebake-pyreader-")
        cls.cage = os.path.join(cls.dir, "cube.obj")
        cls.points = os.path.join(cls.dir, "points.xyz")
        cls.model = os.path.join(cls.dir, "model.obj")
        write_obj(cls.cage, CUBE_VERTICES, CUBE_TRIANGLES)
        write_xyz(cls.points, POINTS)
        write_obj(cls.model, MODEL_POINTS, MODEL_FACES)
        cls.diagonal = float(np.linalg.norm(CUBE_VERTICES.max(0) - CUBE_VERTICES.min(0)))
        cls.files = {}
        for method in ("mvc", "green"):
            for ext in ("cbw", "csv"):
                out = os.path.join(cls.dir, "%s.%s" % (method, ext))
                cls.run_cli("bind", cls.cage, cls.points, "-o", out, "--method", method, "--quiet")
                cls.files[method, ext] = out
            out = os.path.join(cls.dir, "%s-model.cbw" % method)
            cls.run_cli("bind", cls.cage, cls.model, "-o", out, "--method", method, "--quiet")
            cls.files[method, "model"] = out

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.dir, ignore_errors=True)

    @staticmethod
    def run_cli(*args):
        r = subprocess.run([CAGEBAKE] + list(args), stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                           universal_newlines=True)
        if r.returncode != 0:
            raise AssertionError("cagebake %s exited %d:\n%s" % (" ".join(args), r.returncode, r.stderr))
        return r.stdout

    def read(self, method, kind="cbw"):
        return cbw.read_weights(self.files[method, kind])

    # --- structure -------------------------------------------------------------------

    def check_structure(self, w, method):
        V, T, P = len(CUBE_VERTICES), len(CUBE_TRIANGLES), len(POINTS)
        self.assertEqual(w["method"], method)
        self.assertEqual(w["format_version"], 1)
        self.assertEqual(w["cage_vertices"].shape, (V, 3))
        self.assertEqual(w["cage_triangles"].shape, (T, 3))
        self.assertEqual(w["points"].shape, (P, 3))
        self.assertEqual(w["point_flags"].shape, (P,))
        np.testing.assert_array_equal(w["cage_vertices"], CUBE_VERTICES)
        np.testing.assert_array_equal(w["cage_triangles"], CUBE_TRIANGLES)
        np.testing.assert_array_equal(w["points"], POINTS)
        np.testing.assert_array_equal(w["point_flags"], np.zeros(P))  # all strictly inside
        for key, columns in (("vertex_weights", V), ("face_weights", T)):
            offsets, cols, values = w[key]
            self.assertEqual(offsets.shape, (P + 1,))
            self.assertEqual(cols.shape, values.shape)
            self.assertEqual(int(offsets[-1]), len(values))
            self.assertTrue(np.all(cols < columns))
        self.assertEqual(cbw.dense_vertex_weights(w).shape, (P, V))
        self.assertEqual(cbw.dense_face_weights(w).shape, (P, T))
        self.assertRegex(w["cage_fingerprint"], "^[0-9a-f]{16}$")

    def test_structure_mvc(self):
        w = self.read("mvc")
        self.check_structure(w, "mvc")
        self.assertEqual(len(w["face_weights"][2]), 0)  # no face weights outside Green
        np.testing.assert_array_equal(w["face_offsets"], [0])  # a point list has no faces
        self.assertEqual(len(w["face_indices"]), 0)

    def test_structure_green(self):
        w = self.read("green")
        self.check_structure(w, "green")
        self.assertGreater(len(w["face_weights"][2]), 0)

    def test_model_faces_round_trip(self):
        for method in ("mvc", "green"):
            w = cbw.read_weights(self.files[method, "model"])
            np.testing.assert_array_equal(w["points"], MODEL_POINTS)
            np.testing.assert_array_equal(w["face_offsets"], [0, 4, 7])
            np.testing.assert_array_equal(w["face_indices"], [0, 1, 2, 3, 2, 3, 4])
            self.assertEqual([list(f) for f in cbw.face_list(w)], MODEL_FACES)

    # --- numerics ----------------------------------------------------------------------

    def test_partition_of_unity(self):
        for method in ("mvc", "green"):
            W = cbw.dense_vertex_weights(self.read(method))
            self.assertLessEqual(np.abs(W.sum(axis=1) - 1.0).max(), 1e-12, method)

    def test_linear_precision_mvc(self):
        w = self.read("mvc")
        x = cbw.dense_vertex_weights(w) @ w["cage_vertices"]
        err = np.linalg.norm(x - w["points"], axis=1).max()
        self.assertLessEqual(err, 1e-10 * self.diagonal)

    def test_linear_precision_green(self):
        w = self.read("green")
        normals = unit_normals(w["cage_vertices"], w["cage_triangles"])
        x = cbw.dense_vertex_weights(w) @ w["cage_vertices"] + cbw.dense_face_weights(w) @ normals
        err = np.linalg.norm(x - w["points"], axis=1).max()
        self.assertLessEqual(err, 1e-10 * self.diagonal)

    def test_csv_agrees_with_binary(self):
        V, T = len(CUBE_VERTICES), len(CUBE_TRIANGLES)
        for method in ("mvc", "green"):
            w = self.read(method)
            header, rows = read_csv(self.files[method, "csv"])
            expected_header = ["w%d" % i for i in range(V)]
            dense = cbw.dense_vertex_weights(w)
            if method == "green":
                expected_header += ["psi%d" % j for j in range(T)]
                dense = np.hstack([dense, cbw.dense_face_weights(w)])
            self.assertEqual(header, expected_header, method)
            self.assertEqual(rows.shape, dense.shape, method)
            # 17 significant digits round-trip a double; allow 1e-15 relative anyway.
            np.testing.assert_allclose(rows, dense, rtol=1e-15, atol=1e-300, err_msg=method)

    def test_fingerprints(self):
        w = self.read("green")
        self.assertEqual(cbw.cage_fingerprint(w["cage_vertices"], w["cage_triangles"]), w["cage_fingerprint"])
        info = json.loads(self.run_cli("info", self.cage, "--json"))
        self.assertEqual(info["cage_fingerprint"], w["cage_fingerprint"])
        self.assertEqual(info["topology_fingerprint"],
                         cbw.topology_fingerprint(len(w["cage_vertices"]), w["cage_triangles"]))
        info = json.loads(self.run_cli("info", self.files["green", "cbw"], "--json"))
        self.assertEqual(info["cage_fingerprint"], w["cage_fingerprint"])
        self.assertEqual(info["vertex_weight_nonzeros"], len(w["vertex_weights"][2]))
        self.assertEqual(info["face_weight_nonzeros"], len(w["face_weights"][2]))

    def test_docs_copy_is_identical(self):
        """docs/formats.md embeds the reader verbatim; keep the two in step."""
        docs = os.path.join(HERE, "..", "..", "docs", "formats.md")
        with open(docs) as f:
            text = f.read()
        marker = "<!-- reader: python/cagebake_weights.py (verbatim) -->\n```python\n"
        self.assertIn(marker, text)
        embedded = text.split(marker, 1)[1].split("\n```\n", 1)[0] + "\n"
        with open(cbw.__file__) as f:
            self.assertEqual(embedded, f.read(), "docs/formats.md's copy of the reader differs from %s" % cbw.__file__)

    # --- damaged files ---------------------------------------------------------------

    def damaged(self, name, mutate):
        with open(self.files["green", "cbw"], "rb") as f:
            data = bytearray(f.read())
        data = mutate(data)
        path = os.path.join(self.dir, name)
        with open(path, "wb") as f:
            f.write(data)
        return path

    def assert_refused(self, path, phrase):
        with self.assertRaises(ValueError) as ctx:
            cbw.read_weights(path)
        self.assertIn(phrase, str(ctx.exception))
        self.assertIn(path, str(ctx.exception))
        # The C++ reader agrees: exit 65 (bad input data).
        r = subprocess.run([CAGEBAKE, "verify", path], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        self.assertEqual(r.returncode, 65, r.stderr)

    def test_truncated_file(self):
        self.assert_refused(self.damaged("truncated.cbw", lambda d: d[:-17]), "truncated or damaged")

    def test_truncated_to_header(self):
        self.assert_refused(self.damaged("short.cbw", lambda d: d[:50]), "too short")

    def test_byte_flip(self):
        def flip(d):
            d[96 + 24 * 8 + 12 * 12 + 5] ^= 0x40  # inside the model points
            return d
        self.assert_refused(self.damaged("flipped.cbw", flip), "checksum mismatch")

    def test_flip_in_trailer(self):
        def flip(d):
            d[-1] ^= 0x01
            return d
        self.assert_refused(self.damaged("trailer.cbw", flip), "checksum mismatch")

    def test_bad_magic_and_version(self):
        def magic(d):
            d[0:8] = b"NOTCAGEB"
            return d

        def version(d):
            d[8] = 2
            return d
        self.assert_refused(self.damaged("magic.cbw", magic), "bad magic")
        self.assert_refused(self.damaged("version.cbw", version), "unsupported weights format version 2")

    def test_empty_file(self):
        self.assert_refused(self.damaged("empty.cbw", lambda d: bytearray()), "empty file")


if __name__ == "__main__":
    if len(sys.argv) > 1 and not sys.argv[1].startswith("-"):
        CAGEBAKE = sys.argv.pop(1)
    CAGEBAKE = os.path.abspath(CAGEBAKE) if CAGEBAKE else CAGEBAKE
    result = unittest.main(verbosity=2, exit=False).result
    sys.exit(0 if result.wasSuccessful() else 1)
