"""Prints the issue targets as a Markdown table, measured against the
Google Benchmark JSON files given on the command line."""
import json
import sys

runs = {}
for path in sys.argv[1:]:
    for b in json.load(open(path))["benchmarks"]:
        # Repeated benchmarks (bench_decode): the median of the repetitions.
        if b.get("run_type") != "aggregate":
            runs.setdefault(b["name"], b)
        elif b.get("aggregate_name") == "median":
            runs[b["run_name"]] = b

def ns(name):
    b = runs.get(name)
    if b is None or b.get("error_occurred"):
        return None
    scale = {"ns": 1, "us": 1e3, "ms": 1e6, "s": 1e9}[b["time_unit"]]
    return b["real_time"] * scale

rows = []
def target(what, name, limit_ns, show):
    v = ns(name)
    if v is None:
        rows.append((what, show(limit_ns), "not run: " + runs.get(name, {}).get("error_message", "missing"), "n/a"))
    else:
        rows.append((what, show(limit_ns), show(v), "yes" if v <= limit_ns else "**no**"))

fmt_ns = lambda v: f"{v:.1f} ns"
fmt_us = lambda v: f"{v / 1e3:.2f} µs"
fmt_ms = lambda v: f"{v / 1e6:.1f} ms"
fmt_ms2 = lambda v: f"{v / 1e6:.2f} ms"
fmt_s = lambda v: f"{v / 1e9:.2f} s"

for n in (8, 16, 24):
    target(f"full-table lookup, n = {n}", f"BM_LookupTable/{n}", 20, fmt_ns)
for n in (8, 16, 24, 32):
    for t in (16, 64, 256):
        target(f"milestone lookup, n = {n}, t = {t} (≤ 3·t ns)", f"BM_LookupMilestone/{n}/{t}", 3 * t, fmt_ns)
target("milestone lookup, n = 48, t = 16", "BM_LookupMilestone/48/16", 48, fmt_ns)
target("discrete log, n = 32", "BM_LookupDlog/32", 20e3, fmt_us)
target("discrete log, n = 63", "BM_LookupDlog/63", 1e6, fmt_us)
target("full period generated, n = 24", "BM_GenerateFullPeriod/24", 50e6, fmt_ms)
target("10 km network → layout, symbols, milestones", "BM_Gen10km_LayoutSymbolsMilestones/iterations:3", 3e9, fmt_s)
target("tape.pdf for 1 km", "BM_TapePdf1km/iterations:2", 10e9, fmt_s)
target("decode 1280×720, example head camera (100 mm, distorted) over 0.5 mm modules, clean (head target 1 ms)", "BM_DecodeHead/0", 1e6, fmt_ms2)
target("decode 1280×720, example head camera, clutter + moderate (head target 1 ms)", "BM_DecodeHead/1", 1e6, fmt_ms2)
target("decode 1280×720, downward 400 mm view of the loop (1 ms)", "BM_Decode/1280/720/0", 1e6, fmt_ms2)
target("decode 1280×720, verify cart camera (downward), clutter + moderate (2 ms)", "BM_DecodeCartModerate", 2e6, fmt_ms2)
target("decode 1280×720, forward example camera, self-calibrated (forward target 2 ms)", "BM_DecodeForward/0", 2e6, fmt_ms2)
target("decode 1280×720, forward example camera, camera file and pose (forward target 2 ms)", "BM_DecodeForward/1", 2e6, fmt_ms2)
for name in ("BM_RenderForward", "BM_RenderForwardDegraded", "BM_RenderHead", "BM_RenderHeadDegraded"):
    target(f"1280×720 view: {name[9:]}", name, 50e6, fmt_ms)

print("| target | limit | measured | met |")
print("|---|---|---|---|")
for r in rows:
    print("| " + " | ".join(r) + " |")
pdf = runs.get("BM_TapePdf1km/iterations:2")
if pdf:
    print()
    print(f"tape.pdf for 1 km: {pdf['pdf_MB']:.2f} MB, {pdf['pages']:.0f} pages, {pdf['bytes_per_glyph']:.0f} bytes per glyph "
          f"({pdf['glyphs']:.0f} glyphs; one recorded drawing per glyph kind).")
for n in (8, 16, 24, 32):
    for t in (16, 64, 256):
        b = runs.get(f"BM_LookupMilestone/{n}/{t}")
if runs.get("BM_LookupTable/24"):
    print(f"Table memory: n = 24 full table {runs['BM_LookupTable/24']['memory_MiB']:.0f} MiB; "
          f"milestones n = 32, t = 256: {runs['BM_LookupMilestone/32/256']['memory_MiB']:.0f} MiB; "
          f"discrete log n = 63: {runs['BM_LookupDlog/63']['memory_MiB'] * 1024:.0f} KiB.")
