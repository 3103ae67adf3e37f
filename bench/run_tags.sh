#!/usr/bin/env bash
# Issue 5's side-by-side benchmark: our tape and decoder against tapes of
# AprilTag 3 (tag36h11) and OpenCV ArUco markers on the same poses and
# conditions (bench/tag_compare.cc). Usage:
#   bash bench/run_tags.sh            builds, runs, replaces its section of bench/RESULTS.md
#   bash bench/run_tags.sh --section  prints the section only (bench/run.sh uses this)
# TAG_FRAMES frames per suite (default 200).
set -euo pipefail
cd "$(dirname "$0")/.."
. bench/section.sh
build_unless_section "$@"
section() {
  echo "<!-- tags:begin (bash bench/run_tags.sh) -->"
  echo "## Against AprilTag 3 and ArUco (issue 5; \`./build/bench/tag_compare ${TAG_FRAMES:-200}\`)"
  echo
  echo "Written by \`bash bench/run_tags.sh\` on $(date -u +%Y-%m-%d) (UTC): $(lscpu | sed -n 's/^Model name: *//p'), $(nproc) cores, one thread per reader."
  echo "The black-box suites' poses and conditions (tests/blackbox/conditions.json) for the two example cameras; for each pose three tapes are rendered: ours (E/H glyphs), and one marker per glyph cell (tag36h11 from libapriltag, 8 of its cells 0.8 pitch wide, or ArUco DICT_4X4_1000, 6 cells 0.8 pitch wide, id = glyph index modulo the family) on the same code band. Read: ours, a fix within half a pitch of the truth; markers, at least one marker decoded where a cell of that id lies and none elsewhere (one marker gives a position). Wrong: ours, a fix elsewhere; markers, a frame with a marker decoded where no cell of its id lies. Time: the decoder's or detector's call on the grey frame (ours includes glyphs, window, position and self-calibration); each suite's frames are rendered first, then each reader runs over all of them in turn (its code warm, each frame new in memory). Views: docs/views/tags_*.png."
  echo
  ./build/bench/tag_compare "${TAG_FRAMES:-200}"
  echo "<!-- tags:end -->"
}
print_or_splice tags "$@"
mkdir -p docs/views
TAG_COMPARE_VIEWS=docs/views ./build/bench/tag_compare 1 forward/warehouse/moderate > /dev/null
for f in eh apriltag aruco; do mv "docs/views/forward_warehouse_moderate_$f.png" "docs/views/tags_forward_moderate_$f.png"; done
echo "wrote the tags section of bench/RESULTS.md and docs/views/tags_*.png"
