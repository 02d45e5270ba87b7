#!/usr/bin/python3
"""MVC and Green CLI bind throughput on the Ogre (issue 17 bar: >= 15e6 / >= 4e6 point-triangle
pairs per second of wall time, reading and writing included). Not run by CI.

    tests/bench/cli_bind_throughput.py [--bin build/bin/cagebake] [--runs 7] [--threads N]

Per method: min and max wall seconds over the runs, pairs/s at the min, and the --json phase
seconds of the fastest run; then the process start-up (`cagebake --version`). Wall time is
measured around the whole process (fork/exec to exit).
"""
import argparse
import json
import os
import subprocess
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
DATA = os.path.join(HERE, "..", "..", "..", "shared", "data", "qmvc")
PAIRS = 26155 * 232


def timed(cmd):
    t0 = time.perf_counter()
    r = subprocess.run(cmd, capture_output=True, text=True)
    t = time.perf_counter() - t0
    if r.returncode != 0:
        raise SystemExit("%s failed (%d): %s" % (" ".join(cmd), r.returncode, r.stderr))
    return t, r.stdout


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", default=os.path.join(HERE, "..", "..", "build", "bin", "cagebake"))
    ap.add_argument("--runs", type=int, default=7)
    ap.add_argument("--threads", type=int, default=0)
    a = ap.parse_args()
    extra = ["--threads", str(a.threads)] if a.threads else []
    with tempfile.TemporaryDirectory() as out:
        for method in ("mvc", "green"):
            cmd = [a.bin, "bind", os.path.join(DATA, "Ogre_Cage.obj"), os.path.join(DATA, "Ogre.obj"), "-o",
                   os.path.join(out, "x.cbw"), "--method", method, "--json", "--quiet"] + extra
            runs = [timed(cmd) for _ in range(a.runs)]
            best = min(runs, key=lambda r: r[0])
            phases = {k: round(v, 4) for k, v in json.loads(best[1]).items() if k.startswith("seconds")}
            print("%-5s wall min %.3f s, max %.3f s: %.3g pairs/s at the min; fastest run %s" %
                  (method, best[0], max(r[0] for r in runs), PAIRS / best[0], phases))
        start = min(timed([a.bin, "--version"])[0] for _ in range(a.runs))
        print("start-up (cagebake --version): min %.3f s" % start)


if __name__ == "__main__":
    main()
