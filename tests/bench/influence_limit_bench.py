#!/usr/bin/env python3
"""What limiting influences costs, and what the fit buys over top-K renormalisation.

For each ../shared/data/qmvc model: bake its cage at 128 (kept in OUT between runs), bind the
model from the bake, then `cagebake export --max-influences K --poses <name>_Cage_Deformed.obj
--json` for K = 4, 8, 16, which reports, in the same run, the max and RMS distance between the
K-influence and the full deformation (x cage diagonal) for the fit (what export writes) and for
top-K renormalisation; and with --influence-choice auto (per vertex the smaller of the two over
the same pose: in-sample). Then the Ogre's export (K = 4, float, no poses: the test pose) timed
REPEAT times: min and range of the wall seconds.

  tests/bench/influence_limit_bench.py [--cagebake build/bin/cagebake] [--out /tmp/cagebake_influence_bench] [--repeat 5]
"""
import argparse
import json
import os
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
QMVC = os.path.normpath(os.path.join(HERE, "..", "..", "..", "shared", "data", "qmvc"))
MODELS = ["Ogre", "ManHead", "SpikyBox", "WireSphere"]


def run(cagebake, *args):
    r = subprocess.run([cagebake, *args], capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit(f"cagebake {' '.join(args)}: exit {r.returncode}: {r.stderr}")
    return r.stdout


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--cagebake", default=os.path.join(HERE, "..", "..", "build", "bin", "cagebake"))
    ap.add_argument("--out", default="/tmp/cagebake_influence_bench")
    ap.add_argument("--repeat", type=int, default=5)
    a = ap.parse_args()
    if not os.path.isdir(QMVC):
        sys.exit(f"shared test data not found: {QMVC}")
    os.makedirs(a.out, exist_ok=True)
    print(f"{'model':<11} {'K':>3} {'fit max':>10} {'fit rms':>10} {'top-K max':>10} {'top-K rms':>10} {'max gain':>9}"
          f" {'auto max':>10} {'auto rms':>10}")
    for name in MODELS:
        bake = os.path.join(a.out, f"{name}128.vdb")
        weights = os.path.join(a.out, f"{name}.cbw")
        model = os.path.join(QMVC, f"{name}.obj")
        if not os.path.isfile(bake):
            run(a.cagebake, "bake", os.path.join(QMVC, f"{name}_Cage.obj"), "-o", bake, "--resolution", "128", "--quiet")
        if not os.path.isfile(weights):
            run(a.cagebake, "bind", bake, model, "-o", weights, "--quiet")
        for k in (4, 8, 16):
            out = os.path.join(a.out, f"{name}_k{k}.glb")
            j = json.loads(run(a.cagebake, "export", weights, model, "-o", out, "--max-influences", str(k), "--influence-choice", "fit",
                               "--poses", os.path.join(QMVC, f"{name}_Cage_Deformed.obj"), "--json"))
            t = j["truncation"]
            auto = json.loads(run(a.cagebake, "export", weights, model, "-o", out, "--max-influences", str(k),
                                  "--poses", os.path.join(QMVC, f"{name}_Cage_Deformed.obj"),
                                  "--influence-choice", "per-vertex", "--json"))["truncation"]
            gain = t["top_k_max_relative"] / t["max_relative"] if t["max_relative"] > 0 else float("nan")
            print(f"{name:<11} {k:>3} {t['max_relative']:>10.3e} {t['rms_relative']:>10.3e} "
                  f"{t['top_k_max_relative']:>10.3e} {t['top_k_rms_relative']:>10.3e} {gain:>8.2f}x"
                  f" {auto['max_relative']:>10.3e} {auto['rms_relative']:>10.3e}"
                  + ("" if j["rows_truncated"] else "   (no row has more than K weights)"))
    weights, model = os.path.join(a.out, "Ogre.cbw"), os.path.join(QMVC, "Ogre.obj")
    walls = []
    for _ in range(a.repeat):
        start = time.perf_counter()
        run(a.cagebake, "export", weights, model, "-o", os.path.join(a.out, "ogre_time.glb"), "--quiet")
        walls.append(time.perf_counter() - start)
    load = os.getloadavg()[0]
    print(f"Ogre export (K = 4, float, test pose): wall min {min(walls):.3f} s, range {min(walls):.3f}-{max(walls):.3f} s "
          f"over {a.repeat} runs (load average {load:.1f}; bar 0.5 s)")


if __name__ == "__main__":
    main()
