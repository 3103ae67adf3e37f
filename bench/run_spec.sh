#!/usr/bin/env bash
# Views of tapes drawn from the SPEC alone (bench/spec_sweep.cc), decoded
# from a layout of SPEC §3's keys: all conditions with the default decoder,
# without its remedies for a frame short of glyphs, and without the
# refined corners as the extrapolation guard's second chance; clean views
# at 3 px a module on a black, white and mid-grey floor; motion blur along
# the tape, with and without the blur rule (DecodeOptions::blur_weak_modules)
# and the position's remedies (refine_for_blur, position_cell_max_blur_modules);
# the misreads by the acceptance rule's class against the rates
# it assumes, with DecodeOptions::cell_max_shared_wrong for small cells
# only (the default), for every cell and not at all, and without
# fill_cross_check; views decoded from a foreign tape's layout. Usage:
#   bash bench/run_spec.sh            builds, runs, replaces its section of bench/RESULTS.md (about 20 minutes)
#   bash bench/run_spec.sh --section  prints the section only (bench/run.sh uses this)
set -euo pipefail
cd "$(dirname "$0")/.."
. bench/section.sh
build_unless_section "$@"
S=./build/bench/spec_sweep
row() {  # label, then spec_sweep's arguments: the first table's row with the label in front
  local label=$1
  shift
  echo "| $label $("$S" "$@" | grep -m1 '^| [0-9]')"
}
classes() {  # label, then spec_sweep's arguments: its table by acceptance class
  echo
  echo "$1:"
  echo
  shift
  "$S" "$@" | sed -n '/^| acceptance class/,$p'
}
section() {
  echo "<!-- spec:begin (bash bench/run_spec.sh) -->"
  echo "## Views drawn from the SPEC alone (\`./build/bench/spec_sweep\`)"
  echo
  echo "Written by \`bash bench/run_spec.sh\` on $(date -u +%Y-%m-%d) (UTC): $(lscpu | sed -n 's/^Model name: *//p'), $(nproc) cores."
  echo "Random views drawn by tests/blackbox/spec_drawing.h (no gen, no render): orders 5-16, five frame sizes, downward and oblique, curves, lens and camera file, polarity, floor grey, contrast, gamma, vignetting, noise, blur, JPEG (bench/spec_sweep.cc). 'Enough glyphs': at least max(2n + 6, 28) glyphs fully in the frame at 2.5 px a module or more. 'The glyphs the rule needs': at least as many such glyphs as \`guidepath plan\` says a fix needs on that tape, the larger of the acceptance rule's (b) for sure reads (common wrong_fix_min_reads over the polynomial's period) and (c) over the tape's glyphs at the run's foreign-tape limit (common foreign_min_reads; docs/DECISIONS.md, 'plan counts the glyphs the decoder needs, not 2n'). Wrong: index off by more than one or s / lateral off by more than half a pitch; inaccurate: off by more than a tenth of a pitch. Misreads: glyphs read at confidence 0.25 or more against the printed bit. The remedies: DecodeOptions::split_dark_regions and retry_window_scale (docs/DECISIONS.md, 'A narrow tape on a floor far brighter or darker than it'); full_resolution_retry (--no-full-res-retry without it; 'Small glyphs found again at full resolution'); refine_when_extrapolated (--no-refine without it; 'Refined corners as the guard's second chance'); position_from_pose, where the view has a camera file (--no-pose without it; 'The camera's pose as the guard's last chance'); position_from_nominal_pose, where it has none (--no-nominal without it; 'A pinhole pose without a camera file'); correct_outline_dilation (--no-dilation without it; 'Ink spread taken off the glyph corners'); fill_cross_check (--no-cross-check without it) and cell_max_shared_wrong for cells under 4 px a module (--cell-max-shared-wrong -1 without it; --cell-check-below-px 1e9 for every cell; 'Misreads by class on views drawn from the SPEC'); blur_weak_modules and blur_erase_modules, cells read by their samples through a blur along the tape of more than 3 / 4 of their modules as measured counted as weak / erased (--blur-weak 0 without them; 'Motion blur along the tape'); refine_for_blur and position_cell_max_blur_modules, the position under such a blur from corners refined where it leaves the edges in place and without cells blurred over 2 modules (--no-refine-for-blur --cell-blur-max 0 without them, the position as before); estimate_lens, where the view has no camera file, the lens's radial distortion fitted from the tape (--no-lens without it; --lens-without-file: the views drawn through a lens decoded without their camera file, the truth then the floor point at the frame's centre; 'A lens without its camera file'). RMS s, lateral: of the fixes not wrong, in pitches."
  echo
  echo "| command | views | fixes | showing enough glyphs | of them fixed | showing the glyphs the rule needs | of them fixed | wrong | inaccurate (> 0.1 pitch) | RMS s, lateral (pitch) | misread / read | at confidence >= 0.75 |"
  echo "|---|---|---|---|---|---|---|---|---|---|---|---|"
  row "\`spec_sweep 4000 --seed 4\`" 4000 --seed 4
  row "\`... --no-split --no-retry\`" 4000 --seed 4 --no-split --no-retry
  row "\`... --no-full-res-retry\`" 4000 --seed 4 --no-full-res-retry
  row "\`... --no-refine\`" 4000 --seed 4 --no-refine
  row "\`... --no-pose\`" 4000 --seed 4 --no-pose
  row "\`... --no-nominal\`" 4000 --seed 4 --no-nominal
  row "\`... --no-dilation\`" 4000 --seed 4 --no-dilation
  row "\`... --no-cross-check\`" 4000 --seed 4 --no-cross-check
  row "\`... --cell-max-shared-wrong -1\`" 4000 --seed 4 --cell-max-shared-wrong -1
  row "\`... --cell-check-below-px 1e9\`" 4000 --seed 4 --cell-check-below-px 1e9
  row "\`... --no-lens\`" 4000 --seed 4 --no-lens
  row "\`... --foreign-limit 1e-3\`" 4000 --seed 4 --foreign-limit 1e-3
  row "\`spec_sweep 4000 --seed 4 --lens-without-file\`" 4000 --seed 4 --lens-without-file
  row "\`... --no-lens\`" 4000 --seed 4 --lens-without-file --no-lens
  for floor in 0 255 120; do
    row "\`spec_sweep 400 --seed 7 --clean --module-px 3 --floor $floor\`" 400 --seed 7 --clean --module-px 3 --floor "$floor"
    row "\`... --no-split --no-retry\`" 400 --seed 7 --clean --module-px 3 --floor "$floor" --no-split --no-retry
  done
  row "\`... --no-refine\`" 400 --seed 7 --clean --module-px 3 --floor 120 --no-refine
  row "\`... --no-nominal\`" 400 --seed 7 --clean --module-px 3 --floor 120 --no-nominal
  row "\`... --no-dilation\`" 400 --seed 7 --clean --module-px 3 --floor 120 --no-dilation
  for blur in 0 1 1.5 2; do
    row "\`spec_sweep 1000 --seed 11 --clean --motion-blur $blur\`" 1000 --seed 11 --clean --motion-blur "$blur"
    row "\`... --no-dilation\`" 1000 --seed 11 --clean --motion-blur "$blur" --no-dilation
    row "\`... --blur-weak 0\`" 1000 --seed 11 --clean --motion-blur "$blur" --blur-weak 0
    row "\`... --no-refine-for-blur --cell-blur-max 0\`" 1000 --seed 11 --clean --motion-blur "$blur" --no-refine-for-blur --cell-blur-max 0
  done
  echo
  echo "### Foreign layouts"
  echo
  echo "The same views, each decoded from the layout of a tape it does not show (\`spec_sweep --foreign-layout\`: another primitive polynomial of the same order; the same sequence's index range moved past the tape's; the SPEC default polynomial of the next order), so that every fix is wrong: what the acceptance rule's (c), DecodeOptions::max_foreign_match (1e-4 a frame at most by default; docs/DECISIONS.md, 'The foreign-tape limit: 1e-3 tried'), holds."
  echo
  for kind in polynomial stretch order; do
    echo "- \`spec_sweep 4000 --seed 4 --foreign-layout $kind\`: $("$S" 4000 --seed 4 --foreign-layout "$kind" | sed -n 's/^Foreign layout ([a-z]*): //p')"
  done
  echo
  echo "### The rest of the fix: the track angle and the camera block"
  echo
  echo "The same views' fixes not wrong, against the drawing's truth: \`track_angle_deg\` (the track frame's s axis at the principal point's floor point as the image shows it), and the \`camera\` block by its source (the camera file, where the view was decoded with one; self-calibrated, where not and the focal length was observable): the nadir in track coordinates (past the tape's end continued along its tangent, as decode reports it) and the height as a share of the camera's height, yaw, pitch and roll as SPEC §4 defines them, and the whole turn between the camera those angles describe and the true one (views within 2 degrees of straight down left out of it, where SPEC §4's yaw is the image's up direction). Near straight down yaw and roll trade: a small turn about the tape's axis swings both by many times as much. The block carries its predicted sigmas (\`rotation_sigma_deg\`, \`nadir_sigma_mm\`): the error over them, and how often it exceeds three (docs/DECISIONS.md, 'The camera pose's sigmas')."
  for seed in 4 12; do
    echo
    echo "\`spec_sweep 4000 --seed $seed\`:"
    echo
    "$S" 4000 --seed "$seed" | sed -n '/^Track angle/,/^| acceptance class/p' | sed '$d'
  done
  echo
  echo "### Misreads by the acceptance rule's class"
  echo
  echo "Each glyph read at confidence 0.25 or more, by its class in the acceptance rule (decode::acceptance_class; in brackets the misread rate the wrong-fix bound assumes of it) and by how it was read: detected, read at a cell its chain predicts by its samples (chain_fill.cc; at 4 px a module or more, and under), or by its pixels (cell_match.cc). The bound holds where each class's rate stays under its assumption. By default (DecodeOptions::cell_max_shared_wrong = 1, cell_max_shared_wrong_below_px = 4) a cell under 4 px a module read by its samples whose grid leaves 2 or more of the modules both bits share on the wrong side of the middle counts as weak, and under 0.5 confidence as an erasure; \`--cell-check-below-px 1e9\` checks cells of every size so, \`--cell-max-shared-wrong -1\` none. With \`--no-cross-check\` (DecodeOptions::fill_cross_check, on by default) a cell under 4 px a module read unsurely by its samples is not read again where the bent strip through its chain's 40 nearest glyphs puts it (docs/DECISIONS.md, 'Misreads by class on views drawn from the SPEC')."
  classes "\`spec_sweep 4000 --seed 4\`" 4000 --seed 4
  classes "\`spec_sweep 4000 --seed 4 --no-cross-check\`" 4000 --seed 4 --no-cross-check
  classes "\`spec_sweep 4000 --seed 4 --cell-max-shared-wrong -1\`" 4000 --seed 4 --cell-max-shared-wrong -1
  classes "\`spec_sweep 4000 --seed 4 --cell-check-below-px 1e9\`" 4000 --seed 4 --cell-check-below-px 1e9
  classes "\`spec_sweep 1000 --seed 11 --clean --motion-blur 2\`" 1000 --seed 11 --clean --motion-blur 2
  classes "\`spec_sweep 1000 --seed 11 --clean --motion-blur 2 --blur-weak 0\`" 1000 --seed 11 --clean --motion-blur 2 --blur-weak 0
  echo "<!-- spec:end -->"
}
print_or_splice spec "$@"
echo "wrote the spec section of bench/RESULTS.md"
