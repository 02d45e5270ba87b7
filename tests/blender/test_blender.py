#!/usr/bin/env python3
"""Blender 3.4 headless against `cagebake deform` (docs/blender.md, docs/export.md).

  test_blender.py prepare WORK  the fixture: bakes the Ogre's cage at 64 (WORK/ogre64.vdb) and binds
                                the Ogre from it (WORK/ogre.cbw, every weight)
  test_blender.py gltf K WORK   export the Ogre (WORK/ogre.cbw) at K
                                influences (fit) with three poses; Blender imports the .glb
                                (the add-on's importer) and plays each pose's frame; equal to
                                `cagebake deform` of `bind --max-influences K` within 1e-5 x diagonal
  test_blender.py live WORK     the add-on binds the Ogre from WORK/ogre64.vdb and rigs it; the
                                cage object's vertices are moved to each pose; equal to
                                `cagebake deform WORK/ogre.cbw POSE` within 1e-5 x diagonal; prints
                                the bind and rig seconds (a bar, measured: <= 5 s; not asserted)
  test_blender.py cache WORK    `cagebake deform --cache x.pc2` of three poses played by the Mesh
                                Cache modifier: equal to float32(deform -o) within 2 float ulps
  test_blender.py zip WORK      the add-on installed from build/blender/cagebake_blender.zip into
                                a scratch user folder: bake (24), bind, move a cage vertex; equal
                                to `cagebake deform` of the weights it saved
Exit 77 (CTest: skipped) with the reason when blender, the data or the cagebake module is missing.
Environment: CAGEBAKE_BIN, CAGEBAKE_SHARED_DATA, CAGEBAKE_BLENDER_ADDON_DIR (build/blender),
CAGEBAKE_PYTHON_MODULE_DIR (build/python), BLENDER (default: blender on PATH).
"""
import json
import os
import shutil
import subprocess
import sys
import tempfile

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "support"))
from cli_harness import cli, compare, diagonal, shared_data, skip, write_obj  # noqa: E402
import cli_harness  # noqa: E402

TOLERANCE = 1e-5  # x the rest cage's diagonal (issue 16's bar)
BAKE = "ogre64.vdb"  # the fixture's bake of the Ogre's cage


def blender(*args, env=None):
    exe = os.environ.get("BLENDER") or shutil.which("blender")
    cmd = [exe, "-b", "--factory-startup", "--python", os.path.join(HERE, "blender_checks.py"), "--", *args]
    r = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=300)
    if r.returncode != 0:
        sys.exit(f"blender failed ({r.returncode}):\n{r.stdout[-4000:]}\n{r.stderr[-4000:]}")
    return r.stdout


def read_obj(path):
    """Vertices as an (N, 3) array and 0-based faces (cli_harness.read_obj)."""
    verts, faces = cli_harness.read_obj(path)
    return np.array(verts), faces


def deformed(weights, pose, tmp, name):
    out = os.path.join(tmp, name + ".xyz")
    cli("deform", weights, pose, "-o", out, "--quiet")
    return np.loadtxt(out).reshape(-1, 3)


def ogre_poses(qmvc, tmp):
    """The Ogre's rest cage, its posed cage and the rest cage turned 12 degrees about the
    vertical (y) axis through its centre (a pose far from both)."""
    rest, faces = read_obj(os.path.join(qmvc, "Ogre_Cage.obj"))
    a = np.radians(12.0)
    r = np.array([[np.cos(a), 0, np.sin(a)], [0, 1, 0], [-np.sin(a), 0, np.cos(a)]])
    c = rest.mean(axis=0)
    turned = os.path.join(tmp, "Ogre_Cage_Turned.obj")
    write_obj(turned, (rest - c) @ r.T + c, faces)
    return [os.path.join(qmvc, "Ogre_Cage.obj"), os.path.join(qmvc, "Ogre_Cage_Deformed.obj"), turned], diagonal(rest)


def case_gltf(k, work, qmvc, tmp):
    poses, diag = ogre_poses(qmvc, tmp)
    model = os.path.join(qmvc, "Ogre.obj")
    glb = os.path.join(tmp, f"ogre_k{k}.glb")
    cli("export", os.path.join(work, "ogre.cbw"), model, "-o", glb, "--max-influences", str(k), "--influence-choice", "fit",
        "--poses", *poses, "--quiet")
    limited = os.path.join(tmp, f"ogre_k{k}.cbw")
    cli("bind", os.path.join(work, BAKE), model, "-o", limited, "--max-influences", str(k), "--influence-choice", "fit",
        "--quiet")
    frames = list(range(len(poses)))  # keyframe k at time k / 24 s: frame k at Blender's 24 fps
    blender("gltf", os.environ["CAGEBAKE_BLENDER_ADDON_DIR"], glb, json.dumps(frames), tmp)
    ok = all([compare(f"K = {k}, pose {i} ({os.path.basename(p)}) at frame {f}", np.load(os.path.join(tmp, f"pose{i}.npy")),
                      deformed(limited, p, tmp, f"ref{i}"), diag, TOLERANCE) for i, (p, f) in enumerate(zip(poses, frames))])
    return ok


def prepare(qmvc, work):
    """The bake at 64: its bind costs ~0.9 s CPU (at 40: 2.6 s, at 128: 0.4 s but a 3.7 s bake)."""
    os.makedirs(work, exist_ok=True)
    cli("bake", os.path.join(qmvc, "Ogre_Cage.obj"), "-o", os.path.join(work, BAKE), "--resolution", "64", "--quiet")
    cli("bind", os.path.join(work, BAKE), os.path.join(qmvc, "Ogre.obj"), "-o", os.path.join(work, "ogre.cbw"), "--quiet")
    print(f"ok: {work}/{BAKE}, {work}/ogre.cbw")


def case_live(work, qmvc, tmp, bake=None, weights=None):
    """bake / weights: another bake of the Ogre's cage and the CLI's bind from it
    (tests/bench/blender_rig_bench.py); default the fixture's."""
    poses, diag = ogre_poses(qmvc, tmp)
    order = [poses[1], poses[2], poses[0]]
    addon = os.environ["CAGEBAKE_BLENDER_ADDON_DIR"]
    bake = bake or os.path.join(work, BAKE)
    blender("live", addon, bake, os.path.join(qmvc, "Ogre.obj"), os.path.join(qmvc, "Ogre_Cage.obj"),
            json.dumps(order), tmp)
    s = json.load(open(os.path.join(tmp, "summary.json")))
    assert s["bones"] == 118 and s["groups"] == 118 and s["modifiers"] == ["ARMATURE"], s
    print(f"Ogre: bind {s['bind_seconds']:.2f} s (CPU {s['bind_cpu_seconds']:.2f} s, from {os.path.basename(bake)}) + rig "
          f"{s['rig_seconds']:.2f} s (CPU {s['rig_cpu_seconds']:.2f} s); "
          f"pose updates {', '.join(f'{t:.3f}' for t in s['update_seconds'])} s (bar: rig the Ogre <= 5 s, measured)")
    weights = weights or os.path.join(work, "ogre.cbw")
    return all([compare(f"live rig, cage moved to {os.path.basename(p)}", np.load(os.path.join(tmp, f"pose{i}.npy")),
                        deformed(weights, p, tmp, f"ref{i}"), diag, TOLERANCE) for i, p in enumerate(order)])


def case_cache(work, qmvc, tmp):
    poses, diag = ogre_poses(qmvc, tmp)
    weights = os.path.join(work, "ogre.cbw")
    pc2 = os.path.join(tmp, "ogre.pc2")
    cli("deform", weights, *poses, "--cache", pc2, "--quiet")
    frames = list(range(len(poses)))
    blender("cache", os.path.join(qmvc, "Ogre.obj"), pc2, json.dumps(frames), tmp)
    ok = True
    for i, p in enumerate(poses):
        ref = deformed(weights, p, tmp, f"ref{i}").astype(np.float32).astype(np.float64)
        got = np.load(os.path.join(tmp, f"pose{i}.npy"))
        # Float rounding: the cache holds float32(deform); the modifier may blend with the rest
        # position (factor 1), which costs at most an ulp or two of the coordinates.
        ulp = np.spacing(np.abs(ref).astype(np.float32)).astype(np.float64)
        worst = float((np.abs(got - ref) / ulp).max())
        print(f"mesh cache frame {i} ({os.path.basename(p)}): max {worst:.1f} float ulps, "
              f"{float(np.linalg.norm(got - ref, axis=1).max()) / diag:.3g} x diagonal")
        ok = ok and worst <= 2.0
    return ok


def case_zip(work, tmp):
    addon = os.environ["CAGEBAKE_BLENDER_ADDON_DIR"]
    zip_path = os.path.join(addon, "cagebake_blender.zip")
    if not os.path.isfile(zip_path):
        sys.exit(f"{zip_path} is missing: build the target cagebake_blender_addon")
    bar = os.path.join(HERE, "..", "..", "examples", "bar")
    env = dict(os.environ, BLENDER_USER_SCRIPTS=os.path.join(tmp, "user_scripts"),
               BLENDER_USER_CONFIG=os.path.join(tmp, "user_config"))
    blender("zip", zip_path, os.path.join(bar, "bar_cage.obj"), os.path.join(bar, "bar.obj"), tmp, env=env)
    s = json.load(open(os.path.join(tmp, "summary.json")))
    assert s["enabled"] and s["installed_in"].startswith(env["BLENDER_USER_SCRIPTS"]), s
    rest_cage, faces = read_obj(os.path.join(bar, "bar_cage.obj"))
    posed = os.path.join(tmp, "posed_cage.obj")
    write_obj(posed, np.load(os.path.join(tmp, "posed_cage.npy")), faces)
    got, rest = np.load(os.path.join(tmp, "moved.npy")), np.load(os.path.join(tmp, "rest.npy"))
    diag = diagonal(rest_cage)
    moved = float(np.linalg.norm(got - rest, axis=1).max()) / diag
    print(f"installed from {zip_path} into {s['installed_in']}; one cage vertex moved by 0.25: model moved up to {moved:.3g} x diagonal")
    assert moved > 1e-3, "moving a cage vertex did not move the model"
    return compare("zip add-on's rig", got, deformed(os.path.join(tmp, "model.cbw"), posed, tmp, "ref"), diag, TOLERANCE)


def main():
    case = sys.argv[1]
    exe = os.environ.get("BLENDER") or shutil.which("blender")
    if not exe:
        skip("blender is not installed (Debian package blender; scripts/setup.sh installs it)")
    qmvc = shared_data("qmvc")
    if case != "zip" and not os.path.isfile(os.path.join(qmvc, "Ogre.obj")):
        skip(f"shared test data not found: {qmvc}")
    module_dir = os.environ.get("CAGEBAKE_PYTHON_MODULE_DIR", "")
    if case in ("live", "zip") and not (os.path.isdir(module_dir) and any(n.startswith("cagebake.") for n in os.listdir(module_dir))):
        skip(f"the cagebake Python module is not built in '{module_dir}' (python3-dev, pybind11-dev): the add-on needs it")
    os.environ["CAGEBAKE_PYTHONPATH"] = module_dir
    work = sys.argv[-1]
    if case == "prepare":
        return prepare(qmvc, work)
    if case in ("gltf", "live", "cache") and not os.path.isfile(os.path.join(work, "ogre.cbw")):
        sys.exit(f"{work}/ogre.cbw is missing: the fixture (blender_prepare) did not run")
    os.makedirs(work, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=work) as tmp:
        if case == "gltf":
            ok = case_gltf(int(sys.argv[2]), work, qmvc, tmp)
        elif case == "live":
            ok = case_live(work, qmvc, tmp)
        elif case == "cache":
            ok = case_cache(work, qmvc, tmp)
        else:
            ok = case_zip(work, tmp)
    if not ok:
        sys.exit(f"{case}: beyond the tolerance")
    print(f"ok: {case}")


if __name__ == "__main__":
    main()
