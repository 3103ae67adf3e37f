#!/usr/bin/env bash
# Builds the tests once with AddressSanitizer + UBSan (in ./build-asan) and
# runs the unit tests.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_DIR=build-asan BUILD_TYPE=RelWithDebInfo bash scripts/build.sh -DGUIDEPATH_BUILD_TESTS=ON -DGUIDEPATH_SANITIZE=ON
cd build-asan
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1
export LSAN_OPTIONS=suppressions=$(pwd)/../tests/lsan.supp:print_suppressions=0
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
ctest --output-on-failure --parallel "$(nproc)" --timeout 1800 -L unit
