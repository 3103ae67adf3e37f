# Sourced by bench/run_*.sh, which define section() printing their part of
# bench/RESULTS.md between <!-- NAME:begin ... --> and <!-- NAME:end -->.
#   build_unless_section "$@"     builds ./build with the benchmarks unless --section
#   print_or_splice NAME "$@"     --section: prints the section and exits;
#                                 else writes it into bench/RESULTS.md
build_unless_section() {
  if [ "${1:-}" != "--section" ]; then
    bash scripts/build.sh -DGUIDEPATH_BUILD_BENCH=ON -DGUIDEPATH_BUILD_TESTS=ON >/dev/null
  fi
}
print_or_splice() {
  local name=$1
  shift
  if [ "${1:-}" = "--section" ]; then
    section
    exit 0
  fi
  local tmp
  tmp=$(mktemp)
  section > "$tmp"
  python3 bench/splice_section.py "$name" "$tmp" bench/RESULTS.md
  rm -f "$tmp"
}
