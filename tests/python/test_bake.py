#!/usr/bin/python3
"""cagebake.bake() and the closed-form binds of the Python module against the real CLI.

cagebake.bake (python/src/python_bake.cpp) runs the CLI's own pipeline (bake/bake_pipeline.h):
the files must be byte-identical to `cagebake bake`'s for the same cage and options (any
thread count), errors must be the exception class of the CLI's exit code, progress is called
between blocks and a cancelled bake writes nothing. bind_mean_value / bind_green / bind(...,
outside="mvc") return Weights whose saved files are byte-identical to `cagebake bind`'s.

Run with Debian's /usr/bin/python3:
    CAGEBAKE_BIN=build/bin/cagebake PYTHONPATH=build/python:python /usr/bin/python3 tests/python/test_bake.py
Registered in CTest as python_bake (label python).
"""

import filecmp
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

CAGEBAKE = os.environ.get("CAGEBAKE_BIN", "")
BAR_CAGE = os.path.join(HERE, "..", "..", "examples", "bar", "bar_cage.obj")

# The exception class the module raises for each of the CLI's exit codes (docs/python.md).
EXCEPTION_OF_EXIT = {64: ValueError, 65: ValueError, 66: FileNotFoundError, 69: MemoryError, 73: OSError, 1: ValueError}


def cli(*args):
    return subprocess.run([CAGEBAKE] + [str(a) for a in args], capture_output=True, text=True)


def run(*args):
    r = cli(*args)
    if r.returncode != 0:
        raise AssertionError("cagebake %s failed (%d): %s" % (" ".join(map(str, args)), r.returncode, r.stderr))
    return r


class Bake(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        if not CAGEBAKE:
            raise unittest.SkipTest("CAGEBAKE_BIN is not set")
        cls.dir = tempfile.mkdtemp(prefix="cagebake-python-bake-")
        cls.vertices, faces = cagebake.load_mesh(BAR_CAGE)
        # The bar's quads, fanned as the readers triangulate them (mesh.h): (a, b, c), (a, c, d).
        cls.triangles = np.array([t for f in faces for t in ([f[0], f[1], f[2]], [f[0], f[2], f[3]])])
        cls.cli_bake = os.path.join(cls.dir, "cli32.vdb")
        run("bake", BAR_CAGE, "-o", cls.cli_bake, "--resolution", 32, "--quiet")

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.dir, ignore_errors=True)

    def path(self, name):
        return os.path.join(self.dir, name)

    def test_bake_is_byte_identical_to_the_cli(self):
        out = self.path("py32.vdb")
        summary = cagebake.bake(self.vertices, self.triangles, out, resolution=32)
        self.assertTrue(filecmp.cmp(out, self.cli_bake, shallow=False), "bake from arrays differs from the CLI's file")
        self.assertEqual(summary["resolution"], 32)
        self.assertEqual(summary["path"], out)
        self.assertLessEqual(summary["max_unity_error"], 1e-6)
        from_file = self.path("py32_file.vdb")
        cagebake.bake(BAR_CAGE, from_file, resolution=32)
        self.assertTrue(filecmp.cmp(from_file, self.cli_bake, shallow=False), "bake from the mesh file differs")
        # The bake opens and binds like the CLI's.
        b = cagebake.open_bake(out)
        self.assertEqual(b.vertex_count, len(self.vertices))

    def test_options_and_threads_match_the_cli(self):
        cli_out = self.path("cli_opts.vdb")
        run("bake", BAR_CAGE, "-o", cli_out, "--resolution", 28, "--tolerance", "1e-7", "--prune", "1e-6",
            "--no-edge-refinement", "--threads", 2, "--quiet")
        for threads in (1, 2):
            out = self.path("py_opts_%d.vdb" % threads)
            cagebake.bake(self.vertices, self.triangles, out, resolution=28, tolerance=1e-7, prune=1e-6,
                          edge_refinement=False, threads=threads)
            self.assertTrue(filecmp.cmp(out, cli_out, shallow=False), "threads=%d differs from the CLI" % threads)
        # Under a memory limit that narrows the blocks (recorded in the solver statistics) too
        # (61M: 4 vertices at a time, with the table section's bytes in the estimate).
        narrow_cli = self.path("cli_narrow.vdb")
        r = run("bake", BAR_CAGE, "-o", narrow_cli, "--resolution", 28, "--tolerance", "1e-7", "--prune", "1e-6",
                "--no-edge-refinement", "--max-memory", "61M")
        narrow = self.path("py_narrow.vdb")
        summary = cagebake.bake(self.vertices, self.triangles, narrow, resolution=28, tolerance=1e-7, prune=1e-6,
                                edge_refinement=False, max_memory="61M")
        self.assertTrue(filecmp.cmp(narrow, narrow_cli, shallow=False))
        # The notes are the CLI's lines: the memory plan's, and the default (adaptive) bake's routing
        # of the small bar to the uniform bake ("adaptive layout at resolution 28: ... baked uniformly").
        self.assertEqual([n for n in summary["notes"]],
                         [l for l in r.stdout.splitlines() if l.startswith(("memory:", "adaptive layout"))])

    def test_progress_is_called_between_blocks(self):
        calls = []
        out = self.path("progress.vdb")
        # 59 MiB: blocks of 4 of the 16 cage vertices (the memory plan; "memory:" note).
        summary = cagebake.bake(self.vertices, self.triangles, out, resolution=28, edge_refinement=False,
                                max_memory="61M", progress=lambda done, total: calls.append((done, total)))
        self.assertTrue(os.path.exists(out))
        self.assertEqual(summary["block_lanes"], 4)
        total = len(self.vertices)
        # After the voxelisation, after the system, after every block.
        self.assertEqual(calls, [(0, total), (0, total), (4, total), (8, total), (12, total), (16, total)])
        self.assertTrue(all(t == total for _, t in calls))
        self.assertEqual(calls[-1], (total, total))
        self.assertEqual([d for d, _ in calls], sorted(d for d, _ in calls))

    def test_a_cancelled_bake_writes_nothing(self):
        out = self.path("cancelled.vdb")
        calls = []

        def stop(done, total):
            calls.append(done)
            return False

        with self.assertRaises(cagebake.Cancelled):
            cagebake.bake(self.vertices, self.triangles, out, resolution=24, progress=stop)
        self.assertEqual(len(calls), 1)  # cancelled at the first safe point
        self.assertFalse(os.path.exists(out))
        self.assertEqual([f for f in os.listdir(self.dir) if f.startswith("cancelled")], [])  # no temporary
        # An existing file at the path is left as it was; the last safe point still cancels.
        with open(out, "wb") as f:
            f.write(b"keep")

        def late(done, total):
            return done < total

        with self.assertRaises(cagebake.Cancelled):
            cagebake.bake(self.vertices, self.triangles, out, resolution=24, progress=late)
        with open(out, "rb") as f:
            self.assertEqual(f.read(), b"keep")
        # A callback that raises cancels too, and its exception comes through.
        with self.assertRaisesRegex(ZeroDivisionError, "division"):
            cagebake.bake(self.vertices, self.triangles, self.path("raised.vdb"), resolution=24,
                          progress=lambda d, t: 1 / 0)
        self.assertFalse(os.path.exists(self.path("raised.vdb")))
        self.assertTrue(issubclass(cagebake.Cancelled, RuntimeError))

    def test_errors_are_the_cli_exit_codes(self):
        open_cage = self.path("open.obj")
        with open(BAR_CAGE) as f:
            lines = f.read().splitlines()
        with open(open_cage, "w") as f:
            f.write("\n".join(l for l in lines if l != "f 13 14 15 16") + "\n")
        cases = [  # (CLI arguments after the cage, the Python call)
            (open_cage, ["-o", self.path("e.vdb")], lambda: cagebake.bake(open_cage, self.path("e.vdb"), resolution=16)),
            (self.path("missing.obj"), ["-o", self.path("e.vdb")],
             lambda: cagebake.bake(self.path("missing.obj"), self.path("e.vdb"))),
            (BAR_CAGE, ["-o", self.path("e.vdb"), "--resolution", 2],
             lambda: cagebake.bake(self.vertices, self.triangles, self.path("e.vdb"), resolution=2)),
            (BAR_CAGE, ["-o", self.path("e.vdb"), "--tolerance", 2],
             lambda: cagebake.bake(self.vertices, self.triangles, self.path("e.vdb"), tolerance=2)),
            (BAR_CAGE, ["-o", self.path("e.obj")], lambda: cagebake.bake(self.vertices, self.triangles, self.path("e.obj"))),
            (BAR_CAGE, ["-o", self.path("e.vdb"), "--resolution", 400, "--max-memory", "60M"],
             lambda: cagebake.bake(self.vertices, self.triangles, self.path("e.vdb"), resolution=400, max_memory=60 << 20)),
            (BAR_CAGE, ["-o", self.path("no/such/dir/e.vdb")],
             lambda: cagebake.bake(self.vertices, self.triangles, self.path("no/such/dir/e.vdb"))),
            (BAR_CAGE, ["-o", self.path("e.vdb"), "--max-memory", "lots"],
             lambda: cagebake.bake(self.vertices, self.triangles, self.path("e.vdb"), max_memory="lots")),
        ]
        for cage, args, call in cases:
            with self.subTest(args=args):
                r = cli("bake", cage, *args, "--quiet")
                self.assertIn(r.returncode, EXCEPTION_OF_EXIT, r.stderr)
                cli_message = r.stderr.splitlines()[0].replace("cagebake: error: ", "")
                with self.assertRaises(EXCEPTION_OF_EXIT[r.returncode]) as caught:
                    call()
                # The same message, up to the cage's name (arrays are called "cage").
                self.assertEqual(str(caught.exception).split(": ", 1)[-1], cli_message.split(": ", 1)[-1])
                self.assertFalse(os.path.exists(self.path("e.vdb")))
        with self.assertRaises(ValueError):  # a cage from arrays is validated as the CLI's
            cagebake.bake(self.vertices, self.triangles[:-1], self.path("e.vdb"))


# The unit cube, 12 outward triangles: at resolution 40 with 3 levels and the layout the default
# replaced (--edge-grade 0 --level-growth 0: tests/cli/cli_fixtures.h kCubeThreeLevels says why)
# its core is coarse (levels 1 and 2 store nodes), so the adaptive bake has real level interfaces.
CUBE_VERTICES = np.array([[x, y, z] for z in (0.0, 1.0) for y in (0.0, 1.0) for x in (0.0, 1.0)])
CUBE_TRIANGLES = np.array([[0, 2, 3], [0, 3, 1], [4, 5, 7], [4, 7, 6], [0, 1, 5], [0, 5, 4],
                           [2, 6, 7], [2, 7, 3], [0, 4, 6], [0, 6, 2], [1, 3, 7], [1, 7, 5]])


THREE_LEVELS = ["--levels", 3, "--edge-grade", 0, "--level-growth", 0]
THREE_LEVELS_KW = {"levels": 3, "edge_grade": 0, "level_growth": 0}


class AdaptiveBake(unittest.TestCase):
    """cagebake.bake(levels=, band=, grading=, edge_grade=, level_growth=) as `cagebake bake
    --levels --band [--no-grading] --edge-grade --level-growth` (explicit levels and layout,
    whatever the default bake is), the default as the CLI's, and open_bake / bind on the
    version-2 file."""

    @classmethod
    def setUpClass(cls):
        if not CAGEBAKE:
            raise unittest.SkipTest("CAGEBAKE_BIN is not set")
        cls.dir = tempfile.mkdtemp(prefix="cagebake-python-adaptive-")
        cls.cube = os.path.join(cls.dir, "cube.obj")
        cagebake.save_mesh(cls.cube, CUBE_VERTICES, CUBE_TRIANGLES)
        cls.cli_bake = os.path.join(cls.dir, "cli_l3.vdb")
        run("bake", cls.cube, "-o", cls.cli_bake, "--resolution", 40, *THREE_LEVELS, "--quiet")

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.dir, ignore_errors=True)

    def path(self, name):
        return os.path.join(self.dir, name)

    def test_adaptive_bake_is_byte_identical_to_the_cli(self):
        out = self.path("py_l3.vdb")
        summary = cagebake.bake(self.cube, out, resolution=40, **THREE_LEVELS_KW)
        self.assertTrue(filecmp.cmp(out, self.cli_bake, shallow=False), "levels=3 differs from cagebake bake --levels 3")
        self.assertEqual(summary["format_version"], 2)
        self.assertEqual(summary["levels"], 3)
        arrays = self.path("py_l3_arrays.vdb")
        cagebake.bake(CUBE_VERTICES, CUBE_TRIANGLES, arrays, resolution=40, threads=1, **THREE_LEVELS_KW)
        self.assertTrue(filecmp.cmp(arrays, self.cli_bake, shallow=False), "the bake from arrays differs")
        # band and grading as --band and --no-grading.
        cli_out = self.path("cli_b6.vdb")
        run("bake", self.cube, "-o", cli_out, "--resolution", 40, *THREE_LEVELS, "--band", 6, "--no-grading", "--quiet")
        mine = self.path("py_b6.vdb")
        cagebake.bake(self.cube, mine, resolution=40, band=6, grading=False, **THREE_LEVELS_KW)
        self.assertTrue(filecmp.cmp(mine, cli_out, shallow=False), "band=6, grading=False differs from the CLI")
        self.assertFalse(filecmp.cmp(mine, self.cli_bake, shallow=False), "band and grading changed nothing")
        # levels=1 is the uniform bake, byte for byte the CLI's.
        uniform_cli, uniform = self.path("cli_l1.vdb"), self.path("py_l1.vdb")
        run("bake", self.cube, "-o", uniform_cli, "--resolution", 24, "--levels", 1, "--quiet")
        self.assertEqual(cagebake.bake(self.cube, uniform, resolution=24, levels=1)["format_version"], 1)
        self.assertTrue(filecmp.cmp(uniform, uniform_cli, shallow=False))

    def test_default_bake_is_the_clis_adaptive_bake(self):
        # No options: the adaptive default (levels, --edge-grade, --level-growth) in both. The cube
        # at 64 is the smallest power of two where level 0 covers < 90% of its cells (97% at 48,
        # 93% at 56), so the default bake is adaptive there (a version-2 file); ~3 s per bake.
        cli_out, mine = self.path("cli_default.vdb"), self.path("py_default.vdb")
        run("bake", self.cube, "-o", cli_out, "--resolution", 64, "--quiet")
        summary = cagebake.bake(self.cube, mine, resolution=64)
        self.assertTrue(filecmp.cmp(mine, cli_out, shallow=False), "the default bake differs from the CLI's")
        self.assertEqual(summary["format_version"], 2)
        info = __import__("json").loads(run("info", cli_out, "--json").stdout)
        self.assertEqual(summary["levels"], info["levels"])
        self.assertGreaterEqual(info["level_samples"][1]["leaf_cells"], 1)

    def test_bad_levels_or_band_are_the_cli_errors(self):
        for args, kwargs in ((["--levels", 0], {"levels": 0}), (["--levels", 3, "--band", 1], {"levels": 3, "band": 1})):
            with self.subTest(args=args):
                r = cli("bake", self.cube, "-o", self.path("e.vdb"), *args, "--quiet")
                self.assertEqual(r.returncode, 64, r.stderr)
                with self.assertRaises(ValueError) as caught:
                    cagebake.bake(self.cube, self.path("e.vdb"), **kwargs)
                self.assertEqual(str(caught.exception), r.stderr.splitlines()[0].replace("cagebake: error: ", ""))
                self.assertFalse(os.path.exists(self.path("e.vdb")))

    def test_open_bake_and_bind_read_the_levels(self):
        b = cagebake.open_bake(self.cli_bake)
        meta = b.metadata
        self.assertEqual(meta["format_version"], 2)
        self.assertEqual(meta["levels"], 3)
        info = __import__("json").loads(run("info", self.cli_bake, "--json").stdout)
        self.assertEqual(meta["level_samples"], [l["samples"] for l in info["level_samples"]])
        self.assertTrue(all(n > 0 for n in meta["level_samples"]))
        # Points across the whole inside, coarse core and level interfaces included.
        rng = np.random.default_rng(15)
        points = 0.0125 + 0.975 * rng.random((500, 3))
        model = self.path("points.xyz")
        cagebake.save_mesh(model, points)
        points = cagebake.load_mesh(model)[0]
        w = cagebake.bind(b, points, threshold=0.0)
        dense = w.dense()
        self.assertLessEqual(np.abs(dense.sum(axis=1) - 1.0).max(), 1e-6)
        self.assertLessEqual(np.linalg.norm(dense @ CUBE_VERTICES - points, axis=1).max(), 1e-5 * np.sqrt(3.0))
        self.assertGreaterEqual(dense.min(), -1e-7)
        # The same file as cagebake bind's.
        mine, theirs = self.path("py.cbw"), self.path("cli.cbw")
        cagebake.bind(b, points).save(mine)
        run("bind", self.cli_bake, model, "-o", theirs, "--quiet")
        self.assertTrue(filecmp.cmp(mine, theirs, shallow=False), "bind on a version-2 bake differs from cagebake bind")
        # The raw trilinear samples read the coarse levels too (no zero rows in the core).
        raw = b.sample(points)
        self.assertLessEqual(np.abs(raw.sum(axis=1) - 1.0).max(), 1e-6)


class ClosedFormBinds(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        if not CAGEBAKE:
            raise unittest.SkipTest("CAGEBAKE_BIN is not set")
        cls.dir = tempfile.mkdtemp(prefix="cagebake-python-bind-")
        cls.vertices, faces = cagebake.load_mesh(BAR_CAGE)
        cls.triangles = np.array([t for f in faces for t in ([f[0], f[1], f[2]], [f[0], f[2], f[3]])])
        rng = np.random.default_rng(7)
        lo, hi = cls.vertices.min(axis=0), cls.vertices.max(axis=0)
        # Inside, and some outside (Green extends them, mean value coordinates are defined there).
        cls.points = lo - 0.2 * (hi - lo) + 1.4 * (hi - lo) * rng.random((300, 3))
        cls.model = os.path.join(cls.dir, "points.xyz")
        cagebake.save_mesh(cls.model, cls.points)
        cls.points = cagebake.load_mesh(cls.model)[0]  # what the CLI reads

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.dir, ignore_errors=True)

    def check_same_file(self, weights, *cli_args):
        mine, theirs = os.path.join(self.dir, "py.cbw"), os.path.join(self.dir, "cli.cbw")
        weights.save(mine)
        run("bind", *cli_args, "-o", theirs, "--quiet")
        self.assertTrue(filecmp.cmp(mine, theirs, shallow=False), "differs from cagebake bind %s" % " ".join(cli_args))

    def test_mean_value_weights(self):
        w = cagebake.bind_mean_value(self.vertices, self.triangles, self.points)
        self.assertEqual(w.method, "mvc")
        self.assertEqual(len(w), len(self.points))
        np.testing.assert_array_equal(w.dense(), cagebake.mean_value(self.vertices, self.triangles, self.points))
        self.check_same_file(w, BAR_CAGE, self.model, "--method", "mvc")
        moved = cagebake.deform(w, self.vertices + [0.5, -1.0, 2.0])
        np.testing.assert_allclose(moved, self.points + [0.5, -1.0, 2.0], rtol=0, atol=1e-9)

    def test_green_weights(self):
        w = cagebake.bind_green(self.vertices, self.triangles, self.points)
        self.assertEqual(w.method, "green")
        omega, psi, outside = cagebake.green(self.vertices, self.triangles, self.points)
        np.testing.assert_array_equal(w.dense(), omega)
        np.testing.assert_array_equal(w.dense_face_weights(), psi)
        np.testing.assert_array_equal(np.sort(w.outside), np.flatnonzero(outside))
        self.assertGreater(len(w.outside), 0)
        self.check_same_file(w, BAR_CAGE, self.model, "--method", "green")
        with self.assertRaisesRegex(ValueError, "model point %d is outside the cage" % np.flatnonzero(outside)[0]):
            cagebake.bind_green(self.vertices, self.triangles, self.points, outside="error")
        with self.assertRaises(ValueError):
            cagebake.bind_green(self.vertices, self.triangles, self.points, outside="nearest")

    def test_reach_and_bad_cages_as_the_cli(self):
        far = np.array([[1e4, 0.0, 0.0]])
        with self.assertRaisesRegex(ValueError, "model point 0 .*mean value coordinates lose precision beyond 1000"):
            cagebake.bind_mean_value(self.vertices, self.triangles, far)
        with self.assertRaises(ValueError):
            cagebake.bind_mean_value(self.vertices, self.triangles[:-1], self.points)

    def test_harmonic_bind_with_mean_value_outside(self):
        bake_path = os.path.join(self.dir, "bar20.vdb")
        run("bake", BAR_CAGE, "-o", bake_path, "--resolution", 20, "--quiet")
        w = cagebake.bind(cagebake.open_bake(bake_path), self.points, outside="mvc")
        self.assertGreater(len(w.outside), 0)
        self.check_same_file(w, bake_path, self.model, "--outside", "mvc")


if __name__ == "__main__":
    unittest.main()
