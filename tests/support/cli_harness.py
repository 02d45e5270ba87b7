"""What the Python test scripts share (tests/blender, tests/export, tests/python): the skip
convention, the cagebake CLI runner, the shared data folder, OBJ files and the comparison of
deformed positions. Plain Python (numpy only where positions are compared), so it also runs
inside Blender (tests/blender/blender_checks.py).

    sys.path.insert(0, os.path.join(HERE, "..", "support"))
    import cli_harness as h
    h.skip("node is not installed")     # prints SKIPPED: ..., exit 77 (CTest: skipped)
    out = h.cli("info", "x.vdb")         # stdout; a failure exits with cagebake's stderr
"""
import os
import subprocess
import sys

SKIP = 77  # the exit code CTest's SKIP_RETURN_CODE marks as skipped
ROOT = os.path.abspath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))


def skip(why):
    """Ends the test as skipped, saying what is missing."""
    print(f"SKIPPED: {why}")
    sys.exit(SKIP)


def cagebake_bin():
    """The CLI under test ($CAGEBAKE_BIN, "" when unset)."""
    return os.environ.get("CAGEBAKE_BIN", "")


def run_cli(*args):
    """`cagebake ARGS...` as a finished process (stdout and stderr as text), whatever its exit."""
    return subprocess.run([cagebake_bin()] + [str(a) for a in args], capture_output=True, text=True)


def cli(*args):
    """`cagebake ARGS...`'s stdout; exits the test (failed) with its stderr when it fails."""
    r = run_cli(*args)
    if r.returncode != 0:
        sys.exit(f"cagebake {' '.join(str(a) for a in args)} failed ({r.returncode}): {r.stderr}")
    return r.stdout


def shared_data(*parts):
    """A path in the shared test data ($CAGEBAKE_SHARED_DATA, default ../shared/data beside the checkout)."""
    return os.path.join(os.environ.get("CAGEBAKE_SHARED_DATA", os.path.join(ROOT, "..", "shared", "data")), *parts)


def read_obj(path):
    """An OBJ file's vertices ([x, y, z] floats, file order) and polygon faces (0-based vertex
    indices, texture and normal indices dropped)."""
    verts, faces = [], []
    with open(path) as f:
        for line in f:
            t = line.split()
            if not t:
                continue
            if t[0] == "v":
                verts.append([float(x) for x in t[1:4]])
            elif t[0] == "f":
                faces.append([int(x.split("/")[0]) - 1 for x in t[1:]])
    return verts, faces


def fan_triangles(faces):
    """Each polygon (0-based) as the fan of triangles from its first vertex."""
    return [[f[0], f[k], f[k + 1]] for f in faces for k in range(1, len(f) - 1)]


def write_obj(path, verts, faces):
    """Vertices (any 3-sequences) with 17 significant digits and 0-based polygon faces."""
    with open(path, "w") as f:
        for v in verts:
            f.write("v %.17g %.17g %.17g\n" % tuple(v))
        for face in faces:
            f.write("f " + " ".join(str(int(i) + 1) for i in face) + "\n")


def diagonal(verts):
    """The bounding-box diagonal of (N, 3) positions."""
    import numpy as np
    verts = np.asarray(verts, dtype=np.float64)
    return float(np.linalg.norm(verts.max(axis=0) - verts.min(axis=0)))


def compare(label, got, ref, diag, tolerance):
    """Whether the largest distance between matching rows of got and ref is within tolerance x
    diag; prints it with the label."""
    import numpy as np
    assert got.shape == ref.shape, (label, got.shape, ref.shape)
    err = float(np.linalg.norm(got - ref, axis=1).max()) / diag
    print(f"{label}: max distance {err:.3g} x diagonal (bar {tolerance:g})")
    return err <= tolerance
