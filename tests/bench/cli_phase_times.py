#!/usr/bin/python3
"""Wall, user and system seconds of whole `cagebake` processes, with their --json phase seconds,
for one or more binaries run alternately (so that a change of machine load hits each alike).
Not run by CI; for the issue-17 bars (Ogre bind from its 128 bake <= 0.35 s wall, opening
<= 0.15 s; MVC CLI bind >= 15e6 point-triangle pairs/s).

    tests/bench/cli_phase_times.py [--bin A [--bin B ...]] [--runs 7] [--threads 2]
        [--case bake|mvc|green|version ...] [--bake /tmp/ogre128.vdb]

A binary may be given as LABEL=PATH[:LIBDIR] (LIBDIR goes on LD_LIBRARY_PATH, for a saved copy of
a build: its libraries beat the RUNPATH). `--case bake` needs the Ogre's 128 bake (made with the
first binary when --bake does not exist). Per binary and case: min and max over the runs of wall,
user+sys CPU, and each seconds_* key of --json; the load average before and after.
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
DATA = os.path.normpath(os.path.join(HERE, "..", "..", "..", "shared", "data", "qmvc"))
PAIRS = 26155 * 232


def run(cmd, env):
    t0 = time.perf_counter()
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env)
    _, status, usage = os.wait4(p.pid, 0)
    wall = time.perf_counter() - t0
    out, err = p.stdout.read().decode(), p.stderr.read().decode()
    p.stdout.close()
    p.stderr.close()
    p.returncode = os.waitstatus_to_exitcode(status)
    if p.returncode != 0:
        sys.exit("%s failed (%d): %s" % (" ".join(cmd), p.returncode, err))
    row = {"wall": wall, "cpu": usage.ru_utime + usage.ru_stime, "user": usage.ru_utime, "sys": usage.ru_stime}
    if out.strip().startswith("{"):
        for k, v in json.loads(out).items():
            if k.startswith("seconds"):
                row[k] = v
    return row


def parse_bin(spec):
    label, _, rest = spec.rpartition("=") if "=" in spec else (None, None, spec)
    path, _, libdir = rest.partition(":")
    env = dict(os.environ)
    if libdir:
        env["LD_LIBRARY_PATH"] = libdir + (":" + env["LD_LIBRARY_PATH"] if env.get("LD_LIBRARY_PATH") else "")
    return label or path, path, env


def command(case, binary, bake, out, threads):
    t = ["--threads", str(threads)] if threads else []
    model = os.path.join(DATA, "Ogre.obj")
    if case == "bake":
        return [binary, "bind", bake, model, "-o", os.path.join(out, "x.cbw"), "--json", "--quiet"] + t
    if case in ("mvc", "green"):
        return [binary, "bind", os.path.join(DATA, "Ogre_Cage.obj"), model, "-o", os.path.join(out, "x.cbw"),
                "--method", case, "--json", "--quiet"] + t
    if case == "version":
        return [binary, "--version"]
    sys.exit("unknown case " + case)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", action="append", default=[])
    ap.add_argument("--runs", type=int, default=7)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--case", action="append", default=[])
    ap.add_argument("--bake", default="/tmp/ogre128.vdb")
    a = ap.parse_args()
    bins = [parse_bin(b) for b in (a.bin or [os.path.join(HERE, "..", "..", "build", "bin", "cagebake")])]
    cases = a.case or ["bake", "mvc"]
    if "bake" in cases and not os.path.exists(a.bake):
        subprocess.run([bins[0][1], "bake", os.path.join(DATA, "Ogre_Cage.obj"), "-o", a.bake, "--quiet"],
                       check=True, env=bins[0][2])
    print("load average before: %s" % " ".join(open("/proc/loadavg").read().split()[:3]))
    with tempfile.TemporaryDirectory() as out:
        for case in cases:
            rows = {label: [] for label, _, _ in bins}
            for _ in range(a.runs):
                for label, path, env in bins:
                    rows[label].append(run(command(case, path, a.bake, out, a.threads), env))
            for label, _, _ in bins:
                r = rows[label]
                keys = ["wall", "cpu", "user", "sys"] + sorted(k for k in r[0] if k.startswith("seconds"))
                parts = ["%s %.3f-%.3f" % (k.replace("seconds_", "").replace("seconds", "bind"),
                                           min(x[k] for x in r), max(x[k] for x in r)) for k in keys]
                extra = ""
                if case in ("mvc", "green"):
                    extra = " | %.3g pairs/s at the min wall" % (PAIRS / min(x["wall"] for x in r))
                print("%-7s %-12s %s%s" % (case, label, ", ".join(parts), extra))
    print("load average after: %s" % " ".join(open("/proc/loadavg").read().split()[:3]))


if __name__ == "__main__":
    main()
