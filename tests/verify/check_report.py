#!/usr/bin/env python3
"""Checks a verify report against the install file that made the drive.

usage: check_report.py REPORT.json STRIPS.csv [INSTALL.json]
Every injected defect must be reported with its type, at its strip, and
within one glyph of its index range; nothing else may be reported. Without
an install file the report must hold no defect at all.
"""
import csv
import json
import sys


def main():
    report = json.load(open(sys.argv[1]))
    strips = {int(r["strip"]): r for r in csv.DictReader(open(sys.argv[2]))}
    injected = json.load(open(sys.argv[3]))["defects"] if len(sys.argv) > 3 else []
    expected = []  # (type, route, from, to)
    for d in injected:
        if d["type"] in ("damaged", "unreadable"):
            expected.append((d["type"], d["route"], d["index_from"], d.get("index_to", d["index_from"])))
            continue
        for n in [d["strip"]] + ([d["with"]] if d["type"] == "swapped" else []):
            s = strips[n]
            expected.append((d["type"], s["route"], int(s["index_from"]), int(s["index_to"])))
    found = [(d["type"], d["route"], d["index_from"], d["index_to"]) for d in report["defects"]]
    fails = []
    used = set()
    for e in expected:
        hit = None
        for k, f in enumerate(found):
            if k in used:
                continue
            if f[0] == e[0] and f[1] == e[1] and abs(f[2] - e[2]) <= 1 and abs(f[3] - e[3]) <= 1:
                hit = k
                break
        if hit is None:
            fails.append("not found: %s %s %d-%d" % e)
        else:
            used.add(hit)
    for k, f in enumerate(found):
        if k not in used:
            fails.append("reported but not injected: %s %s %d-%d" % f)
    for f in fails:
        print("FAIL:", f)
    print("%d injected, %d reported, %d problems" % (len(expected), len(found), len(fails)))
    return 1 if fails else 0


if __name__ == "__main__":
    sys.exit(main())
