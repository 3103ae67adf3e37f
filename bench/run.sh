#!/usr/bin/env bash
# Runs the benchmarks by hand and writes bench/RESULTS.md: machine, command,
# the Google Benchmark tables, and each issue target against what was
# measured. Usage: bash bench/run.sh   (builds ./build with GUIDEPATH_BUILD_BENCH=ON)
# DECODE_FRAMES=N frames per black-box suite (default 300; 2300 gives the
# 20,000-frame wrong-fix run of issue 5).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh -DGUIDEPATH_BUILD_BENCH=ON -DGUIDEPATH_BUILD_TESTS=ON >/dev/null
OUT=bench/RESULTS.md
TMP=$(mktemp -d)
./build/bench/bench_sequence --benchmark_min_time=0.3 --benchmark_counters_tabular=true \
  --benchmark_out="$TMP/seq.json" --benchmark_out_format=json > "$TMP/seq.txt" 2>&1
./build/bench/bench_gen --benchmark_counters_tabular=true \
  --benchmark_out="$TMP/gen.json" --benchmark_out_format=json > "$TMP/gen.txt" 2>&1
./build/bench/bench_render --benchmark_counters_tabular=true \
  --benchmark_out="$TMP/render.json" --benchmark_out_format=json > "$TMP/render.txt" 2>&1
./build/bench/decode_suite "${DECODE_FRAMES:-300}" > "$TMP/decode.txt" 2>&1 || true
./build/bench/decode_suite "${DECODE_FRAMES:-300}" "" default calibrated > "$TMP/decode_cal.txt" 2>&1 || true
# Five repetitions, interleaved at random so that each benchmark's runs are
# spread over the minute or so the whole set takes (the VM's speed drifts by
# up to 2x within minutes); the targets read the median.
./build/bench/bench_decode --benchmark_counters_tabular=true --benchmark_repetitions=5 --benchmark_enable_random_interleaving=true \
  --benchmark_display_aggregates_only=true \
  --benchmark_out="$TMP/decode_speed.json" --benchmark_out_format=json > "$TMP/decode_speed.txt" 2>&1
bash bench/verify_speed.sh > "$TMP/verify.txt" 2>&1
bash bench/run_rect.sh --section > "$TMP/rect.txt" 2>&1
bash bench/run_tags.sh --section > "$TMP/tags.txt" 2>&1
bash bench/run_thesis.sh --section > "$TMP/thesis.txt" 2>&1
bash bench/run_spec.sh --section > "$TMP/spec.txt" 2>&1
{
  echo "# Benchmark results"
  echo
  echo "Written by \`bash bench/run.sh\` on $(date -u +%Y-%m-%d) (UTC). Do not edit by hand: rerun the script."
  echo
  echo "Machine: $(lscpu | sed -n 's/^Model name: *//p'), $(nproc) cores, $(awk '/MemTotal/ {printf "%.0f GiB", $2/1048576}' /proc/meminfo) RAM, $(. /etc/os-release; echo "$PRETTY_NAME"), $(c++ --version | head -1)."
  echo "Build: Release (-O3 via CMAKE_BUILD_TYPE=Release). Debian's libbenchmark prints a 'built as DEBUG' warning about itself; it does not affect our code."
  echo
  echo "## Targets"
  echo
  python3 bench/targets.py "$TMP/seq.json" "$TMP/gen.json" "$TMP/render.json" "$TMP/decode_speed.json"
  echo
  echo "## Sequence engine (\`./build/bench/bench_sequence --benchmark_min_time=0.3 --benchmark_counters_tabular=true\`)"
  echo
  echo "Lookups cycle through 4096 random windows (cache misses included); memory_MiB is the method's tables. Errors are methods refused at that size."
  echo
  echo '```'
  grep -v '^\*\*\*' "$TMP/seq.txt"
  echo '```'
  echo
  echo "## gen (\`./build/bench/bench_gen --benchmark_counters_tabular=true\`)"
  echo
  echo "BM_Gen10km: ten 1 km serpentine routes (lines and 180-degree arcs) at 24 mm pitch: build_layout (CGAL checks), glyphs, symbols.csv, layout.json, milestones CSV/JSON/C header, in memory. BM_TapePdf1km: tape.pdf for one 1 km route on A4 (installation sheet, strip list, strips)."
  echo
  echo '```'
  grep -v '^\*\*\*' "$TMP/gen.txt"
  echo '```'
  echo
  echo "## render (\`./build/bench/bench_render --benchmark_counters_tabular=true\`)"
  echo
  echo "One 1280x720 view of the warehouse example (route main, s = 3000 mm), supersampling 3x3: the forward camera (400 mm, 40 degrees) and the distorted downward head (100 mm), clean and with clutter plus every degradation on (blur, motion blur, noise, gain, gamma, vignetting, gradient, shadows, specular, JPEG, occlusion, dirt, damage, wear)."
  echo
  echo '```'
  grep -v '^\*\*\*' "$TMP/render.txt"
  echo '```'
  echo
  echo "## decode black-box suites (\`./build/bench/decode_suite ${DECODE_FRAMES:-300}\`)"
  echo
  echo "Suites and conditions: \`tests/blackbox/conditions.json\` (random poses along the layout's first route; default pipeline, one thread, no camera file). 'Correct' = a fix within half a pitch of the truth on the nearest tape; 'on another tape' = right floor position reported on a crossing or branching tape."
  echo
  cat "$TMP/decode.txt"
  echo
  echo "## decode black-box suites with the camera file (\`./build/bench/decode_suite ${DECODE_FRAMES:-300} \"\" default calibrated\`)"
  echo
  echo "The same frames (same poses, conditions and seeds), each suite's camera given to the decoder as its camera file (the renderer's camera, the head's lens included): the corners undistorted, the position from the camera's pose where it fits the corners as well as the homography (DecodeOptions::pose_position_first; docs/DECISIONS.md, 'The camera's pose as the guard's last chance')."
  echo
  sed -n '1,/wrong fixes\./p' "$TMP/decode_cal.txt"
  echo
  echo "## decode speed (\`./build/bench/bench_decode --benchmark_counters_tabular=true --benchmark_repetitions=5 --benchmark_enable_random_interleaving=true --benchmark_display_aggregates_only=true\`; the targets above are the medians)"
  echo
  echo "BM_Decode: one rendered view (downward camera 400 mm over the loop, the same field of view at each size) decoded repeatedly, one thread, default pipeline. BM_DecodeCartModerate: the verify camera (bench/cart_landscape.json) over the warehouse with clutter and moderate degradations. BM_DecodeHead/0|1: the example head camera (examples/cameras/head.json, 100 mm up, barrel distortion, no camera file) over the warehouse at 0.5 mm modules, clean and with clutter plus moderate degradations; BM_DecodeHeadAllBlocks/0|1 the same with every block thresholded (DecodeOptions::flat_block_contrast = 0, the flat ones too). BM_DecodeForward/0|1: the forward example camera without and with its camera file. The *_ms counters are the stages (Fix::stage_ms). The VM's speed varies by up to 2x within minutes: compare stage counters of one run."
  echo
  echo '```'
  grep -v '^\*\*\*' "$TMP/decode_speed.txt"
  echo '```'
  echo
  echo "## verify (\`bash bench/verify_speed.sh\`)"
  echo
  echo "A drive along the whole main route of the warehouse example (15.6 m at 1 m/s, 30 frames/s) over examples/install-faulty.json, with the 1280x720 verify camera (bench/cart_landscape.json), clutter and moderate degradations, rendered once to MJPEG video; then \`guidepath verify\` with one thread and with every core. Seconds: reading, decoding and the second pass, not the report."
  echo
  cat "$TMP/verify.txt"
  echo
  cat "$TMP/tags.txt"
  echo
  cat "$TMP/thesis.txt"
  echo
  cat "$TMP/rect.txt"
  echo
  cat "$TMP/spec.txt"
} > "$OUT.tmp"
mv "$OUT.tmp" "$OUT"
rm -rf "$TMP"
echo "wrote $OUT"
