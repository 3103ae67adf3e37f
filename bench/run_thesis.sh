#!/usr/bin/env bash
# Issue 5's comparison of the thesis' pipeline with the default one, and the
# 3D track profile against the flat-earth model. Usage:
#   bash bench/run_thesis.sh            builds, runs, and replaces its section of bench/RESULTS.md (about 5 minutes)
#   bash bench/run_thesis.sh --section  prints the section only (bench/run.sh uses this)
# THESIS_FRAMES (default 300) frames per black-box suite, PROFILE_FRAMES (default 100).
set -euo pipefail
cd "$(dirname "$0")/.."
. bench/section.sh
build_unless_section "$@"
B=./build/bench
N=${THESIS_FRAMES:-300}
section() {
  local tmp
  tmp=$(mktemp -d)
  "$B/decode_suite" "$N" "" default > "$tmp/default.txt" 2>&1 || true
  "$B/decode_suite" "$N" "" thesis > "$tmp/thesis.txt" 2>&1 || true
  "$B/bench_decode" --benchmark_filter='BM_Decode/' --benchmark_counters_tabular=true > "$tmp/speed.txt" 2>&1
  echo "<!-- thesis:begin (bash bench/run_thesis.sh) -->"
  echo "## The thesis' pipeline beside the default one, and the 3D track profile (issue 5)"
  echo
  echo "Written by \`bash bench/run_thesis.sh\` on $(date -u +%Y-%m-%d) (UTC), machine as above: $(lscpu | sed -n 's/^Model name: *//p'), $(nproc) cores."
  echo
  echo "### Read rates (\`$B/decode_suite $N \"\" default\` and \`$B/decode_suite $N \"\" thesis\`)"
  echo
  echo "The same rendered frames of tests/blackbox/conditions.json (same seeds), no camera file, one thread. The thesis' pipeline (\`decode --pipeline thesis\`, src/decode/thesis.h): histogram-valley threshold, Freeman chain codes, scan-along + split-and-merge by area deviation with vertex adjustment, the trusion parser, tree search on sorted lengths, geometric hashing, per-glyph position (in the image without a camera file), Algorithm V.1 ordering and the window of Algorithm V.2 (n consecutive first-order neighbours, looked up with no error check)."
  echo
  python3 - "$tmp/default.txt" "$tmp/thesis.txt" <<'PY'
import sys
def rows(path):
    out = {}
    for line in open(path):
        c = [x.strip() for x in line.strip().strip("|").split("|")]
        if len(c) >= 10 and c[0] not in ("suite", "") and not c[0].startswith("---") and c[1].isdigit():
            out[c[0]] = c
    return out
d, t = rows(sys.argv[1]), rows(sys.argv[2])
print("| suite | frames | default: read rate | wrong | RMS s (mm) | median ms | thesis: read rate | wrong | RMS s (mm) | median ms | thesis' main no_fix reason |")
print("|---|---|---|---|---|---|---|---|---|---|---|")
fd = ft = wd = wt = 0
for name, a in d.items():
    b = t.get(name, ["?"] * 10)
    print(f"| {name} | {a[1]} | {a[3]} | {a[4]} | {a[6]} | {a[8]} | {b[3]} | {b[4]} | {b[6]} | {b[8]} | {b[9]} |")
    fd += int(a[1]); wd += int(a[4]); wt += int(b[4]) if b[4].isdigit() else 0
print()
print(f"{fd} frames each: {wd} wrong fixes by the default pipeline, {wt} by the thesis'.")
PY
  echo
  echo "### Time per stage (\`$B/bench_decode --benchmark_filter='BM_Decode/' --benchmark_counters_tabular=true\`)"
  echo
  echo "One clean downward view of the loop at three sizes (same field of view), third argument 0: default pipeline, 1: the thesis'. Counters *_ms are the stages (Fix::stage_ms); the thesis' stages are threshold, contours, polygons, corners, recognise, match_vertices, pose3d, order, window, then the shared position."
  echo
  echo '```'
  grep -v '^\*\*\*' "$tmp/speed.txt"
  echo '```'
  echo
  echo "### The 3D track profile and the flat-earth model (\`$B/profile_suite ${PROFILE_FRAMES:-100} clean\`)"
  echo
  echo "The forward example camera with its camera file (f 900 px, mount 400 mm, pitch 40 degrees) over the warehouse example's main straight, yaw within +-3 degrees, clean conditions; a ramp across the track starting 0.7 m ahead of the nadir, or a flat floor, or a flat floor with the camera pitched 2 degrees more than its mount says (a vehicle rocking), or the main route's 1 m radius bend ahead of or under the camera (nadir at s 9.7-10.9 m). Profile: \`decode --profile\`, each glyph's 3D point from the planar pose of itself and 'patch' neighbours each side (0: the glyph alone, as the thesis), in the frame of the floor nearest the camera (the plane through the nearest third of the glyphs' corners: x forward, y left, z up). Flat-earth: the same glyph's ray on the mount's floor plane (z = 0). Errors are against the rendered floor, RMS over all glyphs read and over those on the ramp; 'z step' is the RMS change of the z error between neighbouring glyphs (saw-tooth); grade: least-squares slope of the profile's z over x on the ramp, median over frames. Nadir: the camera's floor point by the flat-earth fit (\`flat_earth\` in the output) and by PnP (\`camera\`)."
  echo
  "$B/profile_suite" "${PROFILE_FRAMES:-100}" clean
  echo "<!-- thesis:end -->"
  rm -rf "$tmp"
}
print_or_splice thesis "$@"
echo "wrote the thesis section of bench/RESULTS.md"
