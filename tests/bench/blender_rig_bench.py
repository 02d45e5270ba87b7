#!/usr/bin/env python3
"""How long the Blender add-on takes to rig the Ogre (bar: <= 5 s), and that the rig is exact.

Bakes the Ogre's cage at RESOLUTION (default 128, kept in OUT), binds it with the CLI (the
reference), then runs tests/blender/test_blender.py's live case REPEAT times: Blender binds the
Ogre from the bake through the add-on (bind seconds), builds the armature, the 118 vertex groups
and the modifier (rig seconds), moves the cage object's vertices to three poses and checks each
against `cagebake deform` (1e-5 x diagonal). Prints each run's figures and the load average.

  tests/bench/blender_rig_bench.py [--resolution 128] [--repeat 3] [--out /tmp/cagebake_blender_rig]
"""
import argparse
import contextlib
import io
import os
import re
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))
sys.path.insert(0, os.path.join(ROOT, "tests", "blender"))
import test_blender as tb  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--resolution", type=int, default=128)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--out", default="/tmp/cagebake_blender_rig")
    a = ap.parse_args()
    build = os.path.join(ROOT, "build")
    os.environ.setdefault("CAGEBAKE_BIN", os.path.join(build, "bin", "cagebake"))
    os.environ.setdefault("CAGEBAKE_BLENDER_ADDON_DIR", os.path.join(build, "blender"))
    os.environ["CAGEBAKE_PYTHONPATH"] = os.path.join(build, "python")
    qmvc = os.path.join(ROOT, "..", "shared", "data", "qmvc")
    os.makedirs(a.out, exist_ok=True)
    bake = os.path.join(a.out, f"ogre{a.resolution}.vdb")
    weights = os.path.join(a.out, f"ogre{a.resolution}.cbw")
    if not os.path.isfile(bake):
        tb.cli("bake", os.path.join(qmvc, "Ogre_Cage.obj"), "-o", bake, "--resolution", str(a.resolution), "--quiet")
    tb.cli("bind", bake, os.path.join(qmvc, "Ogre.obj"), "-o", weights, "--quiet")
    for run in range(a.repeat):
        with tempfile.TemporaryDirectory(dir=a.out) as tmp:
            text = io.StringIO()
            with contextlib.redirect_stdout(text):
                ok = tb.case_live(a.out, qmvc, tmp, bake=bake, weights=weights)
            line = next(l for l in text.getvalue().splitlines() if l.startswith("Ogre:"))
            worst = max(float(x) for x in re.findall(r"max distance ([0-9.e+-]+)", text.getvalue()))
            print(f"run {run + 1}: {line}; worst pose {worst:.3g} x diagonal{'' if ok else ' (FAILED)'}; "
                  f"load {os.getloadavg()[0]:.1f}", flush=True)


if __name__ == "__main__":
    main()
