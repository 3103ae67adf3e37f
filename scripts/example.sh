#!/usr/bin/env bash
# Builds guidepath and runs the main job on the bundled example: gen on the
# warehouse network -> out/warehouse/{layout.json, symbols.csv,
# milestones.{csv,json,h}, overview.svg, tape.pdf}.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh -DGUIDEPATH_BUILD_TESTS=OFF
GP=./build/src/app/guidepath
$GP gen examples/warehouse.json -o out/warehouse
$GP gen examples/loop.json -o out/loop
echo "open out/warehouse/overview.svg and out/warehouse/tape.pdf"
