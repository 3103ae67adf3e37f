#!/usr/bin/env bash
# verify's throughput on 1280x720 video (issue 7): a drive along the whole of
# the warehouse example's main route over the faulty installation, rendered
# once to MJPEG .avi, then verified with 1 and with all cores. Prints a
# Markdown table (frames, seconds, frames per second, defects).
set -euo pipefail
cd "$(dirname "$0")/.."
GP=./build/src/app/guidepath
W=$(mktemp -d)
$GP gen examples/warehouse.json -o "$W/wh" -q > /dev/null
$GP simulate --layout "$W/wh/layout.json" --camera bench/cart_landscape.json --install examples/install-faulty.json \
  --route main --speed 1000 --yaw 90 --clutter --supersample 1 --blur 0.8 --noise 4 --gradient 0.3 --jpeg 80 -o "$W/drive.avi" > /dev/null 2>&1
echo "| threads | frames | with a fix | seconds | frames/s | defects |"
echo "|---|---|---|---|---|---|"
for t in 1 $(nproc); do
  $GP verify "$W/drive.avi" --layout "$W/wh/layout.json" -o "$W/report$t" --threads "$t" -q || true
  python3 - "$W/report$t/report.json" "$t" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))["summary"]
print("| %s | %d | %d | %.2f | %.0f | %d |" % (sys.argv[2], s["frames"], s["frames_with_fix"], s["seconds"], s["frames_per_second"], s["defects"]))
PY
done
python3 - "$W/report$(nproc)/report.json" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))["summary"]
fps = s["frames_per_second"]
print()
print("Target (issue 7): >= 300 frames/s with both cores: %s (%.0f frames/s; per frame, median: decoder %.2f ms, cell reading %.2f ms, "
      "one thread decoding the MJPEG video for the workers)." % ("met" if fps >= 300 else "**not met**", fps, s["median_decode_ms"], s["median_cells_ms"]))
PY
rm -rf "$W"
