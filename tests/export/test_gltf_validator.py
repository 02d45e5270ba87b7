#!/usr/bin/env python3
"""The Khronos glTF validator on `cagebake export`'s files: 0 errors and 0 warnings.

  test_gltf_validator.py prepare-ogre WORK   bake the Ogre's cage at 40, bind the Ogre (WORK/ogre.cbw)
  test_gltf_validator.py ogre K WORK         the Ogre (118 joints) from WORK/ogre.cbw
  test_gltf_validator.py big-cage K WORK     the WireSphere cage split three times (386 joints),
                                             a 2,000-vertex sphere inside it, mean value

Each case exports K influences in float / unorm8 / unorm16, without and with an animation (the
posed cage), .glb and .gltf alternately, and validates every file. Exit 77 (CTest: skipped)
with a message saying what is missing when node, the validator (scripts/setup.sh installs it
into tools/node/) or ../shared/data/qmvc is absent.
Environment: CAGEBAKE_BIN (the CLI), CAGEBAKE_GLTF_VALIDATOR_DIR (where node_modules is),
CAGEBAKE_SHARED_DATA.
"""
import json
import os
import shutil
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "support"))
from cli_harness import cli as run, fan_triangles, read_obj, shared_data, skip, write_obj  # noqa: E402


def split_triangles(verts, faces):
    """Fan-triangulates, then splits every triangle into 4 at its edge midpoints (the surface is
    unchanged). Deterministic: midpoints numbered in the order their edges are met."""
    tris = fan_triangles(faces)
    verts = list(verts)
    mid = {}

    def m(a, b):
        key = (min(a, b), max(a, b))
        if key not in mid:
            mid[key] = len(verts)
            verts.append(tuple((verts[a][k] + verts[b][k]) / 2 for k in range(3)))
        return mid[key]

    out = []
    for a, b, c in tris:
        ab, bc, ca = m(a, b), m(b, c), m(c, a)
        out += [(a, ab, ca), (ab, b, bc), (ca, bc, c), (ab, bc, ca)]
    return verts, out


def sphere_model(path, centre, radius, rings=40, segments=50):
    """A latitude-longitude sphere: quads (triangles at the poles), rings x segments + 2 vertices."""
    import math
    verts = [(centre[0], centre[1], centre[2] + radius)]
    for i in range(1, rings + 1):
        t = math.pi * i / (rings + 1)
        for j in range(segments):
            p = 2 * math.pi * j / segments
            verts.append((centre[0] + radius * math.sin(t) * math.cos(p), centre[1] + radius * math.sin(t) * math.sin(p),
                          centre[2] + radius * math.cos(t)))
    verts.append((centre[0], centre[1], centre[2] - radius))
    faces = []
    ring = lambda i, j: 1 + (i - 1) * segments + j % segments
    for j in range(segments):
        faces.append((0, ring(1, j), ring(1, j + 1)))
        faces.append((len(verts) - 1, ring(rings, j + 1), ring(rings, j)))
    for i in range(1, rings):
        for j in range(segments):
            faces.append((ring(i, j), ring(i + 1, j), ring(i + 1, j + 1), ring(i, j + 1)))
    write_obj(path, verts, faces)


def big_cage(qmvc, work):
    rest, faces = read_obj(os.path.join(qmvc, "WireSphere_Cage.obj"))
    posed, posed_faces = read_obj(os.path.join(qmvc, "WireSphere_Cage_Deformed.obj"))
    assert faces == posed_faces
    tris = faces
    for _ in range(3):
        rest2, tris2 = split_triangles(rest, tris)
        posed, _ = split_triangles(posed, tris)
        rest, tris = rest2, tris2
    assert len(rest) >= 300, len(rest)
    cage, pose = os.path.join(work, "cage386.obj"), os.path.join(work, "cage386_posed.obj")
    write_obj(cage, rest, tris)
    write_obj(pose, posed, tris)
    lo = [min(v[k] for v in rest) for k in range(3)]
    hi = [max(v[k] for v in rest) for k in range(3)]
    model = os.path.join(work, "sphere.obj")
    sphere_model(model, [(a + b) / 2 for a, b in zip(lo, hi)], 0.4 * min(b - a for a, b in zip(lo, hi)))
    weights = os.path.join(work, "sphere.cbw")
    run("bind", cage, model, "-o", weights, "--method", "mvc", "--quiet")
    return weights, model, pose, len(rest)


def ogre_inputs(qmvc, work):
    return os.path.join(work, "ogre.cbw"), os.path.join(qmvc, "Ogre.obj"), os.path.join(qmvc, "Ogre_Cage_Deformed.obj")


def prepare_ogre(qmvc, work):
    os.makedirs(work, exist_ok=True)
    weights, model, _ = ogre_inputs(qmvc, work)
    bake = os.path.join(work, "ogre40.vdb")
    run("bake", os.path.join(qmvc, "Ogre_Cage.obj"), "-o", bake, "--resolution", "40", "--quiet")
    run("bind", bake, model, "-o", weights, "--quiet")
    print(f"ok: {weights}")


def main():
    case = sys.argv[1]
    qmvc = shared_data("qmvc")
    if not os.path.isfile(os.path.join(qmvc, "Ogre_Cage.obj")):
        skip(f"shared test data not found: {qmvc}")
    if case == "prepare-ogre":
        return prepare_ogre(qmvc, sys.argv[2])
    k, work = int(sys.argv[2]), sys.argv[3]
    node = shutil.which("node")
    if not node:
        skip("node is not installed (scripts/setup.sh needs node and npm for the glTF validator)")
    vdir = os.environ.get("CAGEBAKE_GLTF_VALIDATOR_DIR", os.path.join(HERE, "..", "..", "tools", "node"))
    if not os.path.isfile(os.path.join(vdir, "node_modules", "gltf-validator", "package.json")):
        skip(f"the Khronos glTF validator is not installed in {vdir} (run scripts/setup.sh)")
    os.makedirs(work, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=work) as tmp:
        if case == "ogre":
            weights, model, pose = ogre_inputs(qmvc, work)
            if not os.path.isfile(weights):
                sys.exit(f"{weights} is missing: the prepare-ogre fixture did not run")
            joints = 118
        else:
            weights, model, pose, joints = big_cage(qmvc, tmp)
        files = []
        for fmt in ("float", "unorm8", "unorm16"):
            for animated in (False, True):
                ext = "glb" if (len(files) % 2 == 0) else "gltf"
                out = os.path.join(tmp, f"{case}_k{k}_{fmt}_{'anim' if animated else 'rest'}.{ext}")
                args = ["export", weights, model, "-o", out, "--max-influences", str(k), "--weights-format", fmt, "--json"]
                if animated:
                    args += ["--poses", pose]
                summary = json.loads(run(*args))
                assert summary["joints"] == joints, summary
                assert summary["influence_sets"] == (k + 3) // 4, summary
                files.append(out)
        r = subprocess.run([node, os.path.join(HERE, "validate_gltf.js"), vdir, *files], capture_output=True, text=True)
        if r.returncode != 0:
            sys.exit(f"validator failed to run: {r.stderr}")
        reports = [json.loads(line) for line in r.stdout.splitlines() if line.strip()]
        assert len(reports) == len(files), r.stdout
        bad = [rep for rep in reports if rep["errors"] or rep["warnings"]]
        for rep in reports:
            print(f"{os.path.basename(rep['file'])}: {rep['errors']} errors, {rep['warnings']} warnings, "
                  f"{rep['infos']} infos, {rep['hints']} hints")
        if bad:
            for rep in bad:
                print(json.dumps(rep, indent=1))
            sys.exit(f"{len(bad)} of {len(files)} files have validator errors or warnings")
        print(f"ok: {len(files)} files, {joints} joints, K = {k}, 0 errors, 0 warnings")


if __name__ == "__main__":
    main()
