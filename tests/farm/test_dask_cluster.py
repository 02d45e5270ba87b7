#!/usr/bin/python3
"""A real Dask cluster on 127.0.0.1 (docs/farm.md): dask-scheduler and two dask-worker processes
started and stopped by this test.

  1. python3 -m cagebake.farm bake on the cluster is cmp-identical to the whole bake;
  2. python3 -m cagebake.farm nightly of a two-entry manifest gives the figures, checks and exit
     code of run_nightly.py on one machine;
  3. a worker killed by its pid during a part: the part is retried on the other worker and the
     result is still cmp-identical;
  4. a worker killed by its pid during a nightly entry's cagebake step: that cagebake dies with
     it (no orphan), the entry is retried on a new worker, the results are still step 2's;
  5. no process and no temporary file is left behind.
Exit 77 (skipped) with a message when Dask (python3-distributed) is missing.
Env: CAGEBAKE_BIN, CAGEBAKE_DATA, PYTHONPATH with python/ (for cagebake.farm).
"""
import filecmp
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time

BIN = os.path.abspath(os.environ.get("CAGEBAKE_BIN", "build/bin/cagebake"))
HERE = os.path.dirname(os.path.abspath(__file__))
SOURCE = os.path.dirname(os.path.dirname(HERE))
DATA = os.environ.get("CAGEBAKE_DATA", os.path.join(SOURCE, "..", "shared", "data"))
QMVC = os.path.join(DATA, "qmvc")
failures = []
procs = []


T0 = time.time()


def check(ok, what):
    print(("ok   " if ok else "FAIL ") + what + "  [%.1f s]" % (time.time() - T0), flush=True)
    if not ok:
        failures.append(what)


def free_port():
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    return port


def children(pid):
    """Pids whose parent is pid."""
    out = []
    for d in os.listdir("/proc"):
        if d.isdigit():
            try:
                stat = open("/proc/%s/stat" % d).read()
                if int(stat.rsplit(")", 1)[1].split()[1]) == pid:
                    out.append(int(d))
            except (OSError, IndexError, ValueError):
                pass
    return out


def descendants(pid):
    out, todo = [], [pid]
    while todo:
        kids = children(todo.pop())
        out += kids
        todo += kids
    return out


def comm(pid):
    try:
        return open("/proc/%d/comm" % pid).read().strip()
    except OSError:
        return ""


def running_cagebake(pid):
    """pid is a cagebake that has not exited. An exited orphan stays a zombie (state Z) until
    init reaps it, which here (a VM whose pid 1 reaps lazily) was measured to take over 0.6 s:
    a zombie has ended, so it does not count."""
    try:
        stat = open("/proc/%d/stat" % pid).read()
    except OSError:
        return False
    return stat[stat.rindex(")") + 2:].split()[0] != "Z" and comm(pid) == "cagebake"


def start_worker(tmp, addr, k, log):
    w = subprocess.Popen(["/usr/bin/dask-worker", addr, "--nthreads", "1", "--no-nanny", "--name", "w%d" % k,
                          "--dashboard-address", ":0", "--local-directory", os.path.join(tmp, "w%d" % k)],
                         stdout=log, stderr=subprocess.STDOUT, env=dict(os.environ))
    procs.append(w)
    return w


def wait_for_workers(addr, n):
    from distributed import Client
    with Client(addr, timeout="60s") as c:
        c.wait_for_workers(n, timeout=90)


def start_cluster(tmp):
    port = free_port()
    addr = "tcp://127.0.0.1:%d" % port
    log = open(os.path.join(tmp, "cluster.log"), "w")
    procs.append(subprocess.Popen(["/usr/bin/dask-scheduler", "--host", "127.0.0.1", "--port", str(port),
                                   "--dashboard-address", ":0"], stdout=log, stderr=subprocess.STDOUT))
    workers = [start_worker(tmp, addr, k, log) for k in range(2)]
    wait_for_workers(addr, 2)
    return addr, workers, log


def farm(*args, **kw):
    return subprocess.Popen(["/usr/bin/python3", "-m", "cagebake.farm", *args, "--cagebake", BIN],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kw)


def leftovers(d):
    return [n for n in os.listdir(d) if ".attempt-" in n or ".tmp-" in n] if os.path.isdir(d) else []


def main():
    try:
        import distributed  # noqa: F401
    except ImportError:
        print("skipped: Dask (python3-distributed) is not installed: scripts/setup.sh installs it")
        return 77
    cage = os.path.join(QMVC, "Ogre_Cage.obj")
    if not os.path.exists(cage):
        print("skipped: %s is missing" % cage)
        return 77
    tmp = tempfile.mkdtemp(prefix="cagebake-dask-")
    try:
        addr, workers, log = start_cluster(tmp)
        print("cluster of 2 workers up at %s  [%.1f s]" % (addr, time.time() - T0), flush=True)
        opts = ["--resolution", "24"]
        whole = os.path.join(tmp, "whole.vdb")
        subprocess.run([BIN, "bake", cage, "-o", whole, *opts, "--quiet"], check=True)

        # 1. a farm bake on the cluster
        out, work = os.path.join(tmp, "farm.vdb"), os.path.join(tmp, "work")
        p = farm("bake", cage, "-o", out, "--parts", "3", "--work", work, "--scheduler", addr, *opts)
        so, se = p.communicate(timeout=300)
        check(p.returncode == 0 and filecmp.cmp(out, whole, shallow=False),
              "farm bake (3 parts, 2 workers) is cmp-identical to the whole bake (exit %d)" % p.returncode)
        check("[3/3 parts done]" in se, "progress shows parts done")
        check(not os.path.exists(work), "the parts and the work directory are removed after the merge")

        # 2. the nightly suite's entries as tasks, against run_nightly.py on one machine
        manifest = os.path.join(tmp, "manifest.txt")
        with open(manifest, "w") as f:
            for name in ("SpikyBox", "WireSphere"):
                f.write("%s %s %s %s\n" % (name, os.path.join(QMVC, name + "_Cage.obj"), os.path.join(QMVC, name + ".obj"),
                                           os.path.join(QMVC, name + "_Cage_Deformed.obj")))
        one, dist = os.path.join(tmp, "n1"), os.path.join(tmp, "n2")
        script = os.path.join(SOURCE, "tests", "nightly", "run_nightly.py")
        r1 = subprocess.run(["/usr/bin/python3", script, "--cagebake", BIN, "--manifest", manifest, "--out", one,
                             "--resolution", "24"], capture_output=True, text=True)
        p = farm("nightly", manifest, "--out", dist, "--resolution", "24", "--scheduler", addr)
        so, se = p.communicate(timeout=300)
        j1, j2 = (json.load(open(os.path.join(d, "nightly.json"))) for d in (one, dist))
        strip = lambda e: {n: {k: v for k, v in f.items() if "seconds" not in k and k != "peak_rss_bytes"} for n, f in e.items()}
        check(p.returncode == r1.returncode, "farm nightly exit %d == run_nightly.py exit %d" % (p.returncode, r1.returncode))
        check(strip(j2["entries"]) == strip(j1["entries"]) and j2["checks"] == j1["checks"]
              and j2["passed"] == j1["passed"], "farm nightly.json has run_nightly.py's figures and checks")
        check(all(os.path.exists(os.path.join(dist, n, "bake.vdb")) for n in ("SpikyBox", "WireSphere")),
              "per-entry outputs are in OUT/NAME/")
        check(not leftovers(dist), "no attempt directories left in the nightly output")

        # 3. kill a worker by its pid while it runs a part
        # At 48 a part takes ~1 s on a quiet machine (0.2 s at 24: it could end before the kill).
        kill_opts = ["--resolution", "48"]
        whole48 = os.path.join(tmp, "whole48.vdb")
        subprocess.run([BIN, "bake", cage, "-o", whole48, *kill_opts, "--quiet"], check=True)
        out2, work2 = os.path.join(tmp, "killed.vdb"), os.path.join(tmp, "work2")
        p = farm("bake", cage, "-o", out2, "--parts", "2", "--work", work2, "--scheduler", addr, *kill_opts)
        victim = None
        deadline = time.time() + 120
        while victim is None and time.time() < deadline and p.poll() is None:
            for w in workers:
                if any(comm(c) == "cagebake" for c in children(w.pid)):
                    victim = w
                    break
            time.sleep(0.05)
        if victim is not None:
            time.sleep(0.1)  # inside the part
            orphans = [c for c in children(victim.pid) if comm(c) == "cagebake"]
            os.kill(victim.pid, signal.SIGKILL)
            victim.wait()
        so, se = p.communicate(timeout=300)
        check(victim is not None, "a worker was killed by its pid during a part")
        survivor = [w for w in workers if w is not victim]
        names = {w.pid: "w%d" % k for k, w in enumerate(workers)}
        check(victim is not None and se.count("(worker %s)" % names[survivor[0].pid]) == 2,
              "both parts finished on the surviving worker (the killed one's part was retried there)")
        check(p.returncode == 0 and filecmp.cmp(out2, whole48, shallow=False),
              "after the kill the farm bake is still cmp-identical (exit %d: %s)" % (p.returncode, se.strip()[-300:]))
        time.sleep(1.0)
        alive = [c for c in (orphans if victim else []) if running_cagebake(c)]
        check(not alive, "the killed worker's cagebake did not outlive it")
        check(not os.path.exists(work2) and not leftovers(tmp), "no partial or temporary file is left")

        # 4. kill a worker by its pid while it runs a nightly entry: the entry's cagebake (a
        # grandchild, under run_nightly.py) dies with it, the entry is retried on the other
        # worker, and the results are still one machine's (step 2).
        workers = survivor + [start_worker(tmp, addr, 2, log)]
        wait_for_workers(addr, 2)
        dist3 = os.path.join(tmp, "n3")
        p = farm("nightly", manifest, "--out", dist3, "--resolution", "24", "--scheduler", addr)
        victim, stepped = None, []
        deadline = time.time() + 120
        while victim is None and time.time() < deadline and p.poll() is None:
            for w in workers:
                stepped = [c for c in descendants(w.pid) if comm(c) == "cagebake"]
                if stepped:
                    victim = w
                    break
            time.sleep(0.02)
        if victim is not None:
            os.kill(victim.pid, signal.SIGKILL)
            victim.wait()
        so, se = p.communicate(timeout=300)
        check(victim is not None, "a worker was killed by its pid during a nightly entry's cagebake step")
        # 0.3 s: the group's SIGTERM ends it at once; an orphan would run on for its step's seconds.
        time.sleep(0.3)
        alive = [c for c in stepped if running_cagebake(c)]
        check(not alive, "the killed worker's nightly cagebake step did not outlive it (no orphan)")
        j3 = json.load(open(os.path.join(dist3, "nightly.json"))) if os.path.exists(os.path.join(dist3, "nightly.json")) else {}
        check(p.returncode == r1.returncode and strip(j3.get("entries", {})) == strip(j1["entries"])
              and j3.get("checks") == j1["checks"],
              "after the kill the farm nightly still has run_nightly.py's figures, checks and exit code (exit %d: %s)"
              % (p.returncode, se.strip()[-300:]))
        check(not leftovers(dist3) and not leftovers(tmp), "no attempt directory or temporary left by the nightly")
    finally:
        for pr in reversed(procs):
            if pr.poll() is None:
                pr.terminate()
        for pr in reversed(procs):
            try:
                pr.wait(timeout=20)
            except subprocess.TimeoutExpired:
                pr.kill()
                pr.wait()
        strays = [c for pr in procs for c in children(pr.pid)]
        shutil.rmtree(tmp, ignore_errors=True)
    check(not strays, "no process left behind")
    for f in failures:
        print("FAILED: " + f)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
