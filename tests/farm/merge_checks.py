"""What the merge tests share (test_merge.py for version-1 parts, test_merge_adaptive.py for
version-2): running the CLI, recording failures, and the bad-merge cases' common assertion."""
import os
import shutil
import subprocess
import tempfile

BIN = os.environ.get("CAGEBAKE_BIN", "build/bin/cagebake")
failures = []


def run(*args, expect=0):
    p = subprocess.run([BIN, *args], capture_output=True, text=True)
    if p.returncode != expect:
        failures.append("%s: exit %d, expected %d: %s" % (" ".join(args), p.returncode, expect, p.stderr.strip()))
    return p


def check(ok, what):
    print(("ok   " if ok else "FAIL ") + what, flush=True)
    if not ok:
        failures.append(what)


def check_bad_merges(cases, tmp):
    """Each case (name, parts, the part to be named, text): merge exits 65 with one line naming
    that part and the text, and writes nothing (no output, no temporary file)."""
    out = os.path.join(tmp, "out.vdb")
    for name, parts, named, text in cases:
        p = run("merge", *parts, "-o", out, "--quiet", expect=65)
        line = p.stderr.strip().splitlines()[0] if p.stderr.strip() else ""
        check(p.returncode == 65 and named in line and text in line and not os.path.exists(out)
              and not any(f.startswith(".out.vdb") for f in os.listdir(tmp)),
              "%s: exit 65 naming %s and '%s', nothing written (%s)" % (name, os.path.basename(named), text, line))


def run_mode(modes, mode, prefix):
    """Runs modes[mode](tmp, mode) in a fresh temporary folder, removed after; prints the failures.
    The exit code: the mode's own if it returns one (77: skipped), else 1 on any failure."""
    tmp = tempfile.mkdtemp(prefix=prefix)
    try:
        code = modes[mode](tmp, mode)
        if code:
            return code
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    for f in failures:
        print("FAILED: " + f)
    return 1 if failures else 0
