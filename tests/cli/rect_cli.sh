# guidepath rect and simulate --rect (issue 6): outputs and bad input.
. "$(dirname "$0")/lib.sh"
SRC="$(cd "$(dirname "$0")/../.." && pwd)"
FWD="$SRC/examples/cameras/forward.json"

# CLC.md §8's reference example (E7) through the command line, on a blank image of its size.
python3 -c "import sys; sys.stdout.write('P5 1280 960 255\n' + '\x80' * (1280 * 960))" > "$WORK/blank.pgm"
E7=212.1239827246,586.2898765075,721.9417309256,774.0543967093,840.2506000652,435.1118694305,371.1455475325,319.7788624199
# Its principal point is (640, 480), the blank's centre (639.5, 479.5): give a camera-free answer near f = 1000.
expect 0 '"status":"ok"' -- rect "$WORK/blank.pgm" --quad "$E7" --width-mm 1.6
"$GP" rect "$WORK/blank.pgm" --quad "$E7" --width-mm 1.6 2>/dev/null | python3 -c "
import json, sys
j = json.loads(sys.stdin.read())
assert abs(j['focal_px'] - 1000) < 2, j['focal_px']
assert abs(j['aspect'] - 1.6) < 0.01, j['aspect']
assert j['self_calibrated'] is True and j['units'] == 'mm'
" || { echo "FAIL: E7 through rect"; FAILS=$((FAILS + 1)); }

# A drive towards a dock marker, then rect on its nearest frame: the truth's focal length.
expect 0 'wrote 4 frames' -- simulate --rect 600,400,50 --camera "$FWD" --clutter --from 1100 --to 500 --speed 1000 --fps 6 -o "$WORK/dock"
[ "$(wc -l < "$WORK/dock/truth.jsonl")" = 4 ] || { echo "FAIL: dock truth.jsonl lines"; FAILS=$((FAILS + 1)); }
expect 0 '"status":"ok"' -- rect "$WORK/dock/frame_000003.png" --width-mm 600 --debug "$WORK/dbg"
[ -s "$WORK/dbg/frame_000003.quad.png" ] && [ -s "$WORK/dbg/frame_000003.rectified.png" ] || { echo "FAIL: rect --debug images"; FAILS=$((FAILS + 1)); }
"$GP" rect "$WORK/dock/frame_000003.png" --width-mm 600 2>/dev/null | python3 -c "
import json, sys
j = json.loads(sys.stdin.read())
t = [json.loads(l) for l in open('$WORK/dock/truth.jsonl')][3]
assert abs(j['focal_px'] - t['focal_px']) < 0.01 * t['focal_px'], (j['focal_px'], t['focal_px'])
assert abs(j['aspect'] - 1.5) < 0.01, j['aspect']
for k in 'xyz':
    assert abs(j['camera'][k] - t['camera'][k]) < 10, (k, j['camera'][k], t['camera'][k])
" || { echo "FAIL: rect pose against the truth"; FAILS=$((FAILS + 1)); }
# With the camera file: the known-f path.
expect 0 '"method":"ippe"' -- rect "$WORK/dock/frame_000003.png" --width-mm 600 --aspect 1.5 --camera "$FWD"
expect 0 '"status":"no_rect"' -- rect "$WORK/blank.pgm"

# decode reports the camera's pose through a dock marker in view (examples/dock.json).
"$GP" gen "$SRC/examples/dock.json" -o "$WORK/dockl" -q > /dev/null
expect 0 'wrote' -- render --layout "$WORK/dockl/layout.json" --camera "$FWD" --pose x=803.8,y=2845.7,z=400,heading=85,pitch=40 --clutter --noise 3 -o "$WORK/dockview.png"
for cam in "--camera $FWD" ""; do
  "$GP" decode "$WORK/dockview.png" --layout "$WORK/dockl/layout.json" $cam 2>/dev/null | python3 -c "
import json, sys
j = json.loads(sys.stdin.read())
m = j['marker']
assert m['id'] == 'dock-a', m
assert abs(m['camera']['x_mm'] - 803.8) < 10 and abs(m['camera']['y_mm'] - 2845.7) < 10, m['camera']
assert abs(m['camera']['height_mm'] - 400) < 8, m['camera']
" || { echo "FAIL: decode marker ($cam)"; FAILS=$((FAILS + 1)); }
done

# Bad input: exit 2, one line.
expect 2 'quadrilateral is not convex' -- rect "$WORK/blank.pgm" --quad 500,400,700,400,560,440,500,560
expect 2 'crosses itself' -- rect "$WORK/blank.pgm" --quad 500,400,700,560,700,400,500,560
expect 2 'collinear' -- rect "$WORK/blank.pgm" --quad 500,400,600,400,700,400,500,560
expect 2 'outside the 1280x960 image' -- rect "$WORK/blank.pgm" --quad 500,400,1700,400,700,560,500,560
expect 2 'expected 8 numbers' -- rect "$WORK/blank.pgm" --quad 1,2,3
expect 2 "'x' is not a number" -- rect "$WORK/blank.pgm" --quad 1,2,3,4,5,6,7,x
expect 2 'not a readable image' -- rect "$SRC/README.md"
expect 2 'nothing-here: no such file' -- rect "$WORK/nothing-here"
expect 2 'is for 1280x720' -- rect "$WORK/blank.pgm" --camera "$FWD"
expect 2 'max-sigma-f' -- rect "$WORK/blank.pgm" --max-sigma-f -1
expect 2 'W,H or W,H,FRAME' -- simulate --rect 600 --camera "$FWD" -o "$WORK/x"
expect 2 'at most a quarter' -- simulate --rect 600,400,120 --camera "$FWD" -o "$WORK/x"
expect 2 'leave out --layout' -- simulate --rect 600,400 --layout "$WORK/l.json" --camera "$FWD" -o "$WORK/x"
expect 2 'layout.*is required' -- simulate --camera "$FWD" -o "$WORK/x"
finish
