#!/usr/bin/env python3
"""Mutation campaign over the scenario apps (not run by ctest: minutes).

Each variant is a change of a base scenario: a value replaced (wrong types,
NaN/inf literals, 5e-324, 1e308, -0, huge counts, ...), a key deleted, renamed
(typo) or given twice, a section of the wrong kind, truncated JSON, deep
nesting, a 100 MB file, a folder as the scenario, an unwritable --out. Every run
has a time limit and writes into a folder that already holds a "previous run"
(summary.json and old.csv), so an error that leaves or changes files shows.

Outcomes (one per run):
  clean_error      exit 1, one line "APP: error: ..." naming the scenario file
  raw_error        exit 1 whose message does not name the scenario file
  usage_error      exit 2 (command line)
  crash            killed by a signal, a sanitizer report, or another status
  hang             still running at the time limit (runs past --timeout, 20 s,
                   are rerun once with --rerun-timeout, 75 s, as in issue #14)
  exit0_invalid    exit 0 on an input the documented schema rejects
                   (--check of the reference binary says so): wrong figures
                   computed from an unchecked value
  ignored          exit 0 on a misspelt/unknown/duplicate key or a section of
                   the wrong kind: the input was silently ignored
  exit0_nonfinite  exit 0 with null/NaN figures in the summary headline
  ok               exit 0 on a valid input
  left_files       (counted besides the outcome) an error run that changed the
                   output folder (a new, removed or modified file)

Usage: campaign.py --bin DIR [--check-bin DIR] [--per-app 520] [--timeout 20]
                   [--jobs 2] [--apps optimal,bspline,manipulator] [--json out.json]
       campaign.py --reclassify out.json --check-bin DIR [--json out2.json]
--check-bin holds binaries with --check (the schema reference); default --bin;
"none": no check now (exit-0 runs count as ok until --reclassify).
--reclassify re-derives the exit-0 outcomes of a saved campaign with the --check
of --check-bin (for a "before" run whose binaries had no --check).

flexinv-compare has three bases (compare-pv, compare-jetto, compare-flexarm:
--apps compare-pv,compare-jetto,compare-flexarm). Their sweeps and robustness
grids are cut to 8 runs and 11 x 5 points so that a valid variant runs in
0.2-5 s instead of 3-25 s; every key is still mutated.
"""
import argparse
import concurrent.futures
import copy
import json
import os
import random
import shutil
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

APPS = {
    "optimal": ("flexinv-optimal-inversion", "piazzi-visioli.json"),
    "bspline": ("flexinv-bspline-pseudoinversion", "jetto-orsini-romagnoli.json"),
    "manipulator": ("flexinv-manipulator-inversion", "deluca-panzieri-ulivi.json"),
    "compare-pv": ("flexinv-compare", "compare-piazzi-visioli.json"),
    "compare-jetto": ("flexinv-compare", "compare-jetto.json"),
    "compare-flexarm": ("flexinv-compare", "compare-flexarm.json"),
}

def base_scenario(app):
    """The shipped scenario; the manipulator's model inline, so its keys are mutated too."""
    with open(os.path.join(ROOT, "scenarios", APPS[app][1])) as f:
        s = json.load(f)
    if app == "manipulator":
        s["model"] = json.load(open(os.path.join(ROOT, "scenarios", "flexarm.json")))
    if app.startswith("compare"):  # less work per valid variant (see the docstring)
        s["sweep"]["runs"] = 8
        s["robustness"]["frequency_scale"]["points"] = 11
        s["robustness"]["damping_scale"]["points"] = 5
    return s


VALUES = [None, True, False, 0, -0.0, -1, 2.7, 5e-324, 1e308, -1e308, 2147483647,
          9223372036854775808, "abc", [], {}, 1e300, 1e-300, 1e6]
RAW = ["NaN", "Infinity", "-Infinity", "1e400"]
KEY_LEVEL = {"delete", "rename", "duplicate", "unknown"}


def paths(obj, prefix=()):
    """Every key path (objects and arrays included), and array element paths."""
    if isinstance(obj, dict):
        for k, v in obj.items():
            yield prefix + (k,)
            yield from paths(v, prefix + (k,))
    elif isinstance(obj, list):
        for i, v in enumerate(obj[:3]):
            yield prefix + (i,)
            yield from paths(v, prefix + (i,))


def get_parent(obj, path):
    for p in path[:-1]:
        obj = obj[p]
    return obj


def render(obj, raw=None):
    text = json.dumps(obj, indent=1)
    if raw is not None:
        text = text.replace('"@@RAW@@"', raw)
    return text


def mutations(app, base, rng, per_app):
    out = []
    for p in paths(base):
        parent_is_dict = isinstance(p[-1], str)
        for v in VALUES:
            out.append((f"{'.'.join(map(str, p))} = {json.dumps(v)}", "value", p, v))
        for r in RAW:
            out.append((f"{'.'.join(map(str, p))} = {r}", "raw", p, r))
        if parent_is_dict:
            out.append((f"delete {'.'.join(map(str, p))}", "delete", p, None))
            out.append((f"rename {'.'.join(map(str, p))} -> {p[-1]}_", "rename", p, None))
            out.append((f"duplicate {'.'.join(map(str, p))}", "duplicate", p, None))
        else:
            out.append((f"huge array at {'.'.join(map(str, p[:-1]))}", "huge", p, None))
    rng.shuffle(out)
    out = out[:per_app]
    # whole-file variants
    for cut in (1, 10, 100, 0.5, 0.9, 0.99):
        out.append((f"truncated at {cut}", "truncate", (), cut))
    section = {"optimal": "plant", "bspline": "plant", "manipulator": "methods", "compare-pv": "plant",
               "compare-jetto": "plant", "compare-flexarm": "arm"}[app]
    out.append((f"{section} nested 200000 deep", "deep", (section,), 200000))
    out.append(("unknown top-level key", "unknown", ("paramters",), 1))
    for top in ("null", "[]", '""', "1", "{}"):
        out.append((f"top level {top}", "text", (), top))
    out.append(("100 MB file", "bigfile", (), None))
    out.append(("folder as scenario", "folder", (), None))
    for o in ("/dev/null/x", "/proc/version/x", "@file"):
        out.append((f"--out {o}", "out", (), o))
    return out


def make_variant(base, m, work):
    """Writes the variant; returns (scenario path, --out value or None)."""
    desc, kind, p, v = m
    s = copy.deepcopy(base)
    path = os.path.join(work, "scenario.json")
    text = None
    if kind == "value":
        get_parent(s, p)[p[-1]] = v
    elif kind == "raw":
        get_parent(s, p)[p[-1]] = "@@RAW@@"
        text = render(s, v)
    elif kind == "delete":
        del get_parent(s, p)[p[-1]]
    elif kind == "rename":
        par = get_parent(s, p)
        par[p[-1] + "_"] = par.pop(p[-1])
    elif kind == "duplicate":
        par = get_parent(s, p)
        orig = par[p[-1]]
        par["@@DUP@@"] = orig if not isinstance(orig, (int, float)) or isinstance(orig, bool) else orig * 2 + 1
        text = render(s).replace('"@@DUP@@"', json.dumps(p[-1]))
    elif kind == "huge":
        get_parent(s, p[:-1])[p[-2]] = [0.5] * 1000000
    elif kind == "truncate":
        t = render(s)
        n = int(len(t) * v) if isinstance(v, float) else v
        text = t[:n]
    elif kind == "deep":
        s[p[0]] = "@@RAW@@"
        text = render(s, "[" * v + "]" * v)
    elif kind == "unknown":
        s[p[0]] = v
    elif kind == "text":
        text = v
    elif kind == "bigfile":
        s["description"] = "x" * (100 << 20)
    elif kind == "folder":
        os.makedirs(path)
        return path, None
    if text is None:
        text = render(s)
    with open(path, "w") as f:
        f.write(text)
    if kind == "out":
        if v == "@file":
            fp = os.path.join(work, "a_file")
            open(fp, "w").write("x")
            return path, fp
        return path, v
    return path, None


def snapshot(d):
    if not os.path.isdir(d):
        return None
    return {n: open(os.path.join(d, n), "rb").read() for n in sorted(os.listdir(d))}


def invalid_by_schema(check_bin, exe, scenario):
    if check_bin is None:  # --check-bin none: decided later by --reclassify
        return False
    r = subprocess.run([os.path.join(check_bin, exe), "--check", scenario], capture_output=True, timeout=60)
    return r.returncode != 0


def nonfinite_headline(outdir):
    try:
        s = json.load(open(os.path.join(outdir, "summary.json")))
    except Exception:
        return True
    for row in s.get("headline", []):
        c = row.get("computed")
        vals = c if isinstance(c, list) else [c]
        for x in vals:
            if x is None or (isinstance(x, float) and x != x):
                return True
    return False


def run_one(args, app, i, m):
    exe, _ = APPS[app]
    work = tempfile.mkdtemp(prefix=f"camp-{app}-{i}-", dir=args.work)
    try:
        scen, out_override = make_variant(args.bases[app], m, work)
        outdir = os.path.join(work, "out")
        os.makedirs(outdir)
        open(os.path.join(outdir, "summary.json"), "w").write('{"previous": true}\n')
        open(os.path.join(outdir, "old.csv"), "w").write("t\n0\n")
        before = snapshot(outdir)
        out_arg = out_override or outdir
        t0 = time.time()
        rc, err = None, ""
        for limit in (args.timeout, args.rerun_timeout):  # a run past the limit is rerun once with the longer one
            if limit is None or limit <= 0 or (limit != args.timeout and rc is not None):
                continue
            if limit != args.timeout:  # the killed run may have left temporaries: start from the previous run again
                shutil.rmtree(outdir, ignore_errors=True)
                os.makedirs(outdir)
                open(os.path.join(outdir, "summary.json"), "w").write('{"previous": true}\n')
                open(os.path.join(outdir, "old.csv"), "w").write("t\n0\n")
                t0 = time.time()
            try:
                r = subprocess.run([os.path.join(args.bin, exe), scen, "--out", out_arg], capture_output=True,
                                   timeout=limit, cwd=work)
                rc, err = r.returncode, r.stderr.decode(errors="replace")
            except subprocess.TimeoutExpired:
                rc, err = None, ""
        dt = time.time() - t0
        left = False
        if rc is None:
            outcome = "hang"
        elif rc < 0 or rc > 2 or "Sanitizer" in err or "runtime error" in err:
            outcome = "crash"
        elif rc == 2:
            outcome = "usage_error"
        elif rc == 1:
            outcome = "clean_error" if (os.path.basename(scen) in err or (out_override and out_override in err)) else "raw_error"
        else:
            kind = m[1]
            wrong_kind = kind == "value" and isinstance(get_parent(args.bases[app], m[2])[m[2][-1]], dict) \
                and not isinstance(m[3], dict)
            if invalid_by_schema(args.check_bin, exe, scen):
                outcome = "ignored" if (kind in KEY_LEVEL or wrong_kind) else "exit0_invalid"
            elif nonfinite_headline(out_arg):
                outcome = "exit0_nonfinite"
            else:
                outcome = "ok"
        if rc is not None and rc != 0 and not out_override:
            left = snapshot(outdir) != before
        return {"app": app, "i": i, "mutation": m[0], "kind": m[1], "rc": rc, "outcome": outcome,
                "left_files": left, "seconds": round(dt, 2), "stderr": err.strip()[-300:]}
    finally:
        shutil.rmtree(work, ignore_errors=True)


def reclassify(args):
    """Exit-0 outcomes of a saved campaign re-derived with --check-bin's schema."""
    results = json.load(open(args.reclassify))
    args.bases = {a: base_scenario(a) for a in APPS}
    muts = {}
    for app in sorted({r["app"] for r in results}):
        rng = random.Random(args.seed)
        muts[app] = mutations(app, args.bases[app], rng, args.per_app)
    work = tempfile.mkdtemp(prefix="flexinv-reclassify-")
    for r in results:
        if r["rc"] != 0:
            continue
        m = muts[r["app"]][r["i"]]
        assert m[0] == r["mutation"], (m[0], r["mutation"])
        d = tempfile.mkdtemp(dir=work)
        scen, _ = make_variant(args.bases[r["app"]], m, d)
        if invalid_by_schema(args.check_bin, APPS[r["app"]][0], scen):
            kind = m[1]
            wrong_kind = kind == "value" and isinstance(get_parent(args.bases[r["app"]], m[2])[m[2][-1]], dict) \
                and not isinstance(m[3], dict)
            r["outcome"] = "ignored" if (kind in KEY_LEVEL or wrong_kind) else "exit0_invalid"
        shutil.rmtree(d, ignore_errors=True)
    shutil.rmtree(work, ignore_errors=True)
    return results


def table(results, apps):
    cats = ["clean_error", "raw_error", "usage_error", "crash", "hang", "exit0_invalid", "ignored", "exit0_nonfinite", "ok"]
    print("\napp          variants " + " ".join(f"{c:>15s}" for c in cats) + "      left_files")
    for app in apps:
        rs = [r for r in results if r["app"] == app]
        print(f"{app:12s} {len(rs):8d} " + " ".join(f"{sum(r['outcome'] == c for r in rs):15d}" for c in cats) +
              f" {sum(r['left_files'] for r in rs):15d}")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--reclassify")
    ap.add_argument("--bin")
    ap.add_argument("--check-bin")
    ap.add_argument("--per-app", type=int, default=520)
    ap.add_argument("--timeout", type=float, default=20)
    ap.add_argument("--rerun-timeout", type=float, default=75, help="runs past --timeout are rerun with this limit (0: no rerun)")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--apps", default="optimal,bspline,manipulator")
    ap.add_argument("--seed", type=int, default=14)
    ap.add_argument("--json")
    args = ap.parse_args()
    if args.reclassify:
        args.check_bin = os.path.abspath(args.check_bin)
        results = reclassify(args)
        table(results, sorted({r["app"] for r in results}))
        if args.json:
            json.dump(results, open(args.json, "w"), indent=1)
        return
    args.bin = os.path.abspath(args.bin)
    args.check_bin = None if args.check_bin == "none" else os.path.abspath(args.check_bin or args.bin)
    args.work = tempfile.mkdtemp(prefix="flexinv-campaign-")
    args.bases = {a: base_scenario(a) for a in APPS}
    jobs = []
    for app in args.apps.split(","):
        rng = random.Random(args.seed)
        for i, m in enumerate(mutations(app, args.bases[app], rng, args.per_app)):
            jobs.append((app, i, m))
    results = []
    with concurrent.futures.ThreadPoolExecutor(args.jobs) as ex:
        for r in ex.map(lambda j: run_one(args, *j), jobs):
            results.append(r)
            if r["outcome"] in ("crash", "hang", "raw_error", "exit0_invalid", "ignored", "exit0_nonfinite") or r["left_files"]:
                print(f"{r['app']:12s} {r['outcome']:15s} left={int(r['left_files'])} {r['mutation'][:70]} :: {r['stderr'][-140:]}",
                      flush=True)
    shutil.rmtree(args.work, ignore_errors=True)
    table(results, args.apps.split(","))
    if args.json:
        json.dump(results, open(args.json, "w"), indent=1)


if __name__ == "__main__":
    main()
