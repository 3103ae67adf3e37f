# Helpers for the CLI tests: run the program, compare exit code and output.
set -u
GP="$1"
WORK="$2"
rm -rf "$WORK" && mkdir -p "$WORK"
FAILS=0
PASSES=0

# expect CODE PATTERN -- ARGS...: exit code CODE, stdout+stderr matching PATTERN (grep -E).
expect() {
  local code="$1" pattern="$2"
  shift 3
  local out rc
  out=$("$GP" "$@" 2>"$WORK/stderr")
  rc=$?
  local err
  err=$(cat "$WORK/stderr")
  if [ "$rc" != "$code" ]; then
    echo "FAIL: guidepath $* -> exit $rc, wanted $code; stderr: $err"
    FAILS=$((FAILS + 1)); return
  fi
  if ! printf '%s\n%s\n' "$out" "$err" | grep -qE -- "$pattern"; then
    echo "FAIL: guidepath $* -> output does not match /$pattern/: $out $err"
    FAILS=$((FAILS + 1)); return
  fi
  if [ "$code" = 2 ] && [ "$(printf '%s' "$err" | wc -l)" != 0 ]; then
    echo "FAIL: guidepath $* -> error message is not one line: $err"
    FAILS=$((FAILS + 1)); return
  fi
  PASSES=$((PASSES + 1))
}

finish() {
  echo "$PASSES passed, $FAILS failed"
  [ "$FAILS" = 0 ]
}
