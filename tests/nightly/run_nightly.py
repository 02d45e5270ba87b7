#!/usr/bin/python3
"""Nightly bake tests (docs/nightly.md): bake every cage of a manifest, verify the bake, bind
its model from the bake, deform it by its pose, and compare the figures with stored references.

Usage:
  run_nightly.py --cagebake BIN [--manifest FILE] [--reference FILE] [--out DIR]
                 [--resolution N] [--update-reference | --update-missing] [--synthetic] [--only REGEX]
Exit 0 when every entry passes, 1 when a check fails, 2 on a setup error. Writes DIR/nightly.json
(every figure and check) and, per entry, the bake, weights, deformed model and verify report.
"""
import argparse
import json
import math
import os
import re
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))

# Figures compared with the reference, and how: relative tolerance, or absolute slack.
TOLERANCES = {
    "unknowns": ("rel", 0.0),          # the voxelisation is exact: the same count
    "band": ("rel", 0.0),
    "iterations_max": ("abs", 3),      # the solver may take a few iterations more or less
    "deformed_centroid": ("abs_diag", 1e-6),  # x diagonal
    "deformed_bbox": ("abs_diag", 1e-6),
    "mean_displacement": ("rel", 1e-5),
    "points_outside": ("rel", 0.0),   # model points outside the cage (the real models poke out a little)
    "level_samples": ("rel", 0.0),    # adaptive rows: stored samples per level (the layout is deterministic)
}
# Real models may poke out of hand-made cages: verify allows this fraction of points outside
# (Ogre: 90 of 26,155); the exact count is compared with the reference instead.
VERIFY_OPTIONS = ["--max-outside-fraction", "0.02"]
# Absolute bars every bake must meet (docs/bake.md), whatever the reference says.
BARS = {"max_unity_error": 1e-6, "max_linear_error_relative": 1e-5, "model_linear_error_relative": 1e-4}


def run(cmd, log):
    t0 = time.time()
    p = subprocess.run(cmd, capture_output=True, text=True)
    log.write("$ " + " ".join(cmd) + "\n" + p.stdout[-4000:] + p.stderr[-4000:] + "\n")
    return p, time.time() - t0


def read_obj_points(path):
    pts = []
    with open(path) as f:
        for line in f:
            if line.startswith("v "):
                pts.append(tuple(float(x) for x in line.split()[1:4]))
            elif not line.startswith(("v", "f", "#")) and line.strip() and path.endswith(".xyz"):
                pts.append(tuple(float(x) for x in line.split()[:3]))
    if path.endswith(".xyz"):
        pts = []
        with open(path) as f:
            for line in f:
                s = line.split("#")[0].split()
                if len(s) >= 3:
                    pts.append(tuple(float(x) for x in s[:3]))
    return pts


def bbox(pts):
    lo = [min(p[k] for p in pts) for k in range(3)]
    hi = [max(p[k] for p in pts) for k in range(3)]
    return lo, hi


def diag(lo, hi):
    return math.sqrt(sum((h - l) ** 2 for l, h in zip(lo, hi)))


# Adaptive (version-2) rows of the synthetic cages: NAME_L<levels>, baked with --levels (explicit,
# whatever the default bake is). The re-entrant prisms grade toward their 270-degree edges.
SYNTHETIC_ADAPTIVE = {"synthetic_u_prism": 4, "synthetic_l_prism": 3}


def synthetic(out):
    """Synthetic cages written at run time: (name, cage, model, pose, bake options)."""
    sys.path.insert(0, HERE)
    import synthetic_cages
    # The uniform bake (--levels 1, whatever the default is), as the manifest's first rows.
    entries = [(*e, ["--levels", "1"]) for e in synthetic_cages.write_all(os.path.join(out, "synthetic"))]
    entries += [("%s_L%d" % (e[0], SYNTHETIC_ADAPTIVE[e[0]]), *e[1:4], ["--levels", str(SYNTHETIC_ADAPTIVE[e[0]])])
                for e in entries if e[0] in SYNTHETIC_ADAPTIVE]
    return entries


def read_manifest(path):
    entries = []
    base = os.path.dirname(os.path.abspath(path))
    with open(path) as f:
        for n, line in enumerate(f, 1):
            line = line.split("#")[0].strip()
            if not line:
                continue
            fields = line.split()
            if len(fields) < 4:
                sys.exit("%s:%d: expected 'name cage model pose [bake options]'" % (path, n))
            name, files, options = fields[0], fields[1:4], fields[4:]
            files = [p if os.path.isabs(p) else os.path.normpath(os.path.join(base, p)) for p in files]
            entries.append((name, *files, options))
    return entries


def compare(name, figures, reference, checks):
    ref = reference.get(name)
    if ref is None:
        checks.append({"entry": name, "check": "reference", "pass": False, "detail": "no reference figures (run with --update-reference)"})
        return
    d = figures.get("diagonal", 1.0)
    for key, (kind, tol) in TOLERANCES.items():
        if key not in ref or key not in figures:
            continue
        a, b = figures[key], ref[key]
        av, bv = (a if isinstance(a, list) else [a]), (b if isinstance(b, list) else [b])
        av = [x for v in av for x in (v if isinstance(v, list) else [v])]
        bv = [x for v in bv for x in (v if isinstance(v, list) else [v])]
        worst = max(abs(x - y) for x, y in zip(av, bv)) if av else 0.0
        if kind == "rel":
            limit = tol * max(abs(y) for y in bv) if bv else 0.0
        elif kind == "abs_diag":
            limit = tol * d
        else:
            limit = tol
        checks.append({"entry": name, "check": key, "pass": worst <= limit + 0.0, "value": a, "reference": b, "limit": limit})


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--cagebake", required=True)
    ap.add_argument("--manifest", default=os.path.join(HERE, "manifest.txt"))
    ap.add_argument("--reference", default=os.path.join(HERE, "reference.json"))
    ap.add_argument("--out", default="nightly-out")
    ap.add_argument("--resolution", type=int, default=128)
    ap.add_argument("--update-reference", action="store_true")
    ap.add_argument("--update-missing", action="store_true",
                    help="add reference figures for the entries that have none, keep every other entry's")
    ap.add_argument("--only", help="run only the entries whose name matches this regular expression")
    ap.add_argument("--synthetic", action="store_true", help="also bake the synthetic cages")
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    entries = read_manifest(a.manifest) if a.manifest != "none" else []
    if a.synthetic:
        entries += synthetic(a.out)
    if a.only:
        entries = [e for e in entries if re.search(a.only, e[0])]
    missing = [f for e in entries for f in e[1:4] if not os.path.exists(f)]
    if missing:
        print("nightly: missing inputs: " + ", ".join(missing), file=sys.stderr)
        return 2
    reference = {}
    if os.path.exists(a.reference) and (not a.update_reference or a.update_missing):
        reference = json.load(open(a.reference))
    log = open(os.path.join(a.out, "nightly.log"), "w")
    results, checks = {}, []
    t_start = time.time()
    for name, cage, model, pose, options in entries:
        d = os.path.join(a.out, name)
        os.makedirs(d, exist_ok=True)
        bake, weights, deformed = os.path.join(d, "bake.vdb"), os.path.join(d, "weights.cbw"), os.path.join(d, "deformed.obj")
        fig = {}
        p, t = run([a.cagebake, "bake", cage, "-o", bake, "--resolution", str(a.resolution), *options, "--json", "--quiet"], log)
        ok = p.returncode == 0
        checks.append({"entry": name, "check": "bake exit 0", "pass": ok, "value": p.returncode})
        if ok:
            j = json.loads(p.stdout)
            s = j["solver"]
            cage_pts = read_obj_points(cage)
            lo, hi = bbox(cage_pts)
            fig.update({"unknowns": s["voxels"]["unknowns"], "band": s["voxels"]["band"], "iterations_max": s["iterations_max"],
                        "max_unity_error": s["max_unity_error"], "max_linear_error_relative": s["max_linear_error"] / diag(lo, hi),
                        "bake_seconds": j["seconds_total"], "peak_rss_bytes": j["peak_rss_bytes"], "file_bytes": j["file_bytes"]})
            vp, _ = run([a.cagebake, "verify", bake, "--model", model, *VERIFY_OPTIONS, "--json", os.path.join(d, "verify.json"),
                         "--quiet"], log)
            checks.append({"entry": name, "check": "verify exit 0", "pass": vp.returncode == 0, "value": vp.returncode})
            if vp.returncode in (0, 1) and os.path.exists(os.path.join(d, "verify.json")):
                vj = json.load(open(os.path.join(d, "verify.json")))
                if vj.get("format_version") == 2:  # adaptive: every level verified, interfaces included
                    fig["level_samples"] = [lv["stored_samples"] for lv in vj["levels"]]
                    fig["interface_max_jump"] = vj["interfaces"]["max_jump"]
                    fig["runtime_interface_max_jump"] = vj["runtime_probes"]["max_interface_jump"]
            bp, t = run([a.cagebake, "bind", bake, model, "-o", weights, "--json", "--quiet"], log)
            checks.append({"entry": name, "check": "bind exit 0", "pass": bp.returncode == 0, "value": bp.returncode})
            if bp.returncode == 0:
                bj = json.loads(bp.stdout)
                fig["bind_seconds"] = bj.get("seconds")
                fig["points_outside"] = bj.get("points_outside", 0)
                if "max_linear_error_relative" in bj:
                    fig["model_linear_error_relative"] = bj.get("max_linear_error_inside_relative", bj["max_linear_error_relative"])
                dp, t = run([a.cagebake, "deform", weights, pose, "-o", deformed, "--json", "--quiet"], log)
                checks.append({"entry": name, "check": "deform exit 0", "pass": dp.returncode == 0, "value": dp.returncode})
                if dp.returncode == 0:
                    rest, moved = read_obj_points(model), read_obj_points(deformed)
                    mlo, mhi = bbox(rest)
                    fig["diagonal"] = diag(mlo, mhi)
                    n = len(moved)
                    fig["deformed_centroid"] = [sum(p[k] for p in moved) / n for k in range(3)]
                    dlo, dhi = bbox(moved)
                    fig["deformed_bbox"] = [dlo, dhi]
                    fig["mean_displacement"] = sum(math.dist(p, q) for p, q in zip(rest, moved)) / n
        for key, bar in BARS.items():
            if key in fig:
                checks.append({"entry": name, "check": key + " <= %g" % bar, "pass": fig[key] <= bar, "value": fig[key]})
        if not a.update_reference and not (a.update_missing and name not in reference):
            compare(name, fig, reference, checks)
        results[name] = fig
        print("nightly: %-16s %s" % (name, "ok" if all(c["pass"] for c in checks if c["entry"] == name) else "FAILED"), flush=True)
    summary = {"entries": results, "checks": checks, "seconds": time.time() - t_start,
               "passed": all(c["pass"] for c in checks), "resolution": a.resolution}
    json.dump(summary, open(os.path.join(a.out, "nightly.json"), "w"), indent=2)
    if a.update_reference or a.update_missing:
        keep = {n: {k: v for k, v in f.items() if k in TOLERANCES or k == "diagonal"} for n, f in results.items()}
        if a.update_missing:  # only entries without reference figures; the others stay as they were
            added = {n: f for n, f in keep.items() if n not in reference}
            keep = dict(reference, **added)
            print("nightly: added reference figures for " + (", ".join(sorted(added)) or "no entry"))
        json.dump(keep, open(a.reference, "w"), indent=2, sort_keys=True)
        print("nightly: wrote reference figures to " + a.reference)
        if a.update_missing and not all(c["pass"] for c in checks):
            print("nightly: some checks failed (the figures were recorded anyway)", file=sys.stderr)
            return 1
        return 0
    for c in checks:
        if not c["pass"]:
            print("nightly: check failed: %s: %s (value %s%s)" % (c["entry"], c["check"], c.get("value"),
                  ", reference %s, limit %s" % (c["reference"], c["limit"]) if "reference" in c else ""), file=sys.stderr)
    print("nightly: %d entries, %d checks, %s in %.0f s -> %s" % (len(entries), len(checks),
          "all passed" if summary["passed"] else "FAILURES", summary["seconds"], os.path.join(a.out, "nightly.json")))
    return 0 if summary["passed"] else 1


if __name__ == "__main__":
    sys.exit(main())
