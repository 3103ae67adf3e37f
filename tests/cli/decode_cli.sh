# guidepath decode (issue 5, first part): JSON Lines, batches, bad input.
. "$(dirname "$0")/lib.sh"
SRC="$(cd "$(dirname "$0")/../.." && pwd)"
"$GP" gen "$SRC/examples/loop.json" -o "$WORK/loop" -q > /dev/null
"$GP" gen "$SRC/examples/loop.json" -o "$WORK/loop10" --order 10 -q > /dev/null
cat > "$WORK/down.json" <<'JSON'
{"format": "guidepath-camera/1", "width": 1280, "height": 720, "fx": 900, "fy": 900, "cx": 639.5, "cy": 359.5,
 "dist": [0, 0, 0, 0, 0], "mount": {"height_mm": 400, "pitch_deg": 90, "roll_deg": 0}}
JSON
L="$WORK/loop/layout.json"
"$GP" render --layout "$L" --camera "$WORK/down.json" --pose route=loop,s=1500.3,yaw=90 -o "$WORK/v.png" > /dev/null
expect 0 '"route":"loop".*"status":"fix"' -- decode "$WORK/v.png" --layout "$L" -q
expect 0 '"index":62' -- decode "$WORK/v.png" --layout "$L" -q
# The outlines' growth taken off (reported), or not with --outlines-as-seen.
expect 0 '"outline_growth_px":[0-9.]' -- decode "$WORK/v.png" --layout "$L" -q
expect 0 '"outline_growth_px":0(\.0)?[,}].*"status":"fix"' -- decode "$WORK/v.png" --layout "$L" --outlines-as-seen -q
# The stricter classes for cells read at predicted places (a clean view still fixes).
expect 0 '"index":62' -- decode "$WORK/v.png" --layout "$L" --check-cell-grids -q
expect 0 '"index":62' -- decode "$WORK/v.png" --layout "$L" --check-small-cell-grids -q
expect 0 '"index":62' -- decode "$WORK/v.png" --layout "$L" --no-check-small-cell-grids -q
expect 0 '"index":62' -- decode "$WORK/v.png" --layout "$L" --cross-check-far-cells -q
expect 0 '"index":62' -- decode "$WORK/v.png" --layout "$L" --no-cross-check-far-cells -q
expect 2 'excludes' -- decode "$WORK/v.png" --layout "$L" --cross-check-far-cells --no-cross-check-far-cells
expect 2 'excludes' -- decode "$WORK/v.png" --layout "$L" --check-small-cell-grids --no-check-small-cell-grids
expect 2 'excludes' -- decode "$WORK/v.png" --layout "$L" --check-cell-grids --no-check-small-cell-grids
# Every frame searched at full resolution, or never a second time there.
expect 0 '"index":62' -- decode "$WORK/v.png" --layout "$L" --full-resolution -q
expect 0 '"index":62' -- decode "$WORK/v.png" --layout "$L" --no-full-resolution-retry -q
expect 2 'excludes' -- decode "$WORK/v.png" --layout "$L" --full-resolution --no-full-resolution-retry
# Motion blur along the tape, measured on the glyphs' edges and reported
# (8 px rendered); --no-blur-rule reads the cells as they read.
"$GP" gen "$SRC/examples/warehouse.json" -o "$WORK/wh" -q > /dev/null
"$GP" render --layout "$WORK/wh/layout.json" --camera "$SRC/examples/cameras/forward.json" --pose route=main,s=3000 \
  --motion-blur 8 --motion-blur-deg 90 -o "$WORK/blurred.png" > /dev/null
expect 0 '"motion_blur_px":[78]\.[0-9]*,.*"status":"fix"' -- decode "$WORK/blurred.png" --layout "$WORK/wh/layout.json" -q
expect 0 '"status":"fix"' -- decode "$WORK/blurred.png" --layout "$WORK/wh/layout.json" --no-blur-rule -q

# A batch with broken files: each reported, the rest decoded.
mkdir -p "$WORK/batch"
cp "$WORK/v.png" "$WORK/batch/a.png"
: > "$WORK/batch/b_empty.png"
head -c 3000 "$WORK/v.png" > "$WORK/batch/c_truncated.png"
echo "not an image" > "$WORK/batch/d_text.png"
out=$("$GP" decode "$WORK/batch" --layout "$L" --debug "$WORK/dbg" 2>"$WORK/err")
rc=$?
if [ $rc != 0 ] || [ "$(printf '%s\n' "$out" | wc -l)" != 4 ] || ! printf '%s' "$out" | grep -q '"status":"fix"' \
   || [ "$(printf '%s\n' "$out" | grep -c 'not a readable image')" != 3 ] || ! grep -q '4 frames, 1 fixes, 3 no_fix, 3 unreadable' "$WORK/err"; then
  echo "FAIL: batch with broken files: rc=$rc $out $(cat "$WORK/err")"; FAILS=$((FAILS + 1))
else PASSES=$((PASSES + 1)); fi
[ -s "$WORK/dbg/$(echo "$WORK/batch/a.png" | tr '/ #' '___').debug.png" ] || { echo "FAIL: debug overlay missing"; FAILS=$((FAILS + 1)); }
for stage in 1_threshold 2_components 3_glyphs 4_chains; do
  [ -s "$WORK/dbg/$(echo "$WORK/batch/a.png" | tr '/ #' '___').$stage.png" ] || { echo "FAIL: debug picture $stage missing"; FAILS=$((FAILS + 1)); }
done

# A 20000 x 20000 image is refused with the limit.
python3 - "$WORK/huge.png" <<'PY'
import struct, sys, zlib
w = h = 20000
raw = zlib.compress(b"".join(b"\x00" + b"\x80" * w for _ in range(h)), 9)
def chunk(t, d): return struct.pack(">I", len(d)) + t + d + struct.pack(">I", zlib.crc32(t + d) & 0xffffffff)
open(sys.argv[1], "wb").write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 0, 0, 0, 0)) + chunk(b"IDAT", raw) + chunk(b"IEND", b""))
PY
expect 0 'exceeds the limit of 8192 px' -- decode "$WORK/huge.png" --layout "$L" -q
# A tape of another sequence (order 10) read with the order-9 layout.
"$GP" render --layout "$WORK/loop10/layout.json" --camera "$WORK/down.json" --pose route=loop,s=1000,yaw=90,height=500 -o "$WORK/v10.png" > /dev/null
expect 0 '"status":"no_fix"' -- decode "$WORK/v10.png" --layout "$L" -q
expect 0 '"status":"fix"' -- decode "$WORK/v10.png" --layout "$WORK/loop10/layout.json" -q
expect 0 'no such file' -- decode "$WORK/none.png" --layout "$L" -q
expect 2 'layout.json: no such file' -- decode "$WORK/v.png" --layout "$WORK/nope/layout.json"
expect 2 'no images found' -- decode "$WORK/empty_dir_*" --layout "$L"
expect 2 'threads: must be' -- decode "$WORK/v.png" --layout "$L" --threads 0
expect 2 'foreign-limit: must be in \(0, 1\)' -- decode "$WORK/v.png" --layout "$L" --foreign-limit 0
expect 2 'foreign-limit: must be in \(0, 1\)' -- decode "$WORK/v.png" --layout "$L" --foreign-limit 1
expect 0 '"status":"fix"' -- decode "$WORK/v.png" --layout "$L" --foreign-limit 1e-3 -q

# The thesis' pipeline beside the default one, on the same view.
expect 0 '"index":62.*"pipeline":"thesis"' -- decode "$WORK/v.png" --layout "$L" --pipeline thesis -q
expect 0 '"stage_ms":{.*"contours".*"match_vertices".*"window"' -- decode "$WORK/v.png" --layout "$L" --pipeline thesis -q
expect 0 '"pipeline":"thesis"' -- decode "$WORK/v.png" --layout "$L" --pipeline thesis --camera "$WORK/down.json" --thesis-pose least-squares -q
expect 2 'pipeline' -- decode "$WORK/v.png" --layout "$L" --pipeline fast
expect 2 'thesis-pose: needs --pipeline thesis' -- decode "$WORK/v.png" --layout "$L" --thesis-pose image
expect 2 'thesis-pose: flat-earth needs --camera' -- decode "$WORK/v.png" --layout "$L" --pipeline thesis --thesis-pose flat-earth
# --near: the head camera 120 mm over an order-12 tape at 1 mm modules
# reads 19 glyphs, too few for a fix alone, enough with a prior.
"$GP" gen "$SRC/examples/loop.json" -o "$WORK/loop12" --order 12 --module-mm 1 -q > /dev/null
L12="$WORK/loop12/layout.json"
"$GP" render --layout "$L12" --camera "$SRC/examples/cameras/head.json" --pose route=loop,s=1500.3,yaw=90,height=120 -o "$WORK/h12.png" > /dev/null
expect 0 '"status":"no_fix"' -- decode "$WORK/h12.png" --layout "$L12" -q
expect 0 '"index":187,.*"status":"fix"' -- decode "$WORK/h12.png" --layout "$L12" --near loop,1496,8 -q
expect 2 "near: no route 'nowhere' in the layout" -- decode "$WORK/h12.png" --layout "$L12" --near nowhere,1500,8
expect 2 'near: RADIUS_MM must be positive' -- decode "$WORK/h12.png" --layout "$L12" --near loop,1500,0
expect 2 'near: S_MM is not a number' -- decode "$WORK/h12.png" --layout "$L12" --near loop,abc,8
expect 2 'near: needs three values' -- decode "$WORK/h12.png" --layout "$L12" --near loop,1500
expect 2 "near: S_MM must be within the route's" -- decode "$WORK/h12.png" --layout "$L12" --near loop,-5,8
# --profile and the flat-earth model (a camera file with a mount).
"$GP" gen "$SRC/examples/warehouse.json" -o "$WORK/wh" -q > /dev/null
"$GP" render --layout "$WORK/wh/layout.json" --camera "$SRC/examples/cameras/forward.json" --pose route=main,s=3000 -o "$WORK/fw.png" > /dev/null
expect 0 '"flat_earth":{"lateral_mm".*"profile":{"frame":"floor","points":\[{"flat_earth_mm":\[' -- decode "$WORK/fw.png" --layout "$WORK/wh/layout.json" --camera "$SRC/examples/cameras/forward.json" --profile -q
expect 2 'profile: needs --camera' -- decode "$WORK/fw.png" --layout "$WORK/wh/layout.json" --profile
expect 2 'profile-patch' -- decode "$WORK/fw.png" --layout "$WORK/wh/layout.json" --camera "$SRC/examples/cameras/forward.json" --profile --profile-patch 99
finish
