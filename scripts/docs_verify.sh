#!/usr/bin/env bash
# The verify example of the README and its report as docs/views/verify_report.png:
# a drive over examples/install-faulty.json, verify, and headless Chromium.
set -euo pipefail
cd "$(dirname "$0")/.."
GP=./build/src/app/guidepath
mkdir -p out docs/views
$GP gen examples/warehouse.json -o out/warehouse -q > /dev/null
$GP simulate --layout out/warehouse/layout.json --camera examples/cameras/cart.json --install examples/install-faulty.json \
  --route main --from 600 --to 9700 --speed 1500 --clutter --supersample 2 --blur 0.8 --noise 4 --gradient 0.3 --jpeg 80 -o out/faulty-drive > /dev/null
$GP verify out/faulty-drive --layout out/warehouse/layout.json -o out/verify || [ $? = 1 ]
chromium --headless --no-sandbox --disable-gpu --hide-scrollbars --no-first-run --user-data-dir="$(mktemp -d)" \
  --window-size=1280,2000 --screenshot="$PWD/docs/views/verify_report.png" "file://$PWD/out/verify/report.html" 2>/dev/null
echo "wrote out/verify/report.{json,html} and docs/views/verify_report.png"
