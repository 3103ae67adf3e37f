# guidepath gen / milestones: outputs, refusals, nothing half-written (issue 3).
. "$(dirname "$0")/lib.sh"
SRC="$(cd "$(dirname "$0")/../.." && pwd)"

expect 0 'wrote .*layout.json, symbols.csv, strips.csv, milestones.csv, milestones.json, milestones.h, overview.svg, tape.pdf' -- gen "$SRC/examples/loop.json" -o "$WORK/loop" -q
for f in layout.json symbols.csv milestones.csv milestones.json milestones.h overview.svg tape.pdf; do
  if [ ! -s "$WORK/loop/$f" ]; then echo "FAIL: $f missing"; FAILS=$((FAILS + 1)); fi
done
expect 0 '1623 glyphs \(15 left out at crossings\)' -- gen "$SRC/examples/warehouse.json" -o "$WORK/wh" -q --page letter
expect 0 'milestones every 16' -- milestones --layout "$WORK/wh/layout.json" --every 16 -o "$WORK/wh16"
grep -q '#define GP_MILESTONE_PERIOD 16UL' "$WORK/wh16/milestones.h" || { echo "FAIL: header period"; FAILS=$((FAILS + 1)); }

# The polynomial with the best window distance profile for 16 glyphs in view.
expect 0 'wrote' -- gen "$SRC/examples/warehouse.json" -o "$WORK/whbest" -q --order 12 --poly best:16 --no-pdf
grep -q '"polynomial": "0x11b3"' "$WORK/whbest/layout.json" || { echo "FAIL: best:16 polynomial not in layout"; FAILS=$((FAILS + 1)); }
expect 2 'best:K needs --order' -- gen "$SRC/examples/loop.json" -o "$WORK/x" --poly best:16

# Bad input: exit 2, one line, and no output folder or file appears.
printf '{\n  "format": "guidepath-paths/1",\n  "routes": [,]\n}\n' > "$WORK/bad.json"
expect 2 'bad.json:3:14: invalid JSON' -- gen "$WORK/bad.json" -o "$WORK/out_bad"
[ -e "$WORK/out_bad" ] && { echo "FAIL: output folder created on bad JSON"; FAILS=$((FAILS + 1)); }
cat > "$WORK/tight.json" <<'JSON'
{"format": "guidepath-paths/1", "routes": [{"id": "a", "start": {"x": 0, "y": 0},
 "segments": [{"line": 500}, {"arc": {"radius": 20, "angle": 90}}]}]}
JSON
expect 2 'routes\[0\].segments\[1\]: radius 20.0 mm is too small' -- gen "$WORK/tight.json" -o "$WORK/out_tight"
[ -e "$WORK/out_tight" ] && { echo "FAIL: output folder created on refused geometry"; FAILS=$((FAILS + 1)); }
# A failed run into a folder with earlier results leaves them untouched and adds nothing.
before=$(cd "$WORK/loop" && ls -A | sort | md5sum; md5sum "$WORK/loop/layout.json")
expect 2 'radius 20.0 mm is too small' -- gen "$WORK/tight.json" -o "$WORK/loop"
after=$(cd "$WORK/loop" && ls -A | sort | md5sum; md5sum "$WORK/loop/layout.json")
[ "$before" = "$after" ] || { echo "FAIL: earlier outputs changed by a failed run"; FAILS=$((FAILS + 1)); }

expect 2 'no such file' -- gen "$WORK/nope.json" -o "$WORK/x"
expect 2 '--order: order 40 is out of range for tapes' -- gen "$SRC/examples/loop.json" -o "$WORK/x" --order 40
expect 2 "--order: 'big' is not a number" -- gen "$SRC/examples/loop.json" -o "$WORK/x" --order big
expect 2 "--page: unknown page 'b5'" -- gen "$SRC/examples/loop.json" -o "$WORK/x" --page b5
expect 2 "--page: 'roll:abc' is not roll:WxL" -- gen "$SRC/examples/loop.json" -o "$WORK/x" --page roll:abc
expect 0 'wrote' -- gen "$SRC/examples/loop.json" -o "$WORK/upper" -q --page A4
expect 2 '--module-mm: module 0.000 mm is outside' -- gen "$SRC/examples/loop.json" -o "$WORK/x" --module-mm 0
expect 2 '--poly: .* is not primitive|--poly: .*reducible' -- gen "$SRC/examples/loop.json" -o "$WORK/x" --poly 0x215
expect 2 'more glyphs than the sequence has left' -- gen "$SRC/examples/loop.json" -o "$WORK/x" --order 5
[ -e "$WORK/x" ] && { echo "FAIL: output folder created on bad flags"; FAILS=$((FAILS + 1)); }
expect 2 'layout.json: no such file' -- milestones --layout "$WORK/none/layout.json" -o "$WORK/y"
echo '{"format": "guidepath-layout/7"}' > "$WORK/l7.json"
expect 2 'is not one this version reads' -- milestones --layout "$WORK/l7.json" -o "$WORK/y"
expect 2 'required' -- gen "$SRC/examples/loop.json"
# Dock markers (issue 6): markers.pdf, the layout's markers, and bad marker specs.
expect 0 'markers.pdf' -- gen "$SRC/examples/dock.json" -o "$WORK/dock"
[ -s "$WORK/dock/markers.pdf" ] || { echo "FAIL: markers.pdf"; FAILS=$((FAILS + 1)); }
python3 -c "
import json
j = json.load(open('$WORK/dock/layout.json'))
m = {x['id']: x for x in j['markers']}
assert set(m) == {'dock-a', 'charger'}, m
assert m['dock-a']['route'] == 'approach' and m['dock-a']['at'] == 'end'
assert abs(m['charger']['x_mm'] + 700) < 1e-9 and m['charger']['frame_mm'] == 50
" || { echo "FAIL: layout markers"; FAILS=$((FAILS + 1)); }
mk() { printf '{"format": "guidepath-paths/1", "routes": [{"id": "r", "start": {"x": 0, "y": 0}, "segments": [{"line": 1000}]}], "markers": [%s]}' "$1" > "$WORK/mk.json"; }
mk '{"id": "a", "route": "zz", "width_mm": 400, "height_mm": 300, "frame_mm": 40}'
expect 2 "markers\[0\].route: no route with id 'zz'" -- gen "$WORK/mk.json" -o "$WORK/mk"
mk '{"id": "a", "route": "r", "width_mm": 400, "height_mm": 300, "frame_mm": 90}'
expect 2 'markers\[0\].frame_mm: the frame may be at most a quarter' -- gen "$WORK/mk.json" -o "$WORK/mk"
mk '{"id": "a", "pose": {"x": 500, "y": 0}, "width_mm": 400, "height_mm": 300, "frame_mm": 40}'
expect 2 "marker 'a' lies on the tape of route 'r'" -- gen "$WORK/mk.json" -o "$WORK/mk"
mk '{"id": "a", "route": "r", "at": "middle", "width_mm": 400, "height_mm": 300}'
expect 2 'markers\[0\].at: expected "start" or "end"' -- gen "$WORK/mk.json" -o "$WORK/mk"
mk '{"id": "a", "route": "r", "width_mm": 400, "height_mm": 300}, {"id": "a", "route": "r", "at": "start", "width_mm": 400, "height_mm": 300}'
expect 2 "marker id 'a' is used twice" -- gen "$WORK/mk.json" -o "$WORK/mk"
mk '{"id": "a", "route": "r", "width_mm": 4, "height_mm": 300}'
expect 2 'width_mm and height_mm must be 20..5000 mm' -- gen "$WORK/mk.json" -o "$WORK/mk"
[ ! -e "$WORK/mk" ] || [ -z "$(ls -A "$WORK/mk")" ] || { echo "FAIL: a refused marker left files"; FAILS=$((FAILS + 1)); }
finish
