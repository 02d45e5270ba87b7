"""The tasks of a farm bake (cagebake.farm, docs/farm.md), run on Dask workers.

Each task runs the cagebake CLI (or tests/nightly/run_nightly.py) in a subprocess and publishes
its result only by renaming a complete file or directory into place, so a task retried after its
worker died leaves nothing partial behind. The subprocess gets SIGTERM when the worker dies
(PR_SET_PDEATHSIG, via setpriv), and cagebake removes its own temporary file on SIGTERM. This module is
pickled by value (cloudpickle), so workers need only the CLI, not this package.
"""
import json
import os
import shutil
import socket
import subprocess
import time
import uuid

# The parent-death signal (PR_SET_PDEATHSIG) set by util-linux's setpriv, which then execs the
# command: no preexec_fn in the worker's threaded process (not fork-safe).
SETPRIV = "/usr/bin/setpriv"


def _run(argv, cwd=None, group=False):
    """Runs argv; it gets SIGTERM when the worker dies. With `group`, in a process group of its own
    led by a shell that passes that SIGTERM to the whole group, so that grandchildren (the
    cagebake steps of run_nightly.py) die with the worker too instead of running on as orphans."""
    if group:
        # sh is the group's leader ($$ is the group id): on TERM it kills the group, itself included.
        argv = ["/bin/sh", "-c", 'trap "trap - TERM; kill -TERM -$$" TERM; "$@" & wait $!', "sh", *argv]
    if os.access(SETPRIV, os.X_OK):
        argv = [SETPRIV, "--pdeathsig", "TERM", "--", *argv]
    return subprocess.run(argv, capture_output=True, text=True, cwd=cwd, start_new_session=group)


def _worker_name():
    try:
        from distributed import get_worker
        return str(get_worker().name)
    except (ImportError, ValueError):
        return ""


def bake_part(argv, output, threads):
    """One `cagebake bake --vertices` command line (cagebake plan's argv, whose value after -o is
    `output`), into a private name beside it, renamed to `output` when complete. Returns a dict:
    exit code, stderr, seconds, host, the bake's --json summary."""
    t0 = time.time()
    attempt = os.path.join(os.path.dirname(output) or ".", ".%s.attempt-%s.vdb" % (os.path.basename(output), uuid.uuid4().hex[:12]))
    argv = list(argv)
    argv[argv.index("-o") + 1] = attempt
    argv += ["--threads", str(threads), "--json", "--quiet"]
    p = _run(argv)
    result = {"returncode": p.returncode, "stderr": p.stderr.strip(), "host": socket.gethostname(), "pid": os.getpid(),
              "worker": _worker_name()}
    if p.returncode == 0:
        os.replace(attempt, output)
        try:
            result["summary"] = json.loads(p.stdout)
        except ValueError:
            pass
    elif os.path.exists(attempt):
        os.remove(attempt)
    result["seconds"] = time.time() - t0
    return result


def nightly_entry(script, cagebake, entry, out, reference, resolution, work):
    """One nightly entry (name, cage, model, pose) through run_nightly.py on a one-line manifest,
    in a private directory; its OUT/NAME directory is renamed into `out` when complete. Returns
    the entry's figures, checks, log and run_nightly.py's exit code."""
    name = entry[0]
    private = os.path.join(work, ".nightly-%s.attempt-%s" % (name, uuid.uuid4().hex[:12]))
    os.makedirs(private)
    try:
        manifest = os.path.join(private, "manifest.txt")
        with open(manifest, "w") as f:
            f.write(" ".join(entry) + "\n")
        run_out = os.path.join(private, "out")
        argv = ["/usr/bin/python3", script, "--cagebake", cagebake, "--manifest", manifest, "--out", run_out,
                "--reference", reference, "--resolution", str(resolution)]
        p = _run(argv, group=True)
        result = {"returncode": p.returncode, "stdout": p.stdout, "stderr": p.stderr, "host": socket.gethostname()}
        summary = os.path.join(run_out, "nightly.json")
        if os.path.exists(summary):
            s = json.load(open(summary))
            result["figures"] = s["entries"].get(name, {})
            result["checks"] = s["checks"]
        log = os.path.join(run_out, "nightly.log")
        result["log"] = open(log).read() if os.path.exists(log) else ""
        produced = os.path.join(run_out, name)
        if os.path.isdir(produced):
            os.makedirs(out, exist_ok=True)
            final = os.path.join(out, name)
            staged = os.path.join(out, ".%s.attempt-%s" % (name, uuid.uuid4().hex[:12]))
            shutil.move(produced, staged)
            if os.path.isdir(final):
                shutil.rmtree(final)
            os.replace(staged, final)
        return result
    finally:
        shutil.rmtree(private, ignore_errors=True)
