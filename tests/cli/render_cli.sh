# guidepath render / simulate / plan (issue 4): outputs and bad input.
. "$(dirname "$0")/lib.sh"
SRC="$(cd "$(dirname "$0")/../.." && pwd)"
"$GP" gen "$SRC/examples/warehouse.json" -o "$WORK/wh" -q > /dev/null
L="$WORK/wh/layout.json"
FWD="$SRC/examples/cameras/forward.json"
HEAD="$SRC/examples/cameras/head.json"

expect 0 'wrote .*view.png \(1280x720' -- render --layout "$L" --camera "$FWD" --pose route=main,s=3000 -o "$WORK/view.png" --truth "$WORK/view.json"
grep -q '"status": "fix"' "$WORK/view.json" || { echo "FAIL: render truth"; FAILS=$((FAILS + 1)); }
expect 0 'principal point: route main' -- render --layout "$L" --camera "$HEAD" --pose route=main,s=500 --blur 1 --noise 3 --jpeg 80 -o "$WORK/head.jpg"
expect 0 'wrote 5 frames' -- simulate --layout "$L" --camera "$FWD" --route main --from 1000 --to 1200 --speed 1000 --fps 20 --lateral-wander 20 --rock-pitch 1 -o "$WORK/drive"
[ "$(wc -l < "$WORK/drive/truth.jsonl")" = 5 ] || { echo "FAIL: truth.jsonl lines"; FAILS=$((FAILS + 1)); }
[ -s "$WORK/drive/frame_000004.png" ] || { echo "FAIL: frames"; FAILS=$((FAILS + 1)); }
expect 0 'wrote 3 frames' -- simulate --layout "$L" --camera "$HEAD" --route aisle1 --from 100 --to 200 --speed 1000 --fps 20 -o "$WORK/video/drive.avi"
[ -s "$WORK/video/drive.avi" ] && [ -s "$WORK/video/truth.jsonl" ] || { echo "FAIL: video output"; FAILS=$((FAILS + 1)); }
expect 0 'worst case: [0-9]+ glyphs in view' -- plan --layout "$L" --camera "$FWD" -o "$WORK/plan_fwd"
expect 0 'n = 12 in view: NO; 2n = 24 in view: no; 24 for a fix in view: NO' -- plan --layout "$L" --camera "$HEAD" -o "$WORK/plan_head"
expect 0 'a fix needs 21 glyphs read, none misread: 20 for the wrong-fix bound and 21 to' -- plan --layout "$L" --camera "$FWD" --foreign-limit 1e-3 -o "$WORK/plan_fwd3"
for f in plan_fwd/plan.png plan_fwd/plan.json plan_head/plan.png; do
  [ -s "$WORK/$f" ] || { echo "FAIL: $f missing"; FAILS=$((FAILS + 1)); }
done

# Bad input: exit 2, one line.
expect 2 'garbage.txt: not a camera file' -- render --layout "$L" --camera "$SRC/tests/data/cameras/garbage.txt" --pose route=main,s=100 -o "$WORK/x.png"
expect 2 'nope.json: no such file' -- render --layout "$L" --camera "$WORK/nope.json" --pose route=main,s=100 -o "$WORK/x.png"
expect 2 'puts the camera under the floor' -- render --layout "$L" --camera "$FWD" --pose route=main,s=100,height=-50 -o "$WORK/x.png"
expect 2 'is under the floor' -- render --layout "$L" --camera "$FWD" --pose x=0,y=0,z=-10 -o "$WORK/x.png"
expect 2 'sees no floor' -- render --layout "$L" --camera "$FWD" --pose route=main,s=100,pitch=-30 -o "$WORK/x.png"
expect 2 "no route 'zz'" -- render --layout "$L" --camera "$FWD" --pose route=zz,s=100 -o "$WORK/x.png"
expect 2 "unknown key 'speed'" -- render --layout "$L" --camera "$FWD" --pose route=main,speed=3 -o "$WORK/x.png"
expect 2 'noise: must be in' -- render --layout "$L" --camera "$FWD" --pose route=main,s=100 --noise 500 -o "$WORK/x.png"
expect 2 'give an image name' -- render --layout "$L" --camera "$FWD" --pose route=main,s=100 -o "$WORK/x.txt"
[ -e "$WORK/x.png" ] && { echo "FAIL: image written on bad input"; FAILS=$((FAILS + 1)); }
expect 2 'foreign-limit: must be in' -- plan --layout "$L" --camera "$FWD" --foreign-limit 0 -o "$WORK/plan_bad"
[ -e "$WORK/plan_bad" ] && { echo "FAIL: plan folder written on bad input"; FAILS=$((FAILS + 1)); }
expect 2 'is not on route' -- simulate --layout "$L" --camera "$FWD" --route main --from 900000 -o "$WORK/d2"
finish
