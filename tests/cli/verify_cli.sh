#!/usr/bin/env bash
# guidepath verify and simulate --install: exit codes, reports, bad input.
source "$(dirname "$0")/lib.sh"
SRC="$(cd "$(dirname "$0")/../.." && pwd)"
"$GP" gen "$SRC/examples/warehouse.json" -o "$WORK/wh" >/dev/null 2>&1
"$GP" gen "$SRC/examples/loop.json" -o "$WORK/loop" >/dev/null 2>&1
CAM="$SRC/examples/cameras/cart.json"
# A short drive over strips 3..8 with strip 5 reversed (exit 1) and the same drive correct (exit 0).
cat > "$WORK/rev.json" <<'J'
{"format": "guidepath-install/1", "defects": [{"type": "reversed", "strip": 5}]}
J
expect 0 "wrote [0-9]+ frames" -- simulate --layout "$WORK/wh/layout.json" --camera "$CAM" --install "$WORK/rev.json" --route main --from 600 --to 1900 --speed 1500 --supersample 1 -o "$WORK/rev"
expect 0 "wrote [0-9]+ frames" -- simulate --layout "$WORK/wh/layout.json" --camera "$CAM" --route main --from 600 --to 1900 --speed 1500 --supersample 1 -o "$WORK/ok"
expect 1 "reversed: route main indices 44-54, strip 5" -- verify "$WORK/rev" --layout "$WORK/wh/layout.json" -o "$WORK/rev.report"
expect 0 "0 defects" -- verify "$WORK/ok" --layout "$WORK/wh/layout.json" -o "$WORK/ok.report" --threads 1
if ! grep -q '"format": "guidepath-verify/1"' "$WORK/rev.report/report.json" || ! grep -q '<svg' "$WORK/rev.report/report.html"; then
  echo "FAIL: report.json / report.html incomplete"; FAILS=$((FAILS + 1))
fi
# Images given one by one and as a glob read the same as the folder.
expect 1 "reversed: route main indices 44-54" -- verify "$WORK/rev/frame_*.png" --layout "$WORK/wh/layout.json" -o "$WORK/rev.glob"
# Bad input: exit 2, one line, no report written.
mkdir -p "$WORK/empty"
expect 2 "no images or videos found" -- verify "$WORK/empty" --layout "$WORK/wh/layout.json" -o "$WORK/r1"
echo "not a video" > "$WORK/broken.avi"
expect 2 "broken.avi: cannot open this video" -- verify "$WORK/broken.avi" --layout "$WORK/wh/layout.json" -o "$WORK/r2"
expect 2 "no frame could be placed on this layout" -- verify "$WORK/ok" --layout "$WORK/loop/layout.json" -o "$WORK/r3"
expect 2 "no such file" -- verify "$WORK/nothing.png" --layout "$WORK/wh/layout.json" -o "$WORK/r4"
expect 2 "shift-tolerance-mm" -- verify "$WORK/ok" --layout "$WORK/wh/layout.json" -o "$WORK/r5" --shift-tolerance-mm 0
expect 2 "layout" -- verify "$WORK/ok" -o "$WORK/r6"
for r in r1 r2 r3 r4 r5 r6; do
  if [ -e "$WORK/$r/report.json" ] || [ -e "$WORK/$r/report.html" ]; then echo "FAIL: $r: a report was written on bad input"; FAILS=$((FAILS + 1)); fi
done
# simulate --install: bad install files.
printf '{"format": "guidepath-install/1", "defects": [{"type": "upside-down", "strip": 5}]}' > "$WORK/bad1.json"
expect 2 "unknown defect 'upside-down'" -- simulate --layout "$WORK/wh/layout.json" --camera "$CAM" --install "$WORK/bad1.json" --route main --from 600 --to 700 -o "$WORK/s1"
printf '{"format": "guidepath-install/1", "defects": [{"type": "missing", "strip": 900}]}' > "$WORK/bad2.json"
expect 2 "strip 900 does not exist" -- simulate --layout "$WORK/wh/layout.json" --camera "$CAM" --install "$WORK/bad2.json" --route main --from 600 --to 700 -o "$WORK/s2"
printf '{"format": "guidepath-install/1", "defects": [{"type": "damaged", "route": "main", "index_from": 5000}]}' > "$WORK/bad3.json"
expect 2 "is not on route 'main'" -- simulate --layout "$WORK/wh/layout.json" --camera "$CAM" --install "$WORK/bad3.json" --route main --from 600 --to 700 -o "$WORK/s3"
printf '{"format": "guidepath-install/1", "defects": [' > "$WORK/bad4.json"
expect 2 "bad4.json" -- simulate --layout "$WORK/wh/layout.json" --camera "$CAM" --install "$WORK/bad4.json" --route main --from 600 --to 700 -o "$WORK/s4"
finish
