#!/usr/bin/env python3
"""Prints the reproducer table of docs/hardening.md: each case of
tests/apps/reproducers.json run through `APP --check` (the app's reader) and
the first line of its message now.   reproducers.py --bin build/release/apps"""
import argparse
import json
import os
import shutil
import subprocess
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
APPS = {"optimal": ("flexinv-optimal-inversion", "piazzi-visioli.json"),
        "bspline": ("flexinv-bspline-pseudoinversion", "jetto-orsini-romagnoli.json"),
        "manipulator": ("flexinv-manipulator-inversion", "deluca-panzieri-ulivi.json")}


def pointer(p):
    return [t for t in p.split("/")[1:]]


def mutated(c):
    s = json.load(open(os.path.join(ROOT, "scenarios", APPS[c["app"]][1])))
    if c["op"] == "file":
        return c["text"]
    ks = pointer(c["pointer"])
    par = s
    for k in ks[:-1]:
        par = par[k]
    key = ks[-1]
    if c["op"] == "set":
        par[key] = c["value"]
    elif c["op"] == "remove":
        del par[key]
    elif c["op"] == "rename":
        par[c["to"]] = par.pop(key)
    elif c["op"] == "raw":
        par[key] = "@@RAW@@"
        raw = c["text"]
        if raw.startswith("DEEP:"):
            n = int(raw[5:])
            raw = "[" * n + "]" * n
        return json.dumps(s, indent=1).replace('"@@RAW@@"', raw)
    elif c["op"] == "duplicate":
        par["@@DUP@@"] = par[key]
        return json.dumps(s, indent=1).replace('"@@DUP@@"', json.dumps(key))
    return json.dumps(s, indent=1)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", required=True)
    a = ap.parse_args()
    work = tempfile.mkdtemp()
    shutil.copy(os.path.join(ROOT, "scenarios", "flexarm.json"), work)
    cases = json.load(open(os.path.join(ROOT, "tests", "apps", "reproducers.json")))["cases"]
    print("| # | kind (before) | app | change of the shipped scenario | outcome now (exit status, message) |")
    print("|---|---|---|---|---|")
    for i, c in enumerate(cases, 1):
        f = os.path.join(work, "s.json")
        open(f, "w").write(mutated(c))
        r = subprocess.run([os.path.join(a.bin, APPS[c["app"]][0]), "--check", f], capture_output=True, timeout=60)
        msg = r.stderr.decode().strip().replace(f, "FILE").replace("|", "\\|")
        if len(msg) > 230:
            msg = msg[:227] + "..."
        key = c.get("pointer", "")[1:].replace("/", ".")
        op = c["op"]
        what = {"set": lambda: f"{key} = {json.dumps(c.get('value'))}", "raw": lambda: f"{key} = {c.get('text')}",
                "remove": lambda: f"no {key}", "rename": lambda: f"{key} renamed {c.get('to')}",
                "duplicate": lambda: f"{key} given twice", "file": lambda: f"the file is {c.get('text')}"}[op]()
        change = f"`{what}` ({c['issue']})".replace("|", "\\|")
        print(f"| {i} | {c['group']} | {c['app']} | {change} | {r.returncode}: `{msg}` |")
    shutil.rmtree(work)


if __name__ == "__main__":
    main()
