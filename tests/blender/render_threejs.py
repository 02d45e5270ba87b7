#!/usr/bin/env python3
"""three.js (npm `three`, tools/node/) in headless Chromium plays `cagebake export`'s animation.

  render_threejs.py WORK    the Ogre (WORK/ogre.cbw and WORK/ogre64.vdb, the blender_prepare
                            fixture) exported at K = 4 (three.js reads only JOINTS_0/WEIGHTS_0)
                            with the poses rest -> Ogre_Cage_Deformed; render_threejs.html
                            loads it (GLTFLoader), sets the first and the last keyframe and
                            renders each (480 x 480, MeshNormalMaterial)

Checks: (1) three.js's skinned vertices (applyBoneTransform, float32) at the last keyframe equal
`cagebake deform` of `bind --max-influences 4` within 1e-5 x diagonal, and at the first the rest
model; (2) the pictures are not empty: 2-80% of the pixels differ from the background, and the
posed picture differs from the rest one in >= 0.5% of the pixels (the animation played). The PNGs
are kept in $CAGEBAKE_ARTEFACTS (default WORK/artefacts): threejs_ogre_rest.png, threejs_ogre_posed.png.
Exit 77 (skipped) with the reason without chromium, three (scripts/setup.sh) or the data.
"""
import base64
import functools
import http.server
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import threading
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import test_blender as tb  # noqa: E402  (cli, read_obj, diagonal, deformed)

SIZE = 480


class QuietHandler(http.server.SimpleHTTPRequestHandler):
    def log_message(self, *_):
        pass


def serve(folder):
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), functools.partial(QuietHandler, directory=folder))
    threading.Thread(target=server.serve_forever, daemon=True).start()
    return server


def render(chromium, url, tmp):
    cmd = [chromium, "--headless", "--no-sandbox", "--no-first-run", "--disable-gpu-sandbox", "--use-angle=swiftshader",
           "--enable-unsafe-swiftshader", "--ignore-gpu-blocklist", f"--user-data-dir={os.path.join(tmp, 'profile')}",
           "--virtual-time-budget=5000", "--run-all-compositor-stages-before-draw", "--dump-dom", url]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=150)
    m = re.search(r'<pre id="result">(.*?)</pre>', r.stdout, re.S)
    if not m:
        sys.exit(f"chromium printed no result ({r.returncode}):\n{r.stdout[-2000:]}\n{r.stderr[-3000:]}")
    text = m.group(1).replace("&quot;", '"').replace("&lt;", "<").replace("&gt;", ">").replace("&amp;", "&")
    if text == "pending":
        sys.exit(f"the page did not finish within the virtual time budget:\n{r.stderr[-3000:]}")
    result = json.loads(text)
    if not result["ok"]:
        sys.exit(f"three.js failed: {result['error']}")
    return result


def main():
    work = sys.argv[1]
    chromium = shutil.which("chromium")
    if not chromium:
        tb.skip("chromium is not installed (Debian package chromium; scripts/setup.sh installs it)")
    three = os.path.join(os.environ.get("CAGEBAKE_NODE_DIR", os.path.join(HERE, "..", "..", "tools", "node")), "node_modules", "three")
    if not os.path.isfile(os.path.join(three, "build", "three.module.js")):
        tb.skip(f"three.js is not installed in {three} (run scripts/setup.sh; needs npm)")
    qmvc = tb.shared_data("qmvc")
    if not os.path.isfile(os.path.join(qmvc, "Ogre.obj")):
        tb.skip(f"shared test data not found: {qmvc}")
    if not os.path.isfile(os.path.join(work, "ogre.cbw")):
        sys.exit(f"{work}/ogre.cbw is missing: the fixture (blender_prepare) did not run")
    artefacts = os.environ.get("CAGEBAKE_ARTEFACTS") or os.path.join(work, "artefacts")
    os.makedirs(artefacts, exist_ok=True)
    model = os.path.join(qmvc, "Ogre.obj")
    rest_cage, posed_cage = os.path.join(qmvc, "Ogre_Cage.obj"), os.path.join(qmvc, "Ogre_Cage_Deformed.obj")
    with tempfile.TemporaryDirectory(dir=work) as tmp:
        site = os.path.join(tmp, "site")
        os.makedirs(site)
        shutil.copy(os.path.join(HERE, "render_threejs.html"), os.path.join(site, "index.html"))
        os.symlink(os.path.abspath(three), os.path.join(site, "three"))
        tb.cli("export", os.path.join(work, "ogre.cbw"), model, "-o", os.path.join(site, "model.glb"), "--max-influences", "4",
               "--influence-choice", "fit", "--poses", rest_cage, posed_cage, "--quiet")
        limited = os.path.join(tmp, "ogre_k4.cbw")
        tb.cli("bind", os.path.join(work, tb.BAKE), model, "-o", limited, "--max-influences", "4", "--influence-choice", "fit", "--quiet")
        server = serve(site)
        t = time.perf_counter()
        try:
            result = render(chromium, f"http://127.0.0.1:{server.server_address[1]}/index.html", tmp)
        finally:
            server.shutdown()
        chromium_seconds = time.perf_counter() - t
        rest_model, _ = tb.read_obj(model)
        diag = tb.diagonal(tb.read_obj(rest_cage)[0])
        refs = [rest_model, tb.deformed(limited, posed_cage, tmp, "ref")]
    print(f"three.js r{result['three']}, {result['renderer']}: {result['joints']} joints, animation {result['duration']:.4f} s; "
          f"chromium ran {chromium_seconds:.1f} s")
    ok = True
    pictures = []
    for name, frame, ref in zip(("rest", "posed"), result["frames"], refs):
        skinned = np.frombuffer(base64.b64decode(frame["skinned"]), dtype=np.float32).astype(np.float64).reshape(-1, 3)
        ok = tb.compare(f"three.js skinned vertices at t = {frame['time']:.4f} s ({name})", skinned, ref, diag, tb.TOLERANCE) and ok
        png = os.path.join(artefacts, f"threejs_ogre_{name}.png")
        with open(png, "wb") as f:
            f.write(base64.b64decode(frame["png"].split(",", 1)[1]))
        pixels = np.frombuffer(base64.b64decode(frame["pixels"]), dtype=np.uint8).reshape(SIZE, SIZE, 4)[:, :, :3].astype(int)
        pictures.append(pixels)
        fraction = frame["covered"] / SIZE ** 2
        print(f"{name}: {100 * fraction:.1f}% of the pixels show the model -> {png}")
        if not 0.02 <= fraction <= 0.8:
            print(f"{name}: the picture is empty or all model ({100 * fraction:.1f}%; expected 2-80%)")
            ok = False
    changed = float((np.abs(pictures[0] - pictures[1]).sum(axis=2) > 12).mean())
    print(f"posed vs rest picture: {100 * changed:.1f}% of the pixels changed (>= 0.5%: the animation played)")
    ok = ok and changed >= 0.005
    if not ok:
        sys.exit("three.js render check failed")
    print("ok: three.js")


if __name__ == "__main__":
    main()
