"""Farm bakes on Dask (docs/farm.md).

  python3 -m cagebake.farm bake CAGE -o BAKE.vdb [--parts N] [--work DIR] [--scheduler tcp://HOST:PORT]
                                                 [bake options]
  python3 -m cagebake.farm nightly [MANIFEST] [--scheduler ...] [--out DIR] [--work DIR]

`bake` splits the bake into N partial bakes (`cagebake plan`), runs each as a Dask task
(`cagebake bake --vertices A-B`), and merges them (`cagebake merge`): BAKE.vdb is bitwise the
file one `cagebake bake` writes. `nightly` runs each entry of the nightly suite
(tests/nightly/run_nightly.py) as a task and writes the same OUT/nightly.json, with the same
exit code, as scripts/nightly.sh. Without --scheduler a local cluster is started (--workers
processes, --threads-per-worker threads each). Exit codes: bake passes cagebake's on (the first
failed part's, or merge's); nightly 0 / 1 / 2 as run_nightly.py; 64 usage; 69 no Dask.
"""
import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
SOURCE = os.path.dirname(os.path.dirname(HERE))  # the source tree, when run from it
# cagebake bake's options a farm bake passes through (to cagebake plan, which forwards them to
# every part): the uniform bake's, and the adaptive bake's (--levels >= 2, the default:
# version-2 parts; the layout's options are in the parts' identity, so each must reach every part).
BAKE_OPTIONS = [("--resolution", 1), ("--tolerance", 1), ("--max-iterations", 1), ("--prune", 1),
                ("--max-memory", 1), ("--no-edge-refinement", 0), ("--allow-inexact", 0),
                ("--edge-dihedral", 1), ("--edge-radius", 1), ("--edge-budget", 1),
                ("--levels", 1), ("--band", 1), ("--level-width", 1), ("--grade", 1), ("--uniform-coverage", 1),
                ("--band-diagonal", 1), ("--edge-grade", 1), ("--level-growth", 1), ("--thin-cells", 1), ("--align-edges", 1),
                ("--no-grading", 0), ("--no-reentrant-patch", 0)]


def say(args, text):
    if not args.quiet:
        print("farm: " + text, file=sys.stderr, flush=True)


def default_cagebake():
    built = os.path.join(SOURCE, "build", "bin", "cagebake")
    return built if os.access(built, os.X_OK) else (shutil.which("cagebake") or "cagebake")


def client_for(args):
    """(client, cluster) for --scheduler, or a local cluster of --workers workers."""
    try:
        import distributed
        import cloudpickle
    except ImportError as e:
        print("farm: error: Dask is not installed (%s): apt-get install python3-distributed" % e, file=sys.stderr)
        sys.exit(69)
    from cagebake import farm_tasks
    cloudpickle.register_pickle_by_value(farm_tasks)  # workers need only the CLI
    if args.scheduler:
        return distributed.Client(args.scheduler, timeout=args.connect_timeout), None
    # Threads of this process by default: a task only waits for its cagebake subprocess (no GIL
    # contention), and no worker process has to start and import distributed (seconds of CPU
    # each, paid before the first part; docs/farm.md).
    where = {"host": "127.0.0.1"} if args.worker_processes else {}  # threads talk in-process (inproc://)
    cluster = distributed.LocalCluster(n_workers=args.workers, threads_per_worker=args.threads_per_worker,
                                       processes=args.worker_processes, dashboard_address=None, **where)
    return distributed.Client(cluster), cluster


def add_cluster_options(ap):
    ap.add_argument("--scheduler", help="Dask scheduler address, e.g. tcp://10.0.0.5:8786 (default: a local cluster)")
    ap.add_argument("--workers", type=int, default=2, help="local cluster: worker processes (default 2)")
    ap.add_argument("--threads-per-worker", type=int, default=1, help="local cluster: threads per worker (default 1)")
    ap.add_argument("--worker-processes", action="store_true",
                    help="local cluster: each worker in a process of its own (default: threads of the driver)")
    ap.add_argument("--connect-timeout", default="30s", help="waiting for the scheduler (default 30s)")
    ap.add_argument("--cagebake", default=None, help="the cagebake executable, the same path on every worker")
    ap.add_argument("--quiet", action="store_true")


def plan(args, work):
    argv = [args.cagebake, "plan", args.cage, "--parts", str(args.parts), "-o", args.output, "--work", work,
            "--cagebake", args.cagebake, "--json", *args.bake_options]
    p = subprocess.run(argv, capture_output=True, text=True)
    if p.returncode != 0:
        sys.stderr.write(p.stderr)
        sys.exit(p.returncode)
    return json.loads(p.stdout)


def bake(args):
    made_work = not os.path.isdir(args.work)
    os.makedirs(args.work, exist_ok=True)
    work = os.path.abspath(args.work)
    t0 = time.time()
    p = plan(args, work)
    parts = p["parts"]
    say(args, "%s: %d cage vertices in %d parts (blocks of %d), about %.0f MiB per part" % (
        args.cage, p["cage_vertices"], len(parts), p["block_lanes"], parts[0]["memory_bytes"] / 2**20))
    client, cluster = client_for(args)
    code = 0
    try:
        code = run_parts(args, client, parts)
    except Exception as e:  # a task that raised (after its retries), a lost scheduler
        print("farm: error: %s: %s" % (args.cage, e), file=sys.stderr)
        code = 70
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    finish(args, work, made_work, parts, p, code, t0)
    return code if code else merge_parts(args, p, parts, t0)


def run_parts(args, client, parts):
    """Submits one task per part; returns the first failed part's exit code, or 0."""
    from distributed import as_completed
    from cagebake import farm_tasks
    code = 0
    futures = {}
    for part in parts:
        f = client.submit(farm_tasks.bake_part, part["argv"], part["output"], args.part_threads,
                          key="cagebake-part-%d-%s" % (part["index"], os.urandom(4).hex()), pure=False,
                          retries=args.retries)
        futures[f] = part
    done = 0
    for f in as_completed(list(futures)):
        part = futures[f]
        r = f.result()
        done += 1
        a, b = part["vertices"]
        if r["returncode"] != 0:
            print(r["stderr"], file=sys.stderr)
            say(args, "part %d (vertices %d-%d) failed with exit %d" % (part["index"], a, b, r["returncode"]))
            code = code or r["returncode"]
            continue
        say(args, "part %d (vertices %d-%d) done in %.1f s on %s [%d/%d parts done]" % (
            part["index"], a, b, r["seconds"], r["host"] + (" (worker %s)" % r["worker"] if r.get("worker") else ""),
            done, len(parts)))
    return code


def finish(args, work, made_work, parts, p, code, t0):
    """Removes what attempts left; on failure also the parts and a work directory made here."""
    # Temporaries of attempts whose worker died (cagebake removes its own on SIGTERM).
    for name in os.listdir(work):
        if name.startswith(".part-") and ".attempt-" in name:
            os.remove(os.path.join(work, name))
    args.made_work = made_work
    if code != 0:
        remove_parts(args, work, parts)


def remove_parts(args, work, parts):
    if args.keep_parts:
        return
    for part in parts:
        if os.path.exists(part["output"]):
            os.remove(part["output"])
    if args.made_work and os.path.isdir(work) and not os.listdir(work):
        os.rmdir(work)


def merge_parts(args, p, parts, t0):
    m = subprocess.run(p["merge"]["argv"] + ["--quiet"], capture_output=True, text=True)
    sys.stderr.write(m.stderr)
    if m.returncode == 0:
        say(args, "merged %d parts -> %s in %.1f s in all" % (len(parts), args.output, time.time() - t0))
    remove_parts(args, os.path.abspath(args.work), parts)
    return m.returncode


def nightly(args):
    from distributed import as_completed
    from cagebake import farm_tasks
    sys.path.insert(0, os.path.dirname(args.nightly_script))
    import run_nightly
    manifest = args.manifest or os.path.join(SOURCE, "tests", "nightly", "manifest.txt")
    synthetic = args.synthetic or (args.manifest is None)  # as scripts/nightly.sh for its default manifest
    os.makedirs(args.out, exist_ok=True)
    entries = run_nightly.read_manifest(manifest) if manifest != "none" else []
    if synthetic:
        entries += run_nightly.synthetic(args.out)
    # (name, cage, model, pose, [bake options]) as run_nightly.read_manifest gives them.
    missing = [f for e in entries for f in e[1:4] if not os.path.exists(f)]
    if missing:
        print("nightly: missing inputs: " + ", ".join(missing), file=sys.stderr)
        return 2
    work = os.path.abspath(args.work or args.out)
    os.makedirs(work, exist_ok=True)
    # Flattened for the task's one-line manifest: name cage model pose [options...].
    entries = [(e[0], *[os.path.abspath(f) for f in e[1:4]], *e[4]) for e in entries]
    t_start = time.time()
    client, cluster = client_for(args)
    results = {}
    try:
        futures = {client.submit(farm_tasks.nightly_entry, os.path.abspath(args.nightly_script), args.cagebake, e,
                                 os.path.abspath(args.out), os.path.abspath(args.reference), args.resolution, work,
                                 key="cagebake-nightly-%s-%s" % (e[0], os.urandom(4).hex()), pure=False,
                                 retries=args.retries): e[0] for e in entries}
        for f in as_completed(list(futures)):
            name = futures[f]
            try:
                r = f.result()
            except Exception as e:  # its retries spent (workers lost each time), a lost scheduler
                r = {"returncode": 2, "stderr": "task failed: %s: %s" % (type(e).__name__, e), "log": ""}
                # Whatever an earlier run left under this entry's name is not this run's result.
                shutil.rmtree(os.path.join(args.out, name), ignore_errors=True)
            results[name] = r
            ok = r["returncode"] in (0, 1) and all(c["pass"] for c in r.get("checks", []) if c["entry"] == name)
            print("nightly: %-16s %s [%d/%d entries done]" % (name, "ok" if ok else "FAILED", len(results), len(entries)),
                  flush=True)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
        # What attempts on a lost worker left (their private directories, staged outputs), also
        # when the driver itself is stopped.
        for d in {work, os.path.abspath(args.out)}:
            for name in os.listdir(d):
                if ".attempt-" in name and name.startswith("."):
                    shutil.rmtree(os.path.join(d, name), ignore_errors=True)
    figures, checks, log = {}, [], []
    for name, *_ in entries:  # manifest order, as run_nightly.py
        r = results[name]
        figures[name] = r.get("figures", {})
        checks += r.get("checks", [{"entry": name, "check": "run_nightly exit %d" % r["returncode"], "pass": False,
                                    "value": r["stderr"][-400:]}])
        log.append(r.get("log", ""))
    summary = {"entries": figures, "checks": checks, "seconds": time.time() - t_start,
               "passed": all(c["pass"] for c in checks), "resolution": args.resolution}
    # Complete or absent: written beside, then renamed.
    for name, text in (("nightly.log", "".join(log)), ("nightly.json", json.dumps(summary, indent=2))):
        staged = os.path.join(args.out, ".%s.attempt-%s" % (name, os.urandom(6).hex()))
        with open(staged, "w") as f:
            f.write(text)
        os.replace(staged, os.path.join(args.out, name))
    for c in checks:
        if not c["pass"]:
            print("nightly: check failed: %s: %s (value %s%s)" % (c["entry"], c["check"], c.get("value"),
                  ", reference %s, limit %s" % (c["reference"], c["limit"]) if "reference" in c else ""), file=sys.stderr)
    print("nightly: %d entries, %d checks, %s in %.0f s -> %s" % (len(entries), len(checks),
          "all passed" if summary["passed"] else "FAILURES", summary["seconds"], os.path.join(args.out, "nightly.json")))
    return 0 if summary["passed"] else 1


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python3 -m cagebake.farm", description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="command", required=True)
    b = sub.add_parser("bake", help="one bake split into parts, run as Dask tasks, merged")
    b.add_argument("cage")
    b.add_argument("-o", "--output", required=True)
    b.add_argument("--parts", type=int, default=2)
    b.add_argument("--work", default=None, help="shared directory for the parts (default: beside the output)")
    b.add_argument("--part-threads", type=int, default=1, help="--threads of each part's cagebake (default 1)")
    b.add_argument("--retries", type=int, default=2, help="retries of a part whose task failed (default 2)")
    b.add_argument("--keep-parts", action="store_true")
    for name, n in BAKE_OPTIONS:
        if n:
            b.add_argument(name, default=None, help="as cagebake bake")
        else:
            b.add_argument(name, action="store_true", help="as cagebake bake")
    add_cluster_options(b)
    n = sub.add_parser("nightly", help="the nightly suite, one task per entry")
    n.add_argument("manifest", nargs="?", default=None, help="default: tests/nightly/manifest.txt with the synthetic cages")
    n.add_argument("--out", default=os.path.join("out", "nightly"))
    n.add_argument("--work", default=None, help="shared directory for the tasks' private files (default: --out)")
    n.add_argument("--reference", default=os.path.join(SOURCE, "tests", "nightly", "reference.json"))
    n.add_argument("--resolution", type=int, default=128)
    n.add_argument("--synthetic", action="store_true")
    n.add_argument("--retries", type=int, default=1)
    n.add_argument("--nightly-script", default=os.path.join(SOURCE, "tests", "nightly", "run_nightly.py"))
    add_cluster_options(n)
    args = ap.parse_args(argv)
    args.cagebake = os.path.abspath(args.cagebake) if args.cagebake and os.sep in args.cagebake else (args.cagebake or default_cagebake())
    if args.command == "bake":
        args.bake_options = []
        for name, n in BAKE_OPTIONS:
            v = getattr(args, name[2:].replace("-", "_"))
            if n and v is not None:
                args.bake_options += [name, v]
            elif not n and v:
                args.bake_options.append(name)
        args.work = args.work or os.path.join(os.path.dirname(os.path.abspath(args.output)), os.path.basename(args.output) + ".parts")
        return bake(args)
    return nightly(args)


if __name__ == "__main__":
    sys.exit(main())
