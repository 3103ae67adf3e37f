#!/usr/bin/env bash
# Builds guidepath with its tests and runs every test (unit, CLI, black-box,
# install + find_package consumer).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh -DGUIDEPATH_BUILD_TESTS=ON
cd "${BUILD_DIR:-build}"
ctest --output-on-failure --parallel "$(nproc)" --timeout 900
