#!/usr/bin/python3
"""Adaptive (version 2) partial bakes and cagebake merge (docs/farm.md "Adaptive parts"), through the CLI.

  test_merge_adaptive.py splits : v2 splits into 1, 2 and 3 parts (i/n, balanced by blocks) merge
                                  cmp-identical to the whole v2 bake; info and verify accept a v2 part
  test_merge_adaptive.py seven  : 7 balanced parts, and uneven ranges off the block boundaries
  test_merge_adaptive.py plan   : cagebake plan --levels's part lines and merge give the whole bake,
                                  also with the layout options near the cage (forwarded to every part);
                                  the L prism's 2x re-entrant patch split inside one block
  test_merge_adaptive.py farm   : python3 -m cagebake.farm bake --levels 3 --edge-grade 3 ... (a local Dask cluster of
                                  2 thread workers, 2 parts) gives the whole v2 bake (skipped, exit
                                  77, without Debian's python3-distributed)
  test_merge_adaptive.py bad    : bad v2 merges (missing, overlapping, foreign, v1 mixed with v2,
                                  damaged, a whole bake) exit 65 naming the file and the range, and
                                  write nothing
The cage is the nightly suite's icosphere (162 vertices: 11 blocks of 16), baked at 24 with 3
levels, --uniform-coverage 2 (never uniform) and the layout the default replaced (--edge-grade 0
--level-growth 0: with the default's, level 1 starts 10 voxels from every cage edge and the
icosphere at 24 has no level-1 leaf), so level 1 holds leaves; about 1 s per bake.
Env: CAGEBAKE_BIN (the cagebake executable).
"""
import filecmp
import json
import os
import shutil
import subprocess
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "nightly"))
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import synthetic_cages  # noqa: E402
from merge_checks import BIN, check, check_bad_merges, run, run_mode  # noqa: E402

BASE = ["--resolution", "24", "--levels", "3", "--uniform-coverage", "2"]
OLD_LAYOUT = ["--edge-grade", "0", "--level-growth", "0"]
RUN = ["--threads", "2", "--quiet"]
OPTS = BASE + OLD_LAYOUT + RUN




def write_cage(tmp, name):
    v, f = dict(synthetic_cages.cages())[name]
    path = os.path.join(tmp, name + ".obj")
    synthetic_cages.write_obj(path, v, f)
    return path


def whole_bake(tmp, cage, opts, name="whole.vdb"):
    whole = os.path.join(tmp, name)
    run("bake", cage, "-o", whole, *opts)
    j = json.loads(run("info", whole, "--json").stdout or "{}")
    return whole, j


def split_and_merge(tmp, cage, opts, whole, name, ranges):
    parts = []
    for k, r in enumerate(ranges):
        part = os.path.join(tmp, "p%d.vdb" % k)
        run("bake", cage, "--vertices", r, "-o", part, *opts)
        parts.append(part)
    merged = os.path.join(tmp, "merged.vdb")
    run("merge", *reversed(parts), "-o", merged, "--quiet")  # reverse order: merge sorts them by range
    check(os.path.exists(merged) and filecmp.cmp(merged, whole, shallow=False),
          "%s parts (%s) merge cmp-identical to the whole v2 bake" % (name, " ".join(ranges)))
    return parts, merged


def cleanup(*paths):
    for p in paths:
        if os.path.exists(p):
            os.remove(p)


def splits(tmp, mode):
    cage = write_cage(tmp, "icosphere")
    whole, info = whole_bake(tmp, cage, OPTS)
    check(info.get("format_version") == 2 and info["level_samples"][1]["leaf_cells"] > 0,
          "the whole bake is version 2 with leaves in level 1 (%s)" % [l["leaf_cells"] for l in info.get("level_samples", [])])
    V = info.get("cage_vertices", 162)
    if mode == "splits":
        cases = {"1/1": ["0/1"], "2/2": ["0/2", "1/2"], "3/3": ["0/3", "1/3", "2/3"]}
    else:
        cases = {"7/7": ["%d/7" % i for i in range(7)],
                 # Off the block boundaries: the boundary blocks are solved by both parts.
                 "uneven 3": ["0-0", "1-50", "51-%d" % (V - 1)]}
    for name, ranges in cases.items():
        parts, merged = split_and_merge(tmp, cage, OPTS, whole, name, ranges)
        if name == "3/3":
            j = json.loads(run("info", parts[1], "--json").stdout or "{}")
            check(j.get("partial") is True and j.get("format_version") == 2 and len(j.get("part_vertices", [])) == 2
                  and j.get("part_of", {}).get("format_version") == 2,
                  "info says a v2 part is partial, version 2, with its range and its bake's identity")
            vj_path = os.path.join(tmp, "v.json")
            v = run("verify", parts[1], "--json", vj_path, "--quiet")
            vj = json.load(open(vj_path)) if os.path.exists(vj_path) else {}
            check(v.returncode == 0 and vj.get("partial") is True and vj.get("format_version") == 2,
                  "verify accepts a v2 part and says it is a partial version-2 bake")
            p = run("verify", parts[1])
            check("partial bake" in p.stdout and "version 2" in p.stdout, "verify's text says so (%s)" % p.stdout.strip()[:160])
        cleanup(*parts, merged)


def plan(tmp, mode):
    cage = write_cage(tmp, "icosphere")
    whole, _ = whole_bake(tmp, cage, OPTS)
    work = os.path.join(tmp, "plan parts")
    given = OPTS[:OPTS.index("--threads")]
    j = json.loads(run("plan", cage, "--parts", "3", "-o", os.path.join(tmp, "planned.vdb"), "--work", work,
                       "--cagebake", BIN, *given, "--json").stdout or "{}")
    check(j.get("block_lanes") == 16 and j.get("blocks") == 11 and len(j.get("parts", [])) == 3
          and all("--levels" in p["argv"] for p in j["parts"]),
          "plan --levels 3: 11 blocks of 16, each part line with --levels")
    subprocess.run(j["setup"]["argv"], check=True)
    for part in j["parts"]:
        subprocess.run(part["argv"] + ["--quiet", "--threads", "2"], check=True)
    subprocess.run(j["merge"]["argv"] + ["--quiet"], check=True)
    check(filecmp.cmp(os.path.join(tmp, "planned.vdb"), whole, shallow=False) and all(p["memory_bytes"] > 0 for p in j["parts"]),
          "cagebake plan --levels's 3 part lines and merge give the whole v2 bake, with memory per part")
    shutil.rmtree(work, ignore_errors=True)
    cleanup(whole, os.path.join(tmp, "planned.vdb"))
    # The layout options near the cage (in the adaptive part identity: a part baked without them
    # is another bake's): plan forwards each one given to every part line, and the merge is the
    # whole bake with them. Values other than the defaults, so that each one changes the plan.
    layout = ["--band-diagonal", "0.1", "--level-growth", "3", "--edge-grade", "3", "--align-edges", "0.25"]
    lwhole, _ = whole_bake(tmp, cage, BASE + layout + RUN, "layout_whole.vdb")
    planned = os.path.join(tmp, "layout_planned.vdb")
    j = json.loads(run("plan", cage, "--parts", "2", "-o", planned, "--work", work, "--cagebake", BIN, *BASE, *layout,
                       "--json").stdout or "{}")
    argvs = [p["argv"] for p in j.get("parts", [])]
    check(len(argvs) == 2 and all(all(o in a for o in layout[0::2]) for a in argvs),
          "plan forwards --band-diagonal, --level-growth, --edge-grade and --align-edges to every part line")
    subprocess.run(j["setup"]["argv"], check=True)
    for part in j["parts"]:
        subprocess.run(part["argv"] + ["--quiet", "--threads", "2"], check=True)
    subprocess.run(j["merge"]["argv"] + ["--quiet"], check=True)
    check(filecmp.cmp(planned, lwhole, shallow=False), "the plan's parts with the layout options merge cmp-identical "
          "to the whole bake with them")
    shutil.rmtree(work, ignore_errors=True)
    cleanup(lwhole, planned)
    # The L prism at 32: 12 vertices in 2 blocks of 8 (the patch's memory), the 2x re-entrant patch on.
    lcage = write_cage(tmp, "l_prism")
    lopts = ["--resolution", "32", "--levels", "3", "--uniform-coverage", "2", "--threads", "2", "--quiet"]
    lwhole = os.path.join(tmp, "l_whole.vdb")
    b = json.loads(run("bake", lcage, "-o", lwhole, *[o for o in lopts if o != "--quiet"], "--json").stdout or "{}")
    check("patch" in b.get("edge_refinement", ""), "the L prism's v2 bake runs the 2x patch (%s)" % b.get("edge_refinement"))
    split_and_merge(tmp, lcage, lopts, lwhole, "L prism, patched, uneven", ["0-2", "3-9", "10-11"])


def farm(tmp, mode):
    try:
        import distributed  # noqa: F401
    except ImportError:
        print("skipped: python3-distributed is not installed")
        return 77
    cage = write_cage(tmp, "icosphere")
    layout = ["--edge-grade", "3", "--level-growth", "3"]  # not the defaults: the driver must pass them on
    whole, _ = whole_bake(tmp, cage, BASE + layout + RUN)
    out = os.path.join(tmp, "farm.vdb")
    env = dict(os.environ, PYTHONPATH=os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "python"))
    p = subprocess.run([sys.executable, "-m", "cagebake.farm", "bake", cage, "-o", out, "--parts", "2",
                        *BASE, *layout, "--workers", "2", "--threads-per-worker", "1",
                        "--cagebake", os.path.abspath(BIN), "--work", os.path.join(tmp, "work")],
                       capture_output=True, text=True, env=env)
    check(p.returncode == 0 and "[2/2 parts done]" in p.stderr and os.path.exists(out) and filecmp.cmp(out, whole, shallow=False),
          "the Dask farm bake passes --levels and the adaptive options (--edge-grade, --level-growth included): 2 parts, "
          "cmp-identical to the whole v2 bake (%s)"
          % (p.stderr.strip().splitlines()[-1:] if p.stderr.strip() else p.returncode))
    check(not os.path.exists(os.path.join(tmp, "work")), "no part is left behind")


def bad(tmp, mode):
    cage = write_cage(tmp, "icosphere")
    a, b, c = (os.path.join(tmp, n) for n in ("a.vdb", "b.vdb", "c.vdb"))
    run("bake", cage, "--vertices", "0-47", "-o", a, *OPTS)
    run("bake", cage, "--vertices", "48-161", "-o", b, *OPTS)
    run("bake", cage, "--vertices", "40-60", "-o", c, *OPTS)
    foreign = os.path.join(tmp, "foreign.vdb")  # another band: another bake
    run("bake", cage, "--vertices", "48-161", "-o", foreign, *OPTS, "--band", "5")
    graded = os.path.join(tmp, "graded.vdb")  # a layout option near the cage (not the default 2.5): another plan
    run("bake", cage, "--vertices", "48-161", "-o", graded, *BASE, "--edge-grade", "3", "--level-growth", "0", *RUN)
    uniform = os.path.join(tmp, "uniform.vdb")  # the version-1 bake's part
    run("bake", cage, "--vertices", "48-161", "-o", uniform, "--resolution", "24", "--levels", "1", *RUN)
    whole = os.path.join(tmp, "whole.vdb")
    run("bake", cage, "-o", whole, *OPTS)
    data = bytes(open(b, "rb").read())
    damaged = os.path.join(tmp, "damaged.vdb")  # a bit in the middle: a weight grid's values
    damaged_tail = os.path.join(tmp, "damaged_tail.vdb")  # a bit of the last grid's descriptor or values
    damaged_table = os.path.join(tmp, "damaged_table.vdb")  # a bit of its part table's checksums (before the footer)
    check(data[-32:-24] == b"CBPTEND1", "a v2 part ends with its part table")
    for path, at in ((damaged, len(data) // 2), (damaged_tail, len(data) - 3000), (damaged_table, len(data) - 40)):
        d = bytearray(data)
        d[at] ^= 0x10
        open(path, "wb").write(d)
    truncated = os.path.join(tmp, "truncated.vdb")
    open(truncated, "wb").write(data[:len(data) * 2 // 3])
    cases = [
        ("missing part", [a], a, "48-161"),
        ("missing first part", [b], b, "0-47"),
        ("overlapping parts", [a, b, c], c, "40-60"),
        ("foreign part (other band)", [a, foreign], foreign, "48-161"),
        ("foreign part (other --edge-grade)", [a, graded], graded, "48-161"),
        ("v1 part mixed with v2", [a, uniform], uniform, "48-161: belongs to another bake: it is a version-1"),
        ("a whole bake given as a part", [a, whole], whole, "not a partial bake"),
        ("damaged part (a grid's values)", [a, damaged], damaged, "48-161"),
        ("damaged part (near its end)", [a, damaged_tail], damaged_tail, "48-161"),
        ("damaged part (its part table)", [a, damaged_table], damaged_table, "48-161"),
        ("truncated part", [a, truncated], truncated, "truncated"),
    ]
    check_bad_merges(cases, tmp)
    p = run("verify", damaged, "--quiet", expect=65)
    check(p.returncode == 65 and "48-161" in p.stderr, "verify finds the damaged v2 part (exit 65)")
    for bad_range in ["5-3", "0-162", "11/11", "0/12"]:
        p = run("bake", cage, "--vertices", bad_range, "-o", os.path.join(tmp, "bad.vdb"), *OPTS, expect=64)
        check(p.returncode == 64 and not os.path.exists(os.path.join(tmp, "bad.vdb")), "v2 --vertices %s: exit 64" % bad_range)


def main():
    mode = sys.argv[1] if len(sys.argv) > 1 else "splits"
    return run_mode({"splits": splits, "seven": splits, "plan": plan, "bad": bad, "farm": farm}, mode, "cagebake-merge-v2-")


if __name__ == "__main__":
    sys.exit(main())
