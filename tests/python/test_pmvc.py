#!/usr/bin/python3
"""Positive mean value coordinates from Python and the CLI (docs/coordinates.md "Positive mean
value coordinates").

- cagebake.positive_mean_value against an independent numpy quadrature of the visible-part
  integral: brute-force ray casting of every triangle along 60,000 seeded random directions.
  Each coordinate must agree to 5 standard errors of that Monte Carlo estimate (ratio estimator,
  delta method) plus PMVC's own a-posteriori bound;
- w >= 0 and |sum w - 1| <= 1e-12 at every point of non-convex cages;
- `cagebake bind --method pmvc` writes method "pmvc" (code 3): the numpy reader, `info`, `deform`,
  `verify` and `export` take it, and its rows are the module's; bad --pmvc-samples are usage errors.

Run with Debian's /usr/bin/python3:
    CAGEBAKE_BIN=build/bin/cagebake PYTHONPATH=build/python:python /usr/bin/python3 tests/python/test_pmvc.py
Registered in CTest as python_pmvc (label python).
"""

import json
import os
import shutil
import sys
import tempfile
import unittest

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "..", "python"))
sys.path.insert(0, os.path.join(HERE, "..", "support"))
import cagebake  # noqa: E402
import cagebake_weights  # noqa: E402
import cli_harness as h  # noqa: E402

CAGEBAKE = h.cagebake_bin()
CAGES = os.path.join(HERE, "..", "bench", "surface_cages")


def read_obj(path):
    """Vertices (N, 3) and fan triangles (M, 3, 0-based) of an OBJ file (cli_harness.read_obj)."""
    v, f = h.read_obj(path)
    return np.array(v), np.array(h.fan_triangles(f), dtype=np.int64)


def winding(v, f, x):
    a, b, c = v[f[:, 0]] - x, v[f[:, 1]] - x, v[f[:, 2]] - x
    la, lb, lc = (np.linalg.norm(q, axis=1) for q in (a, b, c))
    det = np.einsum("ij,ij->i", a, np.cross(b, c))
    den = la * lb * lc + np.einsum("ij,ij->i", a, b) * lc + np.einsum("ij,ij->i", b, c) * la + np.einsum("ij,ij->i", c, a) * lb
    return np.sum(2 * np.arctan2(det, den)) / (4 * np.pi)


def first_hits(v, f, x, d):
    """Nearest hit of rays x + t d (d: (M, 3)) with every triangle: (t, triangle, u, v) or t = inf."""
    v0, e1, e2 = v[f[:, 0]], v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]]
    p = np.cross(d[:, None, :], e2[None, :, :])
    det = np.einsum("tk,mtk->mt", e1, p)
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / det
        s = x - v0
        u = np.einsum("tk,mtk->mt", s, p) * inv
        q = np.cross(s, e1)
        w = np.einsum("mk,tk->mt", d, q) * inv
        t = np.einsum("tk,tk->t", e2, q)[None, :] * inv
    ok = (det != 0) & (u >= 0) & (u <= 1) & (w >= 0) & (u + w <= 1) & (t > 0)
    t = np.where(ok, t, np.inf)
    k = np.argmin(t, axis=1)
    rows = np.arange(len(d))
    return t[rows, k], k, u[rows, k], w[rows, k]


def quadrature(v, f, x, directions, rng):
    """Per-direction integrand f_i = phi_i(first hit) / distance for uniform random directions."""
    d = rng.normal(size=(directions, 3))
    d /= np.linalg.norm(d, axis=1)[:, None]
    g = np.zeros((directions, len(v)))
    for start in range(0, directions, 5000):
        sl = slice(start, start + 5000)
        t, k, u, w = first_hits(v, f, x, d[sl])
        hit = np.isfinite(t)
        rows = np.arange(sl.start, sl.start + len(t))[hit]
        tri = f[k[hit]]
        inv = 1.0 / t[hit]
        np.add.at(g, (rows, tri[:, 0]), (1 - u[hit] - w[hit]) * inv)
        np.add.at(g, (rows, tri[:, 1]), u[hit] * inv)
        np.add.at(g, (rows, tri[:, 2]), w[hit] * inv)
    total = g.sum(axis=1)
    lam = g.mean(axis=0) / total.mean()
    # Delta method for the ratio mean(g_i) / mean(total).
    se = (g - lam[None, :] * total[:, None]).std(axis=0) / np.sqrt(directions) / total.mean()
    return lam, se


class PositiveMeanValue(unittest.TestCase):
    def test_agrees_with_a_monte_carlo_quadrature_of_the_visible_part(self):
        rng = np.random.default_rng(7)
        for name in ("l_prism_b", "u_prism_b", "notched_cube", "cross_prism"):
            v, f = read_obj(os.path.join(CAGES, name + ".obj"))
            lo, hi = v.min(axis=0), v.max(axis=0)
            points = []
            while len(points) < 3:
                x = lo + (hi - lo) * rng.random(3)
                if winding(v, f, x) > 0.5:
                    points.append(x)
            points = np.array(points)
            lam, inside, bound = cagebake.positive_mean_value(v, f, points)
            self.assertTrue(inside.all())
            for p, x in enumerate(points):
                ref, se = quadrature(v, f, x, 60000, rng)
                err = np.abs(lam[p] - ref)
                # 20 / M: a weight carried by fewer than ~20 of the M directions (a sliver seen
                # edge-on) is below what the Monte Carlo estimate resolves (its se reads 0).
                self.assertTrue((err <= 5 * se + bound[p] + 20.0 / 60000).all(),
                                "%s point %d: worst |d| / se = %g" % (name, p, np.max(err / np.maximum(se, 1e-300))))

    def test_non_negative_and_partition_of_unity(self):
        rng = np.random.default_rng(3)
        for name in ("comb_thin", "u_thin_base", "blob_star", "l_prism_b"):
            v, f = read_obj(os.path.join(CAGES, name + ".obj"))
            lo, hi = v.min(axis=0), v.max(axis=0)
            x = lo + (hi - lo) * rng.random((400, 3)) * 1.2 - 0.1 * (hi - lo)
            lam, inside, bound = cagebake.positive_mean_value(v, f, x, threads=2)
            self.assertGreaterEqual(lam.min(), 0.0, name)
            self.assertLessEqual(np.abs(lam.sum(axis=1) - 1).max(), 1e-12, name)
            self.assertTrue(((bound >= 0) & (bound < 0.05)).all(), name)

    def test_samples_out_of_range_is_a_value_error(self):
        v, f = read_obj(os.path.join(CAGES, "l_prism_b.obj"))
        with self.assertRaises(ValueError):
            cagebake.positive_mean_value(v, f, v[:1] * 0.5, samples=3)


@unittest.skipUnless(CAGEBAKE, "CAGEBAKE_BIN is not set: the CLI checks need the cagebake binary")
class Cli(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.dir = tempfile.mkdtemp(prefix="cagebake_pmvc_")
        cls.cage = os.path.join(CAGES, "u_prism_b.obj")
        v, f = read_obj(cls.cage)
        rng = np.random.default_rng(5)
        lo, hi = v.min(axis=0), v.max(axis=0)
        pts = [x for x in lo + (hi - lo) * rng.random((600, 3)) if winding(v, f, x) > 0.5][:100]
        cls.points = np.array(pts)
        cls.model = os.path.join(cls.dir, "model.xyz")
        np.savetxt(cls.model, cls.points, fmt="%.17g")
        cls.v, cls.f = v, f

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.dir)

    def cli(self, *args):
        return h.run_cli(*args)

    def test_bind_writes_pmvc_weights_every_reader_takes(self):
        out = os.path.join(self.dir, "w.cbw")
        r = self.cli("bind", self.cage, self.model, "-o", out, "--method", "pmvc", "--pmvc-samples", "4096", "--json")
        self.assertEqual(r.returncode, 0, r.stderr)
        summary = json.loads(r.stdout)
        self.assertEqual(summary["method"], "pmvc")
        self.assertEqual(summary["pmvc_samples"], 4096)
        self.assertGreaterEqual(summary["min_weight"], 0.0)
        w = cagebake_weights.read_weights(out)
        self.assertEqual(w["method"], "pmvc")
        lam, _, _ = cagebake.positive_mean_value(self.v, self.f, self.points, samples=4096)
        np.testing.assert_array_equal(cagebake_weights.dense_vertex_weights(w), lam)
        self.assertEqual(cagebake.read_weights(out).method, "pmvc")
        info = self.cli("info", out, "--json")
        self.assertEqual(info.returncode, 0, info.stderr)
        self.assertIn('"pmvc"', info.stdout)
        posed = os.path.join(self.dir, "posed.obj")
        h.write_obj(posed, self.v * [1.5, 1, 1], self.f)
        deformed = os.path.join(self.dir, "deformed.xyz")
        d = self.cli("deform", out, posed, "-o", deformed)
        self.assertEqual(d.returncode, 0, d.stderr)
        np.testing.assert_allclose(np.loadtxt(deformed), lam @ (self.v * [1.5, 1, 1]), rtol=0, atol=1e-9)
        # verify: positivity and unity. Linear precision holds inside (the first hits cover the
        # whole sphere, so sum W_i (v_i - x) = integral of w dw = 0) though PMVC is not MVC here.
        ver = self.cli("verify", out, "--json")
        self.assertEqual(ver.returncode, 0, ver.stderr)
        self.assertLessEqual(json.loads(ver.stdout)["max_linear_error_relative"], 1e-9)
        mvc, = [cagebake.mean_value(self.v, self.f, self.points)]
        self.assertGreater(np.abs(lam - mvc).sum(axis=1).max(), 0.1)
        # export: every weight >= 0, so the skin needs no clamping.
        mesh = os.path.join(self.dir, "model.obj")
        with open(mesh, "w") as fh:
            for p in self.points:
                fh.write("v %.17g %.17g %.17g\n" % tuple(p))
            fh.write("f 1 2 3\n")
        e = self.cli("export", out, mesh, "-o", os.path.join(self.dir, "skin.glb"))
        self.assertEqual(e.returncode, 0, e.stderr)

    def test_bad_samples_are_usage_errors(self):
        out = os.path.join(self.dir, "bad.cbw")
        for args in (["--method", "pmvc", "--pmvc-samples", "2"], ["--method", "mvc", "--pmvc-samples", "4096"]):
            r = self.cli("bind", self.cage, self.model, "-o", out, *args)
            self.assertEqual(r.returncode, 64, r.stderr)
            self.assertEqual(len(r.stderr.strip().splitlines()), 1, r.stderr)
            self.assertFalse(os.path.exists(out))


if __name__ == "__main__":
    unittest.main(verbosity=2)
