#!/usr/bin/env bash
# Issue 6's benchmarks: the rectangle solvers (CLC.md §8-9), `guidepath rect`
# on rendered views, self-calibrated decode beside calibrated decode, and
# dock markers. Usage:
#   bash bench/run_rect.sh            builds, runs, and replaces its section of bench/RESULTS.md (about 5 minutes)
#   bash bench/run_rect.sh --section  prints the section only (bench/run.sh uses this)
# SELFCAL_FRAMES (default 200), RECT_VIEWS (default 200), MARKER_VIEWS (default 100).
set -euo pipefail
cd "$(dirname "$0")/.."
. bench/section.sh
build_unless_section "$@"
B=./build/bench
section() {
  echo "<!-- issue6:begin (bash bench/run_rect.sh) -->"
  echo "## Rectangles, self-calibration and dock markers (issue 6)"
  echo
  echo "Written by \`bash bench/run_rect.sh\` on $(date -u +%Y-%m-%d) (UTC), machine as above: $(lscpu | sed -n 's/^Model name: *//p'), $(nproc) cores."
  echo
  echo "### The rectangle solvers (\`$B/rect_accuracy 10000 0.5 12345\`)"
  echo
  echo "CLC.md §8's random views (1280x960, f 500-2500 px, aspect 1/4-4, camera 5-75 degrees from the normal, aimed within half the rectangle's size of its centre). Targets (issue 6, well-conditioned views at 0.5 px): f <= 1.5 %, aspect <= 0.6 %, rotation <= 0.4 degrees (medians); CLC.md §9 reports 1.33 %, 0.55 %, 0.37 %."
  echo
  "$B/rect_accuracy" 10000 0.5 12345
  echo
  echo "### \`guidepath rect\` on rendered views (\`$B/rect_suite ${RECT_VIEWS:-200}\`)"
  echo
  echo "Well-conditioned random views of CLC.md §8 (side angle >= 10, angular size >= 20, tilt >= 20 degrees), the rectangle 400 mm in half-diagonal on a cluttered, textured floor, noise 3 grey levels, blur 0.7 px; detection (contours at several thresholds, sub-pixel sides, LSD support), then CLC on the corners found. Found: every corner within 2 px of the truth (target >= 95 %). Errors are medians over the found views."
  echo
  echo '```'
  "$B/rect_suite" "${RECT_VIEWS:-200}"
  echo '```'
  echo
  echo "### Self-calibrated decode (\`$B/selfcal_suite ${SELFCAL_FRAMES:-200} moderate\`)"
  echo
  echo "The forward example camera (f 900 px, 400 mm, pitch 40 degrees) over the warehouse example's main route, moderate conditions of tests/blackbox/conditions.json, yaw 0 and +-10 degrees (the vehicle offset by -477 sin(yaw) mm so that the principal point still looks at the tape: the decoder does not extrapolate a position 80 mm off it). Self-calibrated: no camera file, f and pose from each frame's glyphs alone (no running estimate). Targets: focal error <= 1 %, camera height <= 1 %, nadir <= 5 mm (medians)."
  echo
  "$B/selfcal_suite" "${SELFCAL_FRAMES:-200}" moderate
  echo
  echo "The same on clean views (\`$B/selfcal_suite ${SELFCAL_FRAMES:-200} clean\`): the glyph corners' bias depends on blur (docs/DECISIONS.md). The calibrated rows are issue 5's calibrated forward camera (targets: nadir <= 2 mm, yaw <= 0.1 degrees RMS); the second table is the same frames by the flat-earth model with the camera file's mount (decode's \`flat_earth\`), exact here because the rendered camera sits exactly on its mount."
  echo
  "$B/selfcal_suite" "${SELFCAL_FRAMES:-200}" clean
  echo
  echo "### Dock markers in decode (\`$B/marker_suite ${MARKER_VIEWS:-100}\`)"
  echo
  echo "examples/dock.json's marker dock-a (600 x 400 mm, frame 60 mm) seen by the forward camera from 0.7-1.3 m, looking at it (+-5 degrees), clutter, noise 3, blur 0.7. Without a camera file and without glyphs in view, f comes from the marker itself: unobservable square on (a side parallel to the image plane, CLC.md §6), so those views report no marker. Position: the camera's plant x, y through the marker against the truth."
  echo
  "$B/marker_suite" "${MARKER_VIEWS:-100}"
  echo "<!-- issue6:end -->"
}
print_or_splice issue6 "$@"
echo "wrote the issue 6 section of bench/RESULTS.md"
