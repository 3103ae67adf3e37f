#!/usr/bin/env bash
# report.html in headless Chromium (Debian's chromium): the page loads with no
# network, shows the map (route runs coloured by what was read, a marker per
# defect) and the defect table (one row per defect of report.json, with its
# type and a thumbnail), and renders to a screenshot.
set -u
GP="$1"; SRC="$2"; WORK="$3"
rm -rf "$WORK" && mkdir -p "$WORK"
CHROMIUM=$(command -v chromium || command -v chromium-browser || true)
if [ -z "$CHROMIUM" ]; then echo "FAIL: chromium is not installed (bash scripts/setup.sh installs it)"; exit 1; fi
"$GP" gen "$SRC/examples/warehouse.json" -o "$WORK/wh" >/dev/null 2>&1 || { echo "FAIL: gen"; exit 1; }
cat > "$WORK/install.json" <<'J'
{"format": "guidepath-install/1", "defects": [{"type": "reversed", "strip": 5}, {"type": "missing", "strip": 9}]}
J
"$GP" simulate --layout "$WORK/wh/layout.json" --camera "$SRC/examples/cameras/cart.json" --install "$WORK/install.json" \
  --route main --from 600 --to 3000 --speed 1500 --supersample 1 -o "$WORK/drive" >/dev/null 2>&1 || { echo "FAIL: simulate"; exit 1; }
"$GP" verify "$WORK/drive" --layout "$WORK/wh/layout.json" -o "$WORK/report" -q
[ $? = 1 ] || { echo "FAIL: verify should exit 1"; exit 1; }
if grep -qE "(src|href)=['\"]https?:" "$WORK/report/report.html"; then echo "FAIL: report.html refers to the network"; exit 1; fi
# --user-data-dir keeps the test's browser apart from any other.
run_chromium() {
  timeout 120 "$CHROMIUM" --headless --no-sandbox --disable-gpu --hide-scrollbars --no-first-run --user-data-dir="$WORK/profile" "$@" 2>/dev/null
}
run_chromium --dump-dom "file://$WORK/report/report.html" > "$WORK/dom.html"
run_chromium --window-size=1280,1600 --screenshot="$WORK/report.png" "file://$WORK/report/report.html" >/dev/null
python3 - "$WORK/report/report.json" "$WORK/dom.html" "$WORK/report.png" <<'PY'
import json, re, sys, os
report = json.load(open(sys.argv[1]))
dom = open(sys.argv[2]).read()
fails = []
def need(cond, what):
    if not cond: fails.append(what)
need('<svg' in dom and 'id="map"' in dom, "the map's svg")
runs = re.findall(r'<polyline[^>]*class="run"[^>]*data-state="(\d)"', dom)
need(len(runs) >= len(report["routes"]), "a run per route on the map (%d)" % len(runs))
need("1" in runs and "2" in runs and "0" in runs, "runs that read right, defects and not covered (%s)" % sorted(set(runs)))
need(len(re.findall(r'class="marker"', dom)) == len(report["defects"]), "one marker per defect")
rows = re.findall(r'<tr class="defect" data-type="(\w+)"', dom)
need(rows == [d["type"] for d in report["defects"]], "defect rows %s == report %s" % (rows, [d["type"] for d in report["defects"]]))
need({"reversed", "missing"} <= set(rows), "the reversed and the missing strip in the table")
need(len(re.findall(r'<img class="thumb"[^>]*src="data:image/png;base64,', dom)) == len(report["defects"]), "a thumbnail per defect")
need("defects found" in dom, "the verdict")
need(os.path.getsize(sys.argv[3]) > 20000, "a screenshot")
for f in fails: print("FAIL:", f)
print("%d checks failed" % len(fails))
sys.exit(1 if fails else 0)
PY
