#!/usr/bin/env bash
# Builds guidepath and runs the main job on the bundled example.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh -DGUIDEPATH_BUILD_TESTS=OFF
GP=./build/src/app/guidepath
mkdir -p out/example
$GP sequence --order 12
$GP sequence --order 12 --index-of "$($GP sequence --order 12 --window-at 1000)"
