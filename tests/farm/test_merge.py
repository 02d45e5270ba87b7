#!/usr/bin/python3
"""Partial bakes and cagebake merge (docs/farm.md), through the CLI.

  test_merge.py splits     : splits into 1, 2, 3 and 7 parts (i/n, balanced by blocks) merge
                             cmp-identical to the whole bake; info and verify accept a part
  test_merge.py uneven     : uneven 2-, 3- and 7-part ranges off the block boundaries, the same
  test_merge.py bad        : every bad merge case exits 65 naming the file and the vertex range,
                             and writes nothing; bind refuses a part; bad --vertices exit 64
Env: CAGEBAKE_BIN (the cagebake executable), CAGEBAKE_DATA (../shared/data).
"""
import filecmp
import json
import os
import struct
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from merge_checks import BIN, check, check_bad_merges, run, run_mode  # noqa: E402

DATA = os.environ.get("CAGEBAKE_DATA", os.path.join(os.path.dirname(__file__), "..", "..", "..", "shared", "data"))
# The Ogre: 118 cage vertices (8 blocks of 16, the last of 6), re-entrant edges (the refined
# patch runs); about 1 s per bake at 24.
CAGE = os.path.join(DATA, "qmvc", "Ogre_Cage.obj")
# --levels 1: these are the uniform (version-1) bake's parts, whatever the default bake is
# (test_merge_adaptive.py has the version-2 parts').
OPTS = ["--resolution", "24", "--levels", "1", "--threads", "2", "--quiet"]




def splits(tmp, mode):
    whole = os.path.join(tmp, "whole.vdb")
    run("bake", CAGE, "-o", whole, *OPTS)
    info = json.loads(run("info", CAGE, "--json").stdout)
    V = info["vertices"]
    balanced = {
        "1/1": ["0/1"],
        "2/2": ["0/2", "1/2"],
        "3/3": ["0/3", "1/3", "2/3"],
        "7/7": ["%d/7" % i for i in range(7)],
    }
    uneven = {
        # Uneven ranges, not on block boundaries: the boundary blocks are solved by both parts.
        "uneven 2": ["0-36", "37-%d" % (V - 1)],
        "uneven 3": ["0-0", "1-50", "51-%d" % (V - 1)],
        "uneven 7": ["0-5", "6-17", "18-18", "19-40", "41-63", "64-80", "81-%d" % (V - 1)],
    }
    for name, ranges in (balanced if mode == "splits" else uneven).items():
        parts = []
        for k, r in enumerate(ranges):
            part = os.path.join(tmp, "p%d.vdb" % k)
            run("bake", CAGE, "--vertices", r, "-o", part, *OPTS)
            parts.append(part)
        merged = os.path.join(tmp, "merged.vdb")
        # Parts in reverse order: merge sorts them by range.
        run("merge", *reversed(parts), "-o", merged, "--quiet")
        check(os.path.exists(merged) and filecmp.cmp(merged, whole, shallow=False),
              "%s parts (%s) merge cmp-identical to the whole bake" % (name, " ".join(ranges)))
        if name == "3/3":
            j = json.loads(run("info", parts[1], "--json").stdout)
            check(j.get("partial") is True and j.get("part_vertices") == [int(x) for x in j["part_vertices"]],
                  "info says a part is partial, with its range")
            v = run("verify", parts[1], "--json", os.path.join(tmp, "v.json"), "--quiet")
            vj = json.load(open(os.path.join(tmp, "v.json"))) if os.path.exists(os.path.join(tmp, "v.json")) else {}
            check(v.returncode == 0 and vj.get("partial") is True, "verify accepts a part and says it is partial")
        for p in parts + [merged]:
            if os.path.exists(p):
                os.remove(p)
    if mode == "uneven":  # cagebake plan's command lines, run as a farm manager would (no shell)
        work = os.path.join(tmp, "plan parts")  # a space: the argv arrays need no quoting
        j = json.loads(run("plan", CAGE, "--parts", "3", "-o", os.path.join(tmp, "planned.vdb"), "--work", work,
                           "--cagebake", BIN, "--resolution", "24", "--levels", "1", "--json").stdout)
        subprocess.run(j["setup"]["argv"], check=True)
        for part in j["parts"]:
            subprocess.run(part["argv"] + ["--quiet"], check=True)
        subprocess.run(j["merge"]["argv"] + ["--quiet"], check=True)
        check(filecmp.cmp(os.path.join(tmp, "planned.vdb"), whole, shallow=False) and
              all(p["memory_bytes"] > 0 for p in j["parts"]) and len(j["parts"]) == 3,
              "cagebake plan's 3 part lines and merge give the whole bake, with memory per part")


def bad(tmp, mode):
    opts = OPTS
    a, b, c = (os.path.join(tmp, n) for n in ("a.vdb", "b.vdb", "c.vdb"))
    run("bake", CAGE, "--vertices", "0-47", "-o", a, *opts)
    run("bake", CAGE, "--vertices", "48-117", "-o", b, *opts)
    run("bake", CAGE, "--vertices", "40-60", "-o", c, *opts)
    foreign = os.path.join(tmp, "foreign.vdb")
    run("bake", CAGE, "--vertices", "48-117", "-o", foreign, "--resolution", "20", "--levels", "1", "--threads", "2", "--quiet")
    whole = os.path.join(tmp, "whole.vdb")
    run("bake", CAGE, "-o", whole, *opts)
    # The part ends with its part table (docs/farm.md "Part table"), whose footer gives its start.
    data = bytes(open(b, "rb").read())
    check(data[-32:-24] == b"CBPTEND1", "a part ends with its part table")
    table_start = struct.unpack("<Q", data[-24:-16])[0]
    damaged = os.path.join(tmp, "damaged.vdb")  # a bit of the last weight grid's compressed values
    damaged_table = os.path.join(tmp, "damaged_table.vdb")  # a bit of the part table's values
    for path, at in ((damaged, table_start - 5000), (damaged_table, (table_start + len(data)) // 2)):
        d = bytearray(data)
        d[at] ^= 0x10
        open(path, "wb").write(d)
    cases = [
        ("missing part", [a], a, "48-117"),
        ("missing first part", [b], b, "0-47"),
        ("overlapping parts", [a, b, c], c, "40-60"),
        ("foreign part (other resolution)", [a, foreign], foreign, "48-117"),
        ("a whole bake given as a part", [a, whole], whole, "not a partial bake"),
        ("damaged part (a grid's bytes)", [a, damaged], damaged, "48-117"),
        ("damaged part (its part table)", [a, damaged_table], damaged_table, "48-117"),
    ]
    check_bad_merges(cases, tmp)
    p = run("bind", a, os.path.join(DATA, "qmvc", "Ogre.obj"), "-o", os.path.join(tmp, "w.cbw"), expect=65)
    check(p.returncode == 65 and "partial bake" in p.stderr, "bind refuses a partial bake (exit 65)")
    for bad_range in ["5-3", "0-118", "x", "8/8", "0/9", "1-2-3", "-1-3"]:
        p = run("bake", CAGE, "--vertices", bad_range, "-o", os.path.join(tmp, "bad.vdb"), *opts, expect=64)
        check(p.returncode == 64 and not os.path.exists(os.path.join(tmp, "bad.vdb")), "--vertices %s: exit 64" % bad_range)


def main():
    mode = sys.argv[1] if len(sys.argv) > 1 else "splits"
    if not os.path.exists(CAGE):
        print("skipped: %s is missing" % CAGE)
        return 77
    return run_mode({"splits": splits, "uneven": splits, "bad": bad}, mode, "cagebake-merge-")


if __name__ == "__main__":
    sys.exit(main())
