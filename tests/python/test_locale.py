#!/usr/bin/python3
"""Locale independence of the `cagebake` module (docs/formats.md "Numbers as text").

A host process that sets a German locale (locale.setlocale(LC_ALL, 'de_DE.UTF-8'), then
`import cagebake`) must read and write meshes, bakes and weights with the same results and
the same bytes as under "C". The German half runs in a child process of this script
(`--german OUT_DIR`), which sets the locale before importing cagebake, as such a host does;
the parent, in the C locale, does the same work and compares.

Exit 77 (CTest: skipped, with the reason printed) when de_DE.UTF-8 is not installed;
scripts/setup.sh generates it.

    CAGEBAKE_BIN=build/bin/cagebake PYTHONPATH=build/python:python /usr/bin/python3 tests/python/test_locale.py
"""

import json
import locale
import os
import shutil
import subprocess
import sys
import tempfile
import warnings

GERMAN = "de_DE.UTF-8"
SKIP = 77

BOX = [[0.0, 0.0, -1.0], [2.0, 0.0, -1.0], [2.0, 1.5, -1.0], [0.0, 1.5, -1.0],
       [0.0, 0.0, 1.5], [2.0, 0.0, 1.5], [2.0, 1.5, 1.5], [0.0, 1.5, 1.5]]
QUADS = [[0, 3, 2, 1], [4, 5, 6, 7], [0, 1, 5, 4], [3, 7, 6, 2], [0, 4, 7, 3], [1, 2, 6, 5]]
POINTS = [[0.1, 0.2, 0.3], [1.9, 1.4, 1.4], [1.0, 0.75, 0.25], [0.123456789012345, 0.3333333333333333, -0.9]]


def work(cagebake, np, inputs, out):
    """Everything the test compares: files written into `out`, values returned."""
    results = {}
    points, faces = cagebake.load_mesh(os.path.join(inputs, "box.obj"))
    results["mesh_points"] = points.tolist()
    results["mesh_faces"] = [f.tolist() for f in faces]
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        counted, _ = cagebake.load_mesh(os.path.join(inputs, "counted.obj"))
    results["counted_points"] = counted.tolist()
    results["counted_warnings"] = [str(w.message) for w in caught]
    for ext in ("obj", "off", "xyz", "ply"):
        cagebake.save_mesh(os.path.join(out, "saved." + ext), np.array(POINTS) * 1.5, [[0, 1, 2], [1, 3, 2]])
    bake = cagebake.open_bake(os.path.join(inputs, "box.vdb"))
    results["bake_cage"] = np.asarray(bake.cage_vertices).tolist()
    w = cagebake.bind(bake, np.array(POINTS))
    results["bind_dense"] = w.dense().tolist()
    w.save(os.path.join(out, "bound.cbw"))
    w.save(os.path.join(out, "bound.csv"))
    results["read_weights"] = cagebake.read_weights(os.path.join(inputs, "mvc.cbw")).dense().tolist()
    return results


def german_child(inputs, out):
    try:
        locale.setlocale(locale.LC_ALL, GERMAN)
    except locale.Error:
        return SKIP
    if locale.format_string("%.1f", 1.5) != "1,5":
        print("de_DE.UTF-8 is set but does not write a decimal comma", file=sys.stderr)
        return 1
    import numpy as np
    import cagebake  # after setlocale, as a host process would
    with open(os.path.join(out, "results.json"), "w") as f:
        json.dump(work(cagebake, np, inputs, out), f)
    return 0


def main():
    if len(sys.argv) == 4 and sys.argv[1] == "--german":
        return german_child(sys.argv[2], sys.argv[3])
    try:
        locale.setlocale(locale.LC_ALL, GERMAN)
        locale.setlocale(locale.LC_ALL, "C")
    except locale.Error:
        print("SKIPPED: locale %s is not installed (scripts/setup.sh generates it with localedef); "
              "the locale-independence test did not run" % GERMAN)
        return SKIP
    import numpy as np
    import cagebake
    cli = os.environ.get("CAGEBAKE_BIN", "")
    if not cli:
        print("CAGEBAKE_BIN is not set", file=sys.stderr)
        return 1
    top = tempfile.mkdtemp(prefix="cagebake-locale-")
    try:
        inputs, c_out, de_out = (os.path.join(top, d) for d in ("in", "c", "de"))
        for d in (inputs, c_out, de_out):
            os.makedirs(d)
        cagebake.save_mesh(os.path.join(inputs, "box.obj"), np.array(BOX), QUADS)
        body = open(os.path.join(inputs, "box.obj")).read()
        with open(os.path.join(inputs, "counted.obj"), "w") as f:  # an OFF-style count line after the first comment
            f.write(body.replace("\n", "\n8 6 0\n", 1))
        subprocess.run([cli, "bake", os.path.join(inputs, "box.obj"), "-o", os.path.join(inputs, "box.vdb"),
                        "--resolution", "12", "--quiet"], check=True)
        subprocess.run([cli, "bind", os.path.join(inputs, "box.obj"), os.path.join(inputs, "box.obj"), "-o",
                        os.path.join(inputs, "mvc.cbw"), "--method", "mvc", "--quiet"], check=True)
        c = work(cagebake, np, inputs, c_out)
        child = subprocess.run([sys.executable, os.path.abspath(__file__), "--german", inputs, de_out])
        if child.returncode == SKIP:
            print("SKIPPED: the child could not set %s" % GERMAN)
            return SKIP
        if child.returncode != 0:
            print("FAILED: the German child exited %d" % child.returncode)
            return 1
        de = json.load(open(os.path.join(de_out, "results.json")))
        failures = []
        for key in c:
            if c[key] != de[key]:
                failures.append("%s differs: C %r, German %r" % (key, str(c[key])[:200], str(de[key])[:200]))
        for name in sorted(os.listdir(c_out)):
            if open(os.path.join(c_out, name), "rb").read() != open(os.path.join(de_out, name), "rb").read():
                failures.append("%s: the bytes written under %s differ from those under C" % (name, GERMAN))
        if len(c["counted_warnings"]) != 1 or "skipped 1 statement" not in c["counted_warnings"][0]:
            failures.append("load_mesh of the count-line OBJ: expected one warning, got %r" % c["counted_warnings"])
        if c["counted_points"] != c["mesh_points"]:
            failures.append("the count-line OBJ read other points")
        if not os.path.exists(os.path.join(c_out, "saved.obj")) or "," in open(os.path.join(de_out, "saved.obj")).read():
            failures.append("saved.obj missing or written with a decimal comma")
        for f in failures:
            print("FAILED:", f)
        if not failures:
            print("ok: %d values and %d files equal under C and %s" % (len(c), len(os.listdir(c_out)), GERMAN))
        return 1 if failures else 0
    finally:
        shutil.rmtree(top, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
