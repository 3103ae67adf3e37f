#!/usr/bin/env bash
# Builds the libFuzzer targets with clang (ASan + UBSan) in ./build-fuzz and
# runs each for its share of FUZZ_SECONDS (default 60 in all): the decoder on
# random images, the file readers on random text, the rectangle solvers on
# random corners. A crash, a sanitizer report or a broken property fails.
set -euo pipefail
cd "$(dirname "$0")/.."
SECONDS_ALL="${FUZZ_SECONDS:-60}"
CC=clang CXX=clang++ BUILD_DIR=build-fuzz BUILD_TYPE=RelWithDebInfo \
  cmake -S . -B build-fuzz -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
        -DGUIDEPATH_FUZZ=ON -DGUIDEPATH_BUILD_TESTS=OFF > /dev/null
cmake --build build-fuzz --parallel "$(nproc)" --target fuzz_decode fuzz_readers fuzz_rect
mkdir -p build-fuzz/corpus/decode build-fuzz/corpus/readers build-fuzz/corpus/rect
# Seeds: the example files for the readers.
cp examples/*.json examples/cameras/*.json tests/data/cameras/* build-fuzz/corpus/readers/ 2>/dev/null || true
export ASAN_OPTIONS=detect_leaks=0:abort_on_error=1 UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1
per=$((SECONDS_ALL / 3))
mkdir -p build-fuzz/crashes
status=0
for t in decode readers rect; do
  echo "fuzz_$t: ${per} s"
  log="build-fuzz/fuzz_$t.log"
  # A failing input is written to build-fuzz/crashes/ and the report is
  # printed whole: the last lines of a sanitizer report say only "Aborted".
  if ./build-fuzz/fuzz/fuzz_$t -max_total_time="$per" -rss_limit_mb=2048 -timeout=20 -print_final_stats=1 \
       -artifact_prefix=build-fuzz/crashes/fuzz_$t- build-fuzz/corpus/$t > "$log" 2>&1; then
    tail -4 "$log"
  else
    status=1
    echo "fuzz_$t FAILED; its report:"
    grep -v -E '^(#[0-9]+|INFO:|"|###)' "$log" | head -120
    for f in build-fuzz/crashes/fuzz_$t-*; do
      [ -f "$f" ] && { echo "input $f:"; od -A d -t x1 "$f" | head -20; }
    done
  fi
done
exit $status
